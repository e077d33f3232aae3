# rbpsim_harness: the evaluation loop (suite or dataset -> estimator -> records),
# the estimator registry and eval folders; what `eval` and `regress` share.
# Needs frame synthesis (scene with shapes + renderer), the baselines and the
# report writers; reads datasets when the dataset module is built. It does not
# link src/pose: rbpsim_harness_libtorch (below) adds rbp:PATH and
# torchscript:PATH to the binaries that link LibTorch (estimators.h).
if(NOT (TARGET rbpsim_scene AND TARGET rbpsim_shapes AND TARGET rbpsim_renderer
        AND TARGET rbpsim_baselines AND TARGET rbpsim_report))
  return()
endif()

# BuildCommit(): regenerated on every build, rewritten only when it changes.
set(BUILD_INFO_CC ${CMAKE_CURRENT_BINARY_DIR}/build_info.cc)
set(BUILD_INFO_CMD ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DOUT=${BUILD_INFO_CC}
    -P ${CMAKE_CURRENT_SOURCE_DIR}/build_info.cmake)
execute_process(COMMAND ${BUILD_INFO_CMD})
add_custom_target(rbpsim_build_info COMMAND ${BUILD_INFO_CMD} BYPRODUCTS ${BUILD_INFO_CC})

set(HARNESS_SRCS estimators.cc example_frames.cc exec_estimator.cc eval_folder.cc eval_loop.cc eval_shard.cc frame_loop.cc ${BUILD_INFO_CC})
set(HARNESS_LIBS rbpsim_scene rbpsim_shapes rbpsim_baselines rbpsim_report rbpsim_eval)
if(TARGET rbpsim_dataset AND TARGET rbpsim_scene)
  list(APPEND HARNESS_SRCS eval_data.cc)
  list(APPEND HARNESS_LIBS rbpsim_dataset)
  set(HARNESS_HAVE_PNG ON)
else()
  list(APPEND HARNESS_SRCS eval_data_stub.cc)
endif()
rbpsim_add_library(
  NAME rbpsim_harness
  SRCS ${HARNESS_SRCS}
  PUBLIC_LINK_LIBS ${HARNESS_LIBS}
  PRIVATE_LINK_LIBS TBB::tbb nlohmann_json::nlohmann_json)
add_dependencies(rbpsim_harness rbpsim_build_info)
if(HARNESS_HAVE_PNG)
  target_compile_definitions(rbpsim_harness PRIVATE RBPSIM_HARNESS_HAVE_PNG)
endif()
if(TARGET rbpsim_pose)
  rbpsim_add_library(
    NAME rbpsim_harness_libtorch
    SRCS libtorch_estimators.cc
    PUBLIC_LINK_LIBS rbpsim_harness rbpsim_pose)
endif()
