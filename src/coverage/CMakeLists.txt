# rbpsim_coverage: how well a training augmentation covers a test suite's
# shapes (Chamfer / box ratio / lid angle to the nearest training shapes) and
# conditions (factor ranges). Reads suites through src/scene (its parser and
# deformation ranges), draws shapes with src/shapes, writes the page with
# src/report's SVG helpers; relates accuracy (src/eval records) to coverage and
# searches breaking points (the caller evaluates, e.g. through src/harness);
# renders shape previews with the renderer, PNG through src/dataset; no torch.
find_package(nanoflann REQUIRED)
find_package(TBB REQUIRED)

if(NOT TARGET rbpsim_scene OR NOT TARGET rbpsim_shapes OR NOT TARGET rbpsim_report
   OR NOT TARGET rbpsim_renderer OR NOT TARGET rbpsim_eval OR NOT TARGET rbpsim_dataset)
  message(STATUS "rbpsim_coverage skipped: needs the scene (with renderer), shapes, eval, dataset and report modules")
  return()
endif()

rbpsim_add_library(
  NAME rbpsim_coverage
  SRCS point_set.cc shape_coverage.cc conditions.cc suite_coverage.cc coverage_doc.cc trend.cc
       accuracy.cc breaking_point.cc breaking_axes.cc preview.cc
  PUBLIC_LINK_LIBS rbpsim_core rbpsim_shapes rbpsim_scene rbpsim_eval nlohmann_json::nlohmann_json
  PRIVATE_LINK_LIBS rbpsim_report rbpsim_renderer rbpsim_dataset nanoflann::nanoflann TBB::tbb)
