foreach(name depth_test visibility_test raycaster_api_test primitive_meshes_test
             golden_digest_test)
  rbpsim_add_test(NAME renderer/${name} SRCS ${name}.cc LINK_LIBS rbpsim_renderer TBB::tbb)
endforeach()

# CI-suite frames on every ray-casting path (needs the frame synthesis).
if(TARGET rbpsim_scene)
  rbpsim_add_test(NAME renderer/cross_path_test SRCS cross_path_test.cc
                  LINK_LIBS rbpsim_renderer rbpsim_scene TBB::tbb)
endif()

# Google Benchmark binary: built, not run by ctest (speed is measured, not asserted).
find_package(benchmark QUIET)
if(benchmark_FOUND)
  add_executable(renderer_raycaster_bench raycaster_bench.cc)
  target_link_libraries(renderer_raycaster_bench PRIVATE rbpsim_renderer benchmark::benchmark
                                                         TBB::tbb rbpsim_warnings)
endif()
