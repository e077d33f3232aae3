# Torch-free tests (fast to build; also in a -DRBPSIM_WITH_TORCH=OFF build).
foreach(name rotation_test preprocess_test point_io_test pickle_reader_test torch_archive_test)
  rbpsim_add_test(NAME pose/${name} SRCS ${name}.cc LINK_LIBS rbpsim_pose_base)
endforeach()
if(NOT TARGET rbpsim_pose)
  return()
endif()
rbpsim_add_test(NAME pose/estimator_test SRCS estimator_test.cc LINK_LIBS rbpsim_pose)
# Tests that use the LibTorch modules directly.
foreach(name gcn3d_test gcn3d_grad_test network_test official_fixture_test checkpoint_test
             blas_test torchscript_estimator_test)
  rbpsim_add_test(NAME pose/${name} SRCS ${name}.cc LINK_LIBS rbpsim_pose nlohmann_json::nlohmann_json)
endforeach()

# Latency benchmark (not a test): build with `--target pose_bench`.
add_executable(pose_bench pose_bench.cc)
target_link_libraries(pose_bench PRIVATE rbpsim_pose rbpsim_warnings)

# Training, built with the trainer: the losses and Ranger (LibTorch), the
# augmentation and the trainer itself (schedule, overfit, resume; torch-free).
if(TARGET rbpsim_pose_train)
  foreach(name losses_test ranger_test augment_test trainer_test)
    rbpsim_add_test(NAME pose/${name} SRCS ${name}.cc LINK_LIBS rbpsim_pose_train)
  endforeach()
  rbpsim_add_test(NAME pose/train_fused_test SRCS train_fused_test.cc LINK_LIBS rbpsim_pose_train)
endif()
# `rbpsim train` requeued after SIGTERM with the same command line resumes bit-exactly.
if(TARGET rbpsim_pose_train AND TARGET rbpsim)
  rbpsim_add_test(NAME pose/train_requeue_test SRCS train_requeue_test.cc LINK_LIBS rbpsim_core)
  target_compile_definitions(pose_train_requeue_test PRIVATE RBPSIM_BINARY="$<TARGET_FILE:rbpsim>")
  add_dependencies(pose_train_requeue_test rbpsim)
  set_tests_properties(pose/train_requeue_test PROPERTIES ENVIRONMENT OMP_WAIT_POLICY=PASSIVE)
endif()

# The paper-size check of pose/official_fixture_test runs as its own CTest test on
# a fixture that the setup test builds with tools/make_official_fixture.py (skipped,
# and the check with it, when /usr/bin/python3 has no torch).
set(paper_fixture ${CMAKE_CURRENT_BINARY_DIR}/rbp_paper_fixture)
add_test(NAME pose/paper_fixture_setup
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/make_paper_fixture.sh
                 ${PROJECT_SOURCE_DIR}/tools/make_official_fixture.py ${paper_fixture})
set_tests_properties(pose/paper_fixture_setup PROPERTIES
                     FIXTURES_SETUP rbp_paper_fixture SKIP_RETURN_CODE 77 TIMEOUT 600)
add_test(NAME pose/official_fixture_paper
         COMMAND pose_official_fixture_test --gtest_filter=OfficialFixture.PaperSize*
         WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(pose/official_fixture_paper PROPERTIES
                     FIXTURES_REQUIRED rbp_paper_fixture
                     ENVIRONMENT "RBPSIM_PAPER_FIXTURE=${paper_fixture};OMP_WAIT_POLICY=PASSIVE"
                     SKIP_REGULAR_EXPRESSION "\\[  SKIPPED \\]" TIMEOUT 600)

# The official network code itself on the same fixture, against the fixture and
# `rbpsim pose-net`: runs when RBPSIM_OFFICIAL_RBP_POSE names a checkout of
# lolrudy/RBP_Pose that the user fetched (skipped otherwise).
if(TARGET rbpsim)
  add_test(NAME pose/official_code_agreement
           COMMAND sh -c "test -x /usr/bin/python3 || exit 77; exec /usr/bin/python3 \"$@\"" sh
                   ${PROJECT_SOURCE_DIR}/tools/compare_official_posenet.py
                   --fixture ${paper_fixture} --rbpsim $<TARGET_FILE:rbpsim>)
  set_tests_properties(pose/official_code_agreement PROPERTIES
                       FIXTURES_REQUIRED rbp_paper_fixture SKIP_RETURN_CODE 77 TIMEOUT 600
                       ENVIRONMENT OMP_WAIT_POLICY=PASSIVE)
endif()

# `rbpsim pose-net` and `rbpsim info` run as a user would: exit codes, every printed
# value against the committed fixture, hostile point clouds and checkpoints.
if(TARGET rbpsim)
  rbpsim_add_test(NAME pose/cli_test SRCS cli_test.cc
                  LINK_LIBS rbpsim_pose nlohmann_json::nlohmann_json)
  target_compile_definitions(pose_cli_test PRIVATE RBPSIM_BINARY="$<TARGET_FILE:rbpsim>")
  add_dependencies(pose_cli_test rbpsim)
  set_tests_properties(pose/cli_test PROPERTIES TIMEOUT 300)
endif()
