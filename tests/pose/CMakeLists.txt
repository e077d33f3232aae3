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
