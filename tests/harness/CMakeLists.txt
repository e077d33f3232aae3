# `rbpsim regress` end to end (the binary has eval and regress when the harness is built).
rbpsim_add_test(NAME harness/regress_command_test SRCS regress_command_test.cc
                LINK_LIBS rbpsim_core nlohmann_json::nlohmann_json)
target_compile_definitions(harness_regress_command_test PRIVATE RBPSIM_BINARY="$<TARGET_FILE:rbpsim>")
add_dependencies(harness_regress_command_test rbpsim)
# `rbpsim eval --shard I/N` + `rbpsim merge` end to end.
rbpsim_add_test(NAME harness/eval_shard_test SRCS eval_shard_test.cc
                LINK_LIBS rbpsim_core nlohmann_json::nlohmann_json)
target_compile_definitions(harness_eval_shard_test PRIVATE RBPSIM_BINARY="$<TARGET_FILE:rbpsim>")
add_dependencies(harness_eval_shard_test rbpsim)
# exec:COMMAND and torchscript:PATH through `rbpsim eval` (Python children; the
# torchscript case skips without Debian's python3-torch).
rbpsim_add_test(NAME harness/exec_estimator_test SRCS exec_estimator_test.cc
                LINK_LIBS rbpsim_core nlohmann_json::nlohmann_json)
target_compile_definitions(harness_exec_estimator_test PRIVATE RBPSIM_BINARY="$<TARGET_FILE:rbpsim>")
add_dependencies(harness_exec_estimator_test rbpsim)
# torchscript: needs a binary built with LibTorch; the torch-free (sanitizer)
# build skips those tests instead of failing them.
foreach(t harness_eval_shard_test harness_exec_estimator_test)
  target_compile_definitions(${t} PRIVATE RBPSIM_BINARY_HAS_TORCH=$<BOOL:${RBPSIM_WITH_TORCH}>)
endforeach()
# The evaluation loop in-process: records independent of the thread count (also
# the ThreadSanitizer run of the frame loop, scripts/tsan_tests.sh).
if(TARGET rbpsim_dataset)
  rbpsim_add_test(NAME harness/eval_loop_test SRCS eval_loop_test.cc
                  LINK_LIBS rbpsim_harness rbpsim_dataset nlohmann_json::nlohmann_json)
endif()
