foreach(name generate_test)
  rbpsim_add_test(NAME shapes/${name} SRCS ${name}.cc LINK_LIBS rbpsim_shapes)
endforeach()
