# rbpsim_dataset: dataset files.
#  * image_io, preview: EXR/PNG I/O and preview PNGs (core only; usable alone).
#  * BOP and NOCS-layout writers/readers: they write scene::Observation, so
#    they are built when the scene module has frame synthesis.
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
find_package(OpenEXR REQUIRED)

set(DATASET_SRCS image_io.cc preview.cc)
set(DATASET_LIBS rbpsim_core)
if(TARGET rbpsim_scene AND TARGET rbpsim_renderer AND TARGET rbpsim_shapes)
  list(APPEND DATASET_SRCS bop_models.cc bop_png.cc bop_reader.cc render_job.cc bop_writer.cc
       frame_pngs.cc nocs_reader.cc nocs_writer.cc reader_checks.cc)
  list(APPEND DATASET_LIBS rbpsim_scene)
  find_package(ZLIB REQUIRED)
  find_package(PkgConfig REQUIRED)
  pkg_check_modules(LIBDEFLATE REQUIRED IMPORTED_TARGET libdeflate)  # bop_png.cc
  set(DATASET_PRIVATE_LIBS TBB::tbb ZLIB::ZLIB PkgConfig::LIBDEFLATE)
endif()

rbpsim_add_library(
  NAME rbpsim_dataset
  SRCS ${DATASET_SRCS}
  PUBLIC_LINK_LIBS ${DATASET_LIBS} nlohmann_json::nlohmann_json
  PRIVATE_LINK_LIBS opencv_core opencv_imgproc opencv_imgcodecs OpenEXR::OpenEXR ${DATASET_PRIVATE_LIBS})
