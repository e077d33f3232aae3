rbpsim_add_library(
  NAME rbpsim_core
  SRCS camera.cc category.cc error.cc fs.cc heap.cc log.cc mesh.cc pose.cc rng.cc shard.cc
  PUBLIC_LINK_LIBS Eigen3::Eigen fmt::fmt spdlog::spdlog
  PRIVATE_LINK_LIBS TBB::tbb)
