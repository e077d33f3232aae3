find_package(GTest REQUIRED)
# One folder per module, mirroring the source tree.
foreach(module core renderer shapes scene dataset pose eval baselines report harness coverage app)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/CMakeLists.txt)
    # A test folder is built when its module is (see RBPSIM_ONLY).
    if(NOT module STREQUAL "core" AND NOT module STREQUAL "app" AND NOT TARGET rbpsim_${module}
       AND NOT TARGET rbpsim_${module}_base)
      continue()
    endif()
    add_subdirectory(${module})
  endif()
endforeach()
# A single-node Slurm cluster running the scripts/slurm jobs (skips without slurm-wlm).
if(TARGET rbpsim AND TARGET rbpsim_harness AND TARGET rbpsim_dataset AND TARGET rbpsim_pose_train)
  add_subdirectory(slurm)
endif()
# House format (issue 18): every C++ source as clang-format-14 formats it with
# .clang-format, no comma-operator statements (scripts/check_format.sh), and the
# check itself on good and bad fixtures (tests/style). Skipped without clang-format-14.
add_test(NAME style/format_check COMMAND sh scripts/check_format.sh
         WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
add_test(NAME style/format_check_fixtures COMMAND sh tests/style/check_format_test.sh
         WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(style/format_check style/format_check_fixtures PROPERTIES SKIP_RETURN_CODE 77)
