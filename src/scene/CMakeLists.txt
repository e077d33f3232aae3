# rbpsim_scene: sensor and segmentation-error models, scene-suite parsing and,
# once shapes and the renderer are part of the build, frame synthesis.
find_package(yaml-cpp REQUIRED)

set(SCENE_SRCS
  distance_transform.cc
  segmentation.cc
  sensor.cc
  sensor_dropout.cc
  sensor_noise.cc
  suite.cc
  suite_parse.cc
  yaml_reader.cc)

rbpsim_add_library(
  NAME rbpsim_scene
  SRCS ${SCENE_SRCS}
  PUBLIC_LINK_LIBS rbpsim_core
  PRIVATE_LINK_LIBS yaml-cpp)
