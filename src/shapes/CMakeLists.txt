find_package(assimp REQUIRED)
find_package(TinyGLTF REQUIRED)

rbpsim_add_library(
  NAME rbpsim_shapes
  SRCS shape_instance.cc param_space.cc mesh_builder.cc mesh_topology.cc gen_revolved.cc
       gen_boxy.cc generate.cc deform.cc gltf_io.cc mesh_import.cc priors.cc
  PUBLIC_LINK_LIBS rbpsim_core
  PRIVATE_LINK_LIBS assimp::assimp TinyGLTF::TinyGLTF nlohmann_json::nlohmann_json)
