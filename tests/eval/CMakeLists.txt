foreach(name box_iou_test pose_error_test average_precision_test summary_test)
  rbpsim_add_test(NAME eval/${name} SRCS ${name}.cc LINK_LIBS rbpsim_eval)
endforeach()
rbpsim_add_test(NAME eval/official_agreement_test SRCS official_agreement_test.cc
                LINK_LIBS rbpsim_eval nlohmann_json::nlohmann_json)

# Benchmark (not a ctest): eval_summary_bench.
find_package(benchmark QUIET)
if(benchmark_FOUND)
  add_executable(eval_summary_bench summary_bench.cc)
  target_link_libraries(eval_summary_bench PRIVATE rbpsim_eval benchmark::benchmark rbpsim_warnings)
endif()

# `rbpsim eval` end to end, when the binary has the command (see src/app/CMakeLists.txt).
if(TARGET rbpsim_scene AND TARGET rbpsim_shapes AND TARGET rbpsim_baselines AND TARGET rbpsim_report)
  rbpsim_add_test(NAME eval/eval_command_test SRCS eval_command_test.cc
                  LINK_LIBS rbpsim_core nlohmann_json::nlohmann_json)
  target_compile_definitions(eval_eval_command_test PRIVATE RBPSIM_BINARY="$<TARGET_FILE:rbpsim>")
  add_dependencies(eval_eval_command_test rbpsim)
  if(TARGET rbpsim_dataset)
    target_compile_definitions(eval_eval_command_test PRIVATE RBPSIM_EVAL_DATA)
  endif()
endif()

# The regression gate's statistics (synthetic oracle runs: needs the baselines).
rbpsim_add_test(NAME eval/paired_tests_test SRCS paired_tests_test.cc LINK_LIBS rbpsim_eval)
if(TARGET rbpsim_baselines)
  rbpsim_add_test(NAME eval/regression_test SRCS regression_test.cc
                  LINK_LIBS rbpsim_eval rbpsim_baselines)
  rbpsim_add_test(NAME eval/bootstrap_ci_test SRCS bootstrap_ci_test.cc
                  LINK_LIBS rbpsim_eval rbpsim_baselines)
endif()
