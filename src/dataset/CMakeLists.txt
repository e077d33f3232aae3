# rbpsim_dataset: dataset files.
#  * image_io, bop_png, png_read, preview: EXR/PNG I/O and preview PNGs (core
#    only; usable alone). PNGs are written by bop_png.cc and read through
#    libpng (png_read.cc), not OpenCV's imgcodecs, whose ~110 shared libraries
#    would load at every start of rbpsim.
#  * BOP and NOCS-layout writers/readers: they write scene::Observation, so
#    they are built when the scene module has frame synthesis.
find_package(OpenCV REQUIRED COMPONENTS core imgproc)
find_package(OpenEXR REQUIRED)
find_package(PNG REQUIRED)
find_package(ZLIB REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBDEFLATE REQUIRED IMPORTED_TARGET libdeflate)  # bop_png.cc

set(DATASET_SRCS image_io.cc bop_png.cc png_read.cc preview.cc)
set(DATASET_LIBS rbpsim_core)
set(DATASET_PRIVATE_LIBS PNG::PNG ZLIB::ZLIB PkgConfig::LIBDEFLATE)
if(TARGET rbpsim_scene AND TARGET rbpsim_renderer AND TARGET rbpsim_shapes)
  list(APPEND DATASET_SRCS bop_models.cc bop_reader.cc render_job.cc bop_writer.cc
       frame_pngs.cc nocs_reader.cc nocs_writer.cc reader_checks.cc)
  list(APPEND DATASET_LIBS rbpsim_scene)
  list(APPEND DATASET_PRIVATE_LIBS TBB::tbb)
endif()

rbpsim_add_library(
  NAME rbpsim_dataset
  SRCS ${DATASET_SRCS}
  PUBLIC_LINK_LIBS ${DATASET_LIBS} nlohmann_json::nlohmann_json
  PRIVATE_LINK_LIBS opencv_core opencv_imgproc OpenEXR::OpenEXR ${DATASET_PRIVATE_LIBS})
