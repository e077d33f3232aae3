# Embree ray-caster: triangles, instances, cameras; nothing of categories,
# torch or files (architecture.md). Embree stays inside the library's .cc
# files and its internal headers (raycaster.h does not include it).
find_package(embree 3 REQUIRED)

rbpsim_add_library(
  NAME rbpsim_renderer
  SRCS raycaster.cc full_pass.cc portable_shading.cc visible_stats.cc amodal_pass.cc
       screen_hull.cc avx512_full_pass.cc avx512_amodal.cc avx2_full_pass.cc avx2_amodal.cc
       primitive_meshes.cc
       benchmark_scene.cc
  PUBLIC_LINK_LIBS rbpsim_core
  PRIVATE_LINK_LIBS embree TBB::tbb)
# -ffp-contract=off: no FMA contraction in the AVX-512 shading, whose
# operations must round as the SSE code does (bit-identical frames).
target_compile_options(rbpsim_renderer PRIVATE -fno-math-errno -ffp-contract=off)
# The AVX-512 kernels, and nothing else, are built for AVX-512; they run only
# where the CPU has it (Raycaster checks at run time), so the library still
# runs on any x86-64 CPU. -mfma only because Eigen's headers refuse
# -mavx512f without it; -ffp-contract=off keeps the kernels' products and
# sums unfused, and they do no Eigen arithmetic.
set_source_files_properties(avx512_full_pass.cc avx512_amodal.cc PROPERTIES
  COMPILE_OPTIONS "-mavx512f;-mavx512bw;-mavx512dq;-mavx512vl;-mfma")
# The AVX2 kernels likewise, for CPUs with AVX2 but not AVX-512: -mavx2 and
# no -mfma, so the kernels cannot fuse a product and a sum (bit-identical
# frames; they #error if __FMA__ is defined).
set_source_files_properties(avx2_full_pass.cc avx2_amodal.cc PROPERTIES COMPILE_OPTIONS "-mavx2")
