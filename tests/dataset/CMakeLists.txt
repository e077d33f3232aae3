foreach(name image_io_test)
  rbpsim_add_test(NAME dataset/${name} SRCS ${name}.cc LINK_LIBS rbpsim_dataset)
endforeach()
# BOP and NOCS-layout writers/readers (built when scene has frame synthesis).
if(TARGET rbpsim_renderer AND TARGET rbpsim_shapes)
  foreach(name bop_roundtrip_test nocs_roundtrip_test bop_render_job_test)
    rbpsim_add_test(NAME dataset/${name} SRCS ${name}.cc LINK_LIBS rbpsim_dataset)
  endforeach()
endif()
