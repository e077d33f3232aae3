rbpsim_add_library(
  NAME rbpsim_report
  SRCS compare_report.cc examples_doc.cc metrics_json.cc records_io.cc regress_report.cc html_report.cc metrics_doc.cc sweep_axes.cc
       svg_plot.cc train_report.cc
  PUBLIC_LINK_LIBS rbpsim_eval nlohmann_json::nlohmann_json)
