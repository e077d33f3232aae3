# rbpsim_scene: sensor and segmentation-error models, scene-suite parsing and,
# once shapes and the renderer are part of the build, frame synthesis.
find_package(yaml-cpp REQUIRED)

set(SCENE_SRCS
  distance_transform.cc
  fast_normal.cc
  segmentation.cc
  sensor.cc
  sensor_dropout.cc
  sensor_noise.cc
  suite.cc
  suite_parse.cc
  yaml_reader.cc)

set(SCENE_LIBS rbpsim_core)
# Scene sampling and frame synthesis need the shape generators and the
# ray-caster; without them the library still offers suites and sensor models.
if(TARGET rbpsim_shapes AND TARGET rbpsim_renderer)
  list(APPEND SCENE_SRCS occluder_search.cc sampler.cc synthesis.cc)
  list(APPEND SCENE_LIBS rbpsim_shapes rbpsim_renderer)
endif()

rbpsim_add_library(
  NAME rbpsim_scene
  SRCS ${SCENE_SRCS}
  PUBLIC_LINK_LIBS ${SCENE_LIBS}
  PRIVATE_LINK_LIBS yaml-cpp)
