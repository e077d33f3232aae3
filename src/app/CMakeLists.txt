# The rbpsim binary. Each module contributes its commands (cmd_<name>.cc); they
# are compiled in when the module's library is part of the build, and main.cc
# registers them under the matching RBPSIM_HAVE_<MODULE> definition.
set(APP_SRCS main.cc cmd_info.cc progress.cc)
set(APP_LIBS rbpsim_core CLI11::CLI11 TBB::tbb nlohmann_json::nlohmann_json)
set(APP_DEFS "")

# rbpsim_app_module(<library target> <definition> <command sources...>)
macro(rbpsim_app_module target definition)
  if(TARGET ${target})
    list(APPEND APP_SRCS ${ARGN})
    list(APPEND APP_LIBS ${target})
    list(APPEND APP_DEFS ${definition})
  endif()
endmacro()

# One line per module, e.g.:
# rbpsim_app_module(rbpsim_shapes RBPSIM_HAVE_SHAPES cmd_shapes.cc cmd_priors.cc)
rbpsim_app_module(rbpsim_shapes RBPSIM_HAVE_SHAPES cmd_shapes.cc cmd_priors.cc bench_shapes.cc)
# `rbpsim report` writes the HTML page of an eval run folder (report only).
rbpsim_app_module(rbpsim_report RBPSIM_HAVE_REPORT cmd_report.cc)
# `rbpsim shapes --preview` ray-casts the contact sheet (renderer), writes it
# with the dataset PNG writer and labels the tiles with OpenCV.
if(TARGET rbpsim_shapes AND TARGET rbpsim_renderer AND TARGET rbpsim_dataset)
  find_package(OpenCV REQUIRED COMPONENTS core imgproc)
  list(APPEND APP_LIBS rbpsim_renderer rbpsim_dataset opencv_core opencv_imgproc)
  list(APPEND APP_DEFS RBPSIM_HAVE_SHAPES_PREVIEW)
endif()
# `rbpsim render` needs frame synthesis (scene with shapes + renderer) and the dataset writers.
if(TARGET rbpsim_dataset AND TARGET rbpsim_renderer AND TARGET rbpsim_shapes)
  rbpsim_app_module(rbpsim_scene RBPSIM_HAVE_SCENE cmd_render.cc bench_synthesis.cc)
  list(APPEND APP_LIBS rbpsim_dataset)
endif()
# `rbpsim train` needs the trainer (pose) and on-the-fly frames (scene).
if(TARGET rbpsim_pose_train AND TARGET rbpsim_scene)
  list(APPEND APP_SRCS cmd_train.cc train_source.cc bench_train.cc)
  list(APPEND APP_LIBS rbpsim_pose_train rbpsim_scene)
  list(APPEND APP_DEFS RBPSIM_HAVE_TRAIN)
endif()
rbpsim_app_module(rbpsim_pose RBPSIM_HAVE_POSE cmd_pose_net.cc bench_pose.cc)
# `rbpsim eval` runs the evaluation loop (src/harness: frames, estimators, eval folders).
rbpsim_app_module(rbpsim_harness RBPSIM_HAVE_EVAL cmd_eval.cc cmd_merge.cc)
# `rbpsim regress` compares eval folders (report files, eval statistics).
rbpsim_app_module(rbpsim_report RBPSIM_HAVE_REGRESS cmd_regress.cc)
# `rbpsim coverage`: augmentation coverage of a test suite (src/coverage).
rbpsim_app_module(rbpsim_coverage RBPSIM_HAVE_COVERAGE cmd_coverage.cc)
# `rbpsim bench` is always built; each module adds its section (bench_<module>.cc,
# listed on the module's line above) under its RBPSIM_HAVE_ definition.
list(APPEND APP_SRCS cmd_bench.cc)
rbpsim_app_module(rbpsim_renderer RBPSIM_HAVE_RENDERER bench_renderer.cc)

add_executable(rbpsim ${APP_SRCS})
target_link_libraries(rbpsim PRIVATE ${APP_LIBS} rbpsim_warnings)
target_include_directories(rbpsim PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_compile_definitions(rbpsim PRIVATE RBPSIM_VERSION="${PROJECT_VERSION}" ${APP_DEFS})
