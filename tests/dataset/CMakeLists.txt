foreach(name image_io_test)
  rbpsim_add_test(NAME dataset/${name} SRCS ${name}.cc LINK_LIBS rbpsim_dataset)
endforeach()
