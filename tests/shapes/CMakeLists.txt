foreach(name generate_test deform_test gltf_io_test import_test priors_test)
  rbpsim_add_test(NAME shapes/${name} SRCS ${name}.cc LINK_LIBS rbpsim_shapes)
endforeach()

# Eyeballing aid, not a test: shapes_preview_tool out.png [none|linear|nonlinear] [seed]
find_package(OpenCV QUIET COMPONENTS core imgproc imgcodecs)
if(OpenCV_FOUND)
  add_executable(shapes_preview_tool preview_tool.cc)
  target_link_libraries(shapes_preview_tool PRIVATE rbpsim_shapes ${OpenCV_LIBS} rbpsim_warnings)
  target_include_directories(shapes_preview_tool PRIVATE ${OpenCV_INCLUDE_DIRS})
endif()
