# Torch-free tests (fast to build).
foreach(name rotation_test preprocess_test point_io_test estimator_test)
  rbpsim_add_test(NAME pose/${name} SRCS ${name}.cc LINK_LIBS rbpsim_pose)
endforeach()
# Tests that use the LibTorch modules directly.
foreach(name gcn3d_test network_test official_fixture_test checkpoint_test blas_test)
  rbpsim_add_test(NAME pose/${name} SRCS ${name}.cc LINK_LIBS rbpsim_pose nlohmann_json::nlohmann_json)
endforeach()

# Latency benchmark (not a test): build with `--target pose_bench`.
add_executable(pose_bench pose_bench.cc)
target_link_libraries(pose_bench PRIVATE rbpsim_pose rbpsim_warnings)

# Training (losses, Ranger, augmentation, overfit, resume); built with the trainer.
if(TARGET rbpsim_pose_train)
  rbpsim_add_test(NAME pose/train_test SRCS train_test.cc LINK_LIBS rbpsim_pose_train)
endif()

# `rbpsim pose-net` on the committed official-layout fixture, and bad input (exit code 2).
if(TARGET rbpsim)
  set(fixture ${PROJECT_SOURCE_DIR}/tests/pose/data/official_small)
  add_test(NAME pose/pose_net_cli
           COMMAND rbpsim pose-net --config ${fixture}/expected.json --weights ${fixture}/weights.pth
                   --points ${fixture}/points_0.npy --category mug)
  # p_green_R[0] recorded by tools/make_official_fixture.py: 0.66340571...
  set_tests_properties(pose/pose_net_cli PROPERTIES PASS_REGULAR_EXPRESSION "\"p_green_R\": \\[\n +0\\.66340")
  add_test(NAME pose/pose_net_cli_bad_weights
           COMMAND rbpsim pose-net --preset paper --weights ${fixture}/weights.pth
                   --points ${fixture}/points_0.npy --category mug)
  set_tests_properties(pose/pose_net_cli_bad_weights PROPERTIES
                       PASS_REGULAR_EXPRESSION "shape mismatch: posenet.rot_green.conv1.weight")
endif()
