# Fuzz targets for the parsers of outside input (issue 16), one per reader.
#
# * With -DRBPSIM_FUZZ=ON (clang): libFuzzer binaries, fuzz_<name>; run e.g.
#     build/fuzz/fuzz_pickle -max_total_time=600 -rss_limit_mb=2048 -malloc_limit_mb=512 \
#         fuzz/corpus/pickle   (scripts/fuzz.sh runs them all)
# * Otherwise (any compiler): the same targets with standalone_main.cc, which
#   runs each given file once.
# Either way CTest runs every committed seed (corpus/<name>/) and every input
# that once crashed or hung a target (regression/<name>/) as fuzz/<name>_corpus.

add_library(rbpsim_fuzz_files STATIC fuzz_files.cc)
target_link_libraries(rbpsim_fuzz_files PUBLIC rbpsim_warnings)
target_include_directories(rbpsim_fuzz_files PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})

# rbpsim_add_fuzzer(<name> <libraries...>): <name>_fuzz.cc -> fuzz_<name>.
function(rbpsim_add_fuzzer name)
  foreach(lib ${ARGN})
    if(NOT TARGET ${lib})
      return()  # its module is not part of this build
    endif()
  endforeach()
  add_executable(fuzz_${name} ${name}_fuzz.cc)
  target_link_libraries(fuzz_${name} PRIVATE rbpsim_fuzz_files ${ARGN} rbpsim_warnings)
  if(RBPSIM_FUZZ)
    target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  else()
    target_sources(fuzz_${name} PRIVATE standalone_main.cc)
  endif()
  file(GLOB inputs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name}/*
       ${CMAKE_CURRENT_SOURCE_DIR}/regression/${name}/*)
  if(inputs)
    # Files one by one: libFuzzer then runs each once and never writes to the corpus.
    # -rss_limit_mb: a seed or regression input whose allocation succeeded but
    # grew the process past 2 GiB fails the test (standalone_main.cc checks it
    # between inputs, libFuzzer while it runs).
    add_test(NAME fuzz/${name}_corpus COMMAND fuzz_${name} -rss_limit_mb=2048 ${inputs})
    # A declared-huge image or tensor must be refused before it is allocated:
    # under ASan an allocation above 1 GiB is an error, not a slow success.
    set_tests_properties(fuzz/${name}_corpus PROPERTIES TIMEOUT 300
                         ENVIRONMENT "ASAN_OPTIONS=max_allocation_size_mb=1024:allocator_may_return_null=0")
  endif()
endfunction()

rbpsim_add_fuzzer(pickle rbpsim_pose_base)
rbpsim_add_fuzzer(torch_archive rbpsim_pose_base)
rbpsim_add_fuzzer(npy rbpsim_pose_base)
rbpsim_add_fuzzer(points_text rbpsim_pose_base)
rbpsim_add_fuzzer(suite rbpsim_scene)
rbpsim_add_fuzzer(glb rbpsim_shapes)
rbpsim_add_fuzzer(exr rbpsim_dataset)
rbpsim_add_fuzzer(png rbpsim_dataset)
if(TARGET rbpsim_dataset AND TARGET rbpsim_scene AND TARGET rbpsim_renderer AND TARGET rbpsim_shapes)
  rbpsim_add_fuzzer(bop rbpsim_dataset)
  rbpsim_add_fuzzer(nocs rbpsim_dataset)
endif()
rbpsim_add_fuzzer(eval_folder rbpsim_report)
rbpsim_add_fuzzer(shard rbpsim_harness)
# Needs LibTorch (the zip container and its unpickler): torch builds only.
rbpsim_add_fuzzer(checkpoint rbpsim_pose)
