foreach(name sensor_noise_test sensor_dropout_test segmentation_test suite_test)
  rbpsim_add_test(NAME scene/${name} SRCS ${name}.cc LINK_LIBS rbpsim_scene)
endforeach()
