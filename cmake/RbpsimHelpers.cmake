# Shared build helpers: warning flags and one-library-per-module wiring.

add_library(rbpsim_warnings INTERFACE)
target_compile_options(rbpsim_warnings INTERFACE -Wall -Wextra -Wpedantic -Wno-unused-parameter)

# rbpsim_add_library(NAME rbpsim_x SRCS a.cc b.cc PUBLIC_LINK_LIBS ... PRIVATE_LINK_LIBS ...)
# Builds a static library whose public include root is src/ (and the repository
# root for renderer/), so headers are included as "core/pose.h", "renderer/raycaster.h".
function(rbpsim_add_library)
  cmake_parse_arguments(ARG "" "NAME" "SRCS;PUBLIC_LINK_LIBS;PRIVATE_LINK_LIBS" ${ARGN})
  add_library(${ARG_NAME} STATIC ${ARG_SRCS})
  target_include_directories(${ARG_NAME} PUBLIC ${PROJECT_SOURCE_DIR}/src ${PROJECT_SOURCE_DIR})
  target_link_libraries(${ARG_NAME} PUBLIC ${ARG_PUBLIC_LINK_LIBS} PRIVATE ${ARG_PRIVATE_LINK_LIBS} rbpsim_warnings)
endfunction()

# rbpsim_add_test(NAME shapes/deform_test SRCS deform_test.cc LINK_LIBS rbpsim_shapes)
# One executable per test file; the CTest name mirrors the source tree.
# The slowest tests and their seconds (the larger of GCC Release and ASan + UBSan,
# 2-core host, 2026-12-18). ctest -j starts tests in descending COST; after a run
# it uses the measured times instead, which a fresh clone (CI) does not have, so
# without these a long test could start last and hold one core alone.
set(RBPSIM_TEST_COSTS eval/regression_test=84 harness/regress_command_test=82
    harness/eval_shard_test=62 harness/exec_estimator_test=56 harness/eval_loop_test=36
    shapes/cli_test=34 coverage/breaking_point_test=29 eval/bootstrap_ci_test=29
    app/crash_safety_test=28 coverage/cli_test=27)

function(rbpsim_add_test)
  cmake_parse_arguments(ARG "" "NAME" "SRCS;LINK_LIBS" ${ARGN})
  string(REPLACE "/" "_" target ${ARG_NAME})
  add_executable(${target} ${ARG_SRCS})
  target_link_libraries(${target} PRIVATE ${ARG_LINK_LIBS} GTest::gtest GTest::gmock GTest::gtest_main rbpsim_warnings)
  target_compile_definitions(${target} PRIVATE RBPSIM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  # Shared test helpers: #include "testing/run_rbpsim.h".
  target_include_directories(${target} PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  add_test(NAME ${ARG_NAME} COMMAND ${target} WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  # Each test gets its own TMPDIR inside the build tree, so two build trees (or
  # two tests of one tree under ctest -j) never share /tmp scratch folders:
  # std::filesystem::temp_directory_path() and mktemp both honour TMPDIR. A
  # modification (ctest >= 3.22), so a test's own ENVIRONMENT does not drop it.
  set(tmp ${CMAKE_BINARY_DIR}/test-tmp/${target})
  file(MAKE_DIRECTORY ${tmp})
  set_tests_properties(${ARG_NAME} PROPERTIES ENVIRONMENT_MODIFICATION "TMPDIR=set:${tmp}")
  foreach(entry ${RBPSIM_TEST_COSTS})
    string(REPLACE "=" ";" pair ${entry})
    list(GET pair 0 name)
    if(name STREQUAL ARG_NAME)
      list(GET pair 1 cost)
      set_tests_properties(${ARG_NAME} PROPERTIES COST ${cost})
    endif()
  endforeach()
endfunction()
