#pragma once
// The benchmark frame of issue 3: a 640x480 CAMERA25 view of 6 objects of
// ~10k triangles each (~60k in all) standing on a table plane, and the timing
// loop that `rbpsim bench` and tests/renderer/raycaster_bench.cc share, so the
// two report the same figures.

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "renderer/raycaster.h"

namespace rbpsim::renderer {

struct BenchmarkScene {
  RenderScene scene;
  Camera camera;
  size_t object_triangles = 0;  ///< sum over the 6 objects
  MeshId deform_mesh = -1;      ///< a ~10k-triangle mesh for the rebuild timing
};

/// Places 6 stored NOCS-frame meshes (ids may repeat: instancing) with the
/// given metric scales upright on a table (plane y = 0 of the world, 3 x 3 m)
/// in two rows of three (0.28 m apart, rows 0.34 m apart), seen from ~0.85 m
/// at ~45 degrees (CAMERA25).
BenchmarkScene MakeTableScene(Raycaster* raycaster, const std::vector<MeshId>& meshes,
                              const std::vector<double>& scales);

/// MakeTableScene of 2 procedural NOCS-frame meshes of ~10k triangles
/// (a bumpy sphere and a tessellated cylinder), 3 instances of each.
BenchmarkScene MakeBenchmarkScene(Raycaster* raycaster);

struct RaycasterBenchmarkOptions {
  int repeats = 30;  ///< timed frames per figure (the median is reported)
  int warmup = 3;    ///< untimed frames first
  void Check() const;
};

/// One figure: median wall-clock ms per call, and mean CPU ms per call summed
/// over all threads (core-ms; robust to other processes loading the machine).
struct Timing {
  double wall_ms = 0.0;
  double cpu_ms = 0.0;
};

struct RaycasterBenchmarkResult {
  int packet_width = 0;
  std::string description;  ///< Raycaster::Description(): packets, shading path, Embree ISA
  int64_t rays = 0;         ///< primary rays per frame (W * H)
  double hit_rate = 0.0;    ///< fraction of primary rays that hit
  size_t triangles = 0;     ///< object triangles in the frame
  Timing bare;              ///< bare rtcIntersect16/8 loop over the same tiles, nothing written
  Timing depth;             ///< RenderInto(DepthOnly)
  Timing all;               ///< RenderInto(all outputs, incl. amodal masks and stats of 6 objects)
  int64_t amodal_box_pixels = 0;  ///< pixels of the 6 amodal boxes (upper bound of extra rays)
  /// FrameDigest of the last depth-only and all-outputs frames: a change in
  /// the renderer that should not change frames must keep both.
  uint64_t depth_digest = 0;
  uint64_t all_digest = 0;
  Timing rebuild;  ///< UpdateMeshVertices of one ~10k-triangle mesh
  size_t rebuild_triangles = 0;

  double Mrays(double ms) const { return ms > 0 ? rays / (ms * 1e3) : 0.0; }
};

/// 64-bit FNV-1a hash of every output of `frame` (image sizes and bytes,
/// per-object stats, amodal masks and boxes): equal frames, equal digests.
uint64_t FrameDigest(const Frame& frame);

/// Times the frame built by `make_scene` (default MakeBenchmarkScene) in the
/// calling thread's TBB arena (set the thread count with core ThreadLimit).
RaycasterBenchmarkResult RunRaycasterBenchmark(
    const RaycasterBenchmarkOptions& options = {},
    const std::function<BenchmarkScene(Raycaster*)>& make_scene = MakeBenchmarkScene);

}  // namespace rbpsim::renderer
