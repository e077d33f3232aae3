rbpsim_add_library(
  NAME rbpsim_baselines
  SRCS icp.cc kd_tree.cc oracle.cc
  PUBLIC_LINK_LIBS rbpsim_core)
