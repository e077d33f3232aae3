foreach(name depth_test visibility_test raycaster_api_test primitive_meshes_test)
  rbpsim_add_test(NAME renderer/${name} SRCS ${name}.cc LINK_LIBS rbpsim_renderer TBB::tbb)
endforeach()

# Google Benchmark binary: built, not run by ctest (speed is measured, not asserted).
find_package(benchmark QUIET)
if(benchmark_FOUND)
  add_executable(renderer_raycaster_bench raycaster_bench.cc)
  target_link_libraries(renderer_raycaster_bench PRIVATE rbpsim_renderer benchmark::benchmark
                                                         TBB::tbb rbpsim_warnings)
endif()
