# The rbpsim binaries. Each module contributes its commands (cmd_<name>.cc); they
# are compiled in when the module's library is part of the build, and main.cc
# registers them under the matching RBPSIM_HAVE_<MODULE> definition.
#
# One CLI, two binaries. rbpsim links every module but src/pose, so that it
# starts in milliseconds: loading LibTorch (~230 shared libraries, 145 k symbol
# relocations, its operator registry) costs ~0.85 CPU-s at every start.
# rbpsim-torch links LibTorch too and adds what needs it: `train`, `pose-net`,
# `info` (LibTorch's BLAS), the bench sections train and pose, the estimators
# rbp: and torchscript:. rbpsim re-executes such a command line as rbpsim-torch,
# its sibling file (RequireLibTorch, commands.h), so users only ever call rbpsim.
set(APP_SRCS cmd_info.cc progress.cc)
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
# `rbpsim eval` runs the evaluation loop (src/harness: frames, estimators, eval folders).
rbpsim_app_module(rbpsim_harness RBPSIM_HAVE_EVAL cmd_eval.cc cmd_merge.cc)
# `rbpsim regress` compares eval folders (report files, eval statistics).
rbpsim_app_module(rbpsim_report RBPSIM_HAVE_REGRESS cmd_regress.cc)
# `rbpsim coverage`: augmentation coverage of a test suite (src/coverage).
rbpsim_app_module(rbpsim_coverage RBPSIM_HAVE_COVERAGE cmd_coverage.cc)
rbpsim_app_module(rbpsim_renderer RBPSIM_HAVE_RENDERER bench_renderer.cc)

# The commands both binaries share, compiled once.
add_library(rbpsim_app_commands OBJECT ${APP_SRCS})
target_link_libraries(rbpsim_app_commands PRIVATE ${APP_LIBS} rbpsim_warnings)
target_include_directories(rbpsim_app_commands PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_compile_definitions(rbpsim_app_commands PRIVATE RBPSIM_VERSION="${PROJECT_VERSION}" ${APP_DEFS})

# main.cc (which commands it registers, RequireLibTorch) and cmd_bench.cc (which
# sections it has) are compiled once per binary.
# rbpsim_app_binary(<target> <definitions> <sources> <libraries>)
function(rbpsim_app_binary target defs srcs libs)
  add_executable(${target} main.cc cmd_bench.cc ${srcs})
  target_link_libraries(${target} PRIVATE rbpsim_app_commands ${libs} rbpsim_warnings)
  target_include_directories(${target} PRIVATE ${PROJECT_SOURCE_DIR}/src)
  target_compile_definitions(${target} PRIVATE RBPSIM_VERSION="${PROJECT_VERSION}" ${defs})
endfunction()

if(TARGET rbpsim_pose)
  set(TORCH_SRCS cmd_pose_net.cc bench_pose.cc)
  set(TORCH_LIBS rbpsim_pose)
  set(TORCH_DEFS RBPSIM_HAVE_POSE)
  if(TARGET rbpsim_harness_libtorch)  # rbp: and torchscript: for eval and coverage
    list(APPEND TORCH_LIBS rbpsim_harness_libtorch)
    list(APPEND TORCH_DEFS RBPSIM_HAVE_LIBTORCH_ESTIMATORS)
  endif()
  # `rbpsim train` needs the trainer (pose) and on-the-fly frames (scene).
  if(TARGET rbpsim_pose_train AND TARGET rbpsim_scene)
    list(APPEND TORCH_SRCS cmd_train.cc train_source.cc bench_train.cc)
    list(APPEND TORCH_LIBS rbpsim_pose_train)
    list(APPEND TORCH_DEFS RBPSIM_HAVE_TRAIN)
  endif()
  rbpsim_app_binary(rbpsim-torch "${APP_DEFS};${TORCH_DEFS};RBPSIM_LINKS_LIBTORCH"
                    "${TORCH_SRCS}" "${APP_LIBS};${TORCH_LIBS}")
  rbpsim_app_binary(rbpsim "${APP_DEFS};RBPSIM_TORCH_BINARY=\"rbpsim-torch\"" "" "${APP_LIBS}")
  # Building rbpsim builds the binary it hands LibTorch's commands to.
  add_dependencies(rbpsim rbpsim-torch)
else()
  rbpsim_app_binary(rbpsim "${APP_DEFS}" "" "${APP_LIBS}")
endif()
