foreach(name image_io_test)
  rbpsim_add_test(NAME dataset/${name} SRCS ${name}.cc LINK_LIBS rbpsim_dataset)
endforeach()
# The PNG reader on files built byte by byte with zlib.
find_package(ZLIB REQUIRED)
rbpsim_add_test(NAME dataset/png_read_test SRCS png_read_test.cc LINK_LIBS rbpsim_dataset ZLIB::ZLIB)
# BOP and NOCS-layout writers/readers (built when scene has frame synthesis).
if(TARGET rbpsim_renderer AND TARGET rbpsim_shapes)
  foreach(name bop_roundtrip_test nocs_roundtrip_test render_job_test)
    rbpsim_add_test(NAME dataset/${name} SRCS ${name}.cc LINK_LIBS rbpsim_dataset)
  endforeach()
endif()
# `rbpsim render` end to end (needs the binary with the render command).
if(TARGET rbpsim_renderer AND TARGET rbpsim_shapes AND TARGET rbpsim)
  rbpsim_add_test(NAME dataset/render_cli_test SRCS render_cli_test.cc LINK_LIBS rbpsim_core)
  target_compile_definitions(dataset_render_cli_test PRIVATE RBPSIM_BINARY="$<TARGET_FILE:rbpsim>")
  add_dependencies(dataset_render_cli_test rbpsim)
endif()
