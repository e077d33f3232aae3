# Runs the rbpsim binary as a user would: exit codes and messages of the CLI.
rbpsim_add_test(NAME app/cli_test SRCS cli_test.cc LINK_LIBS rbpsim_core)
target_compile_definitions(app_cli_test PRIVATE RBPSIM_BINARY="$<TARGET_FILE:rbpsim>"
                           RBPSIM_BINARY_HAS_TORCH=$<BOOL:${RBPSIM_WITH_TORCH}>)
add_dependencies(app_cli_test rbpsim)

# The bench's category frame against its committed digests (needs the renderer
# section with the shape generators' scene).
if(TARGET rbpsim_renderer AND TARGET rbpsim_shapes)
  rbpsim_add_test(NAME app/bench_digest_test SRCS bench_digest_test.cc LINK_LIBS rbpsim_core)
  target_compile_definitions(app_bench_digest_test PRIVATE RBPSIM_BINARY="$<TARGET_FILE:rbpsim>")
  add_dependencies(app_bench_digest_test rbpsim)
endif()

# The shipped RBP-Pose model against its recorded predictions (needs the rbp estimator).
if(RBPSIM_WITH_TORCH)
  rbpsim_add_test(NAME app/shipped_model_test SRCS shipped_model_test.cc
                  LINK_LIBS rbpsim_core nlohmann_json::nlohmann_json)
  target_compile_definitions(app_shipped_model_test PRIVATE RBPSIM_BINARY="$<TARGET_FILE:rbpsim>")
  add_dependencies(app_shipped_model_test rbpsim)
endif()

# render, eval (and train) killed with SIGKILL at seeded points and under a
# file-size limit (issue 16); needs the render and eval commands.
if(TARGET rbpsim_harness AND TARGET rbpsim_dataset)
  rbpsim_add_test(NAME app/crash_safety_test SRCS crash_safety_test.cc LINK_LIBS rbpsim_core)
  target_compile_definitions(app_crash_safety_test PRIVATE RBPSIM_BINARY="$<TARGET_FILE:rbpsim>")
  if(TARGET rbpsim_pose_train)
    target_compile_definitions(app_crash_safety_test PRIVATE RBPSIM_TEST_TRAIN)
  endif()
  add_dependencies(app_crash_safety_test rbpsim)
  set_tests_properties(app/crash_safety_test PROPERTIES TIMEOUT 900
                       ENVIRONMENT OMP_WAIT_POLICY=PASSIVE)
endif()
