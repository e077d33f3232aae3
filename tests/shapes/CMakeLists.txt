foreach(name generate_test param_space_test deform_test gltf_io_test import_test priors_test topology_test)
  rbpsim_add_test(NAME shapes/${name} SRCS ${name}.cc LINK_LIBS rbpsim_shapes)
endforeach()

# Renders laptops edge-on at the hinge (no see-through slit between base and lid).
if(TARGET rbpsim_renderer)
  rbpsim_add_test(NAME shapes/laptop_hinge_test SRCS laptop_hinge_test.cc LINK_LIBS rbpsim_shapes rbpsim_renderer)
endif()

find_package(OpenCV QUIET COMPONENTS core imgproc imgcodecs)

# Runs the rbpsim binary (exit codes, manifest, determinism).
if(TARGET rbpsim)
  rbpsim_add_test(NAME shapes/cli_test SRCS cli_test.cc LINK_LIBS rbpsim_shapes nlohmann_json::nlohmann_json)
  target_compile_definitions(shapes_cli_test PRIVATE RBPSIM_BIN="$<TARGET_FILE:rbpsim>")
  add_dependencies(shapes_cli_test rbpsim)
  # `shapes --preview` is compiled in with the renderer and dataset modules (src/app).
  if(TARGET rbpsim_renderer AND TARGET rbpsim_dataset AND OpenCV_FOUND)
    target_compile_definitions(shapes_cli_test PRIVATE RBPSIM_HAVE_SHAPES_PREVIEW)
    target_link_libraries(shapes_cli_test PRIVATE opencv_core opencv_imgcodecs)
  endif()
endif()

# Generation time per instance (not in ctest): shapes_bench [--benchmark_filter=...]
find_package(benchmark QUIET)
if(benchmark_FOUND)
  add_executable(shapes_bench shapes_bench.cc)
  target_link_libraries(shapes_bench PRIVATE rbpsim_shapes benchmark::benchmark rbpsim_warnings)
endif()
