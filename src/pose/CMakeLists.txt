find_package(ZLIB REQUIRED)  # deflated records of a torch zip archive

# rbpsim_pose_base: the torch-free helpers (configs, rotations, pooling, GCN
# kernels, the .pth pickle reader and zip check, point-cloud files, preprocessing). Built even
# with -DRBPSIM_WITH_TORCH=OFF, so the sanitizer build and the fuzz targets
# (issue 16) cover the parsers of outside input without LibTorch.
rbpsim_add_library(
  NAME rbpsim_pose_base
  SRCS net_config.cc rotation.cc pool_subset.cc gcn3d_kernels.cc gcn3d_grad_kernels.cc
       pickle_reader.cc torch_archive.cc point_io.cc preprocess.cc
  PUBLIC_LINK_LIBS rbpsim_core
  PRIVATE_LINK_LIBS nlohmann_json::nlohmann_json ZLIB::ZLIB)
if(NOT RBPSIM_WITH_TORCH)
  return()
endif()

# rbpsim_pose: RBP-Pose in LibTorch. Only this module includes torch headers.
# Debian's libtorch-dev installs TorchConfig.cmake in /usr/lib/x86_64-linux-gnu/cmake/Torch.
# GLOBAL: the imported torch targets must be visible where rbpsim_pose is linked (src/app, tests/pose).
find_package(Torch REQUIRED GLOBAL)

# The torch translation units (~20 s each).
rbpsim_add_library(
  NAME rbpsim_pose
  SRCS gcn3d.cc gcn3d_autograd.cc posenet.cc fast_inference.cc checkpoint.cc rbp_pose.cc
       torchscript_estimator.cc
  PUBLIC_LINK_LIBS rbpsim_pose_base ${TORCH_LIBRARIES}
  PRIVATE_LINK_LIBS nlohmann_json::nlohmann_json TBB::tbb)

# Training (losses, Ranger, augmentation, trainer). Needs the shapes module's
# deformations for the shape augmentation.
if(TARGET rbpsim_shapes)
  rbpsim_add_library(
    NAME rbpsim_pose_train
    SRCS sample_source.cc augment.cc losses.cc ranger.cc trainer.cc
    PUBLIC_LINK_LIBS rbpsim_pose rbpsim_shapes
    PRIVATE_LINK_LIBS nlohmann_json::nlohmann_json)
endif()
