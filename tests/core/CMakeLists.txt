foreach(name pose_test camera_test rng_test category_test mesh_test fs_test heap_test shard_test)
  rbpsim_add_test(NAME core/${name} SRCS ${name}.cc LINK_LIBS rbpsim_core)
endforeach()
rbpsim_add_test(NAME core/parallel_test SRCS parallel_test.cc LINK_LIBS rbpsim_core TBB::tbb)
