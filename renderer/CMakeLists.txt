# Embree ray-caster: triangles, instances, cameras; nothing of categories,
# torch or files (architecture.md). Only raycaster.cc includes Embree.
find_package(embree 3 REQUIRED)

rbpsim_add_library(
  NAME rbpsim_renderer
  SRCS raycaster.cc primitive_meshes.cc benchmark_scene.cc
  PUBLIC_LINK_LIBS rbpsim_core
  PRIVATE_LINK_LIBS embree TBB::tbb)
# -ffp-contract=off: no FMA contraction in the AVX-512 shading, whose
# operations must round as the SSE code does (bit-identical frames).
target_compile_options(rbpsim_renderer PRIVATE -fno-math-errno -ffp-contract=off)
