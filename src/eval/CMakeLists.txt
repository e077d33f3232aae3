rbpsim_add_library(
  NAME rbpsim_eval
  SRCS average_precision.cc bootstrap_ci.cc box_iou.cc paired_tests.cc pose_error.cc record.cc regression.cc
       summary.cc
  PUBLIC_LINK_LIBS rbpsim_core)
