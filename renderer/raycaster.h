#pragma once
// Embree ray-caster for depth, labels, NOCS maps, normals and per-object
// visibility (architecture.md, "renderer"). Embree stays behind a PImpl: this
// header does not include <embree3/rtcore.h> (raycaster_impl.h lists the
// files behind it).
//
// Meshes are stored once (AddMesh) and placed any number of times per frame
// as Embree instances, so a scene of many objects of one mesh costs one BVH.
// Primary rays go out in coherent 16-wide packets (8-wide without AVX-512)
// over small tiles, in parallel with TBB; every pixel is computed by the same
// arithmetic whatever the thread count, so frames are bit-identical across
// runs and thread counts.
//
// Usage:
//   Raycaster raycaster;
//   MeshId mug = raycaster.AddMesh(mug_mesh_in_nocs_frame);
//   RenderScene scene;
//   scene.objects.push_back({mug, camera_from_object, /*scale=*/0.12, /*instance_id=*/1, 6});
//   scene.supports.push_back(SupportPrimitive::Plane(camera_from_table, 2.0, 2.0));
//   Frame frame = raycaster.Render(scene, Camera::Real275());

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "core/camera.h"
#include "core/mesh.h"
#include "renderer/frame.h"
#include "renderer/render_scene.h"

namespace rbpsim::renderer {

/// BVH quality of the stored meshes (Embree RTC_BUILD_QUALITY_*): low builds
/// fastest (deforming meshes), high traces fastest (static meshes).
enum class BuildQuality { kLow, kMedium, kHigh };

struct RaycasterOptions {
  /// Every frame stores new meshes, so their BVH builds are paid per frame:
  /// low (Embree's Morton builder) built 8 robustness.yaml frames' meshes in
  /// 2.4 cpu-ms a frame against medium's 6.7 and cost 0.5 ms more in the main
  /// render (13.4 vs 12.9 ms): 19 % less for build + render (scratch driver,
  /// 1 thread, min of 5 alternating rounds, AMD EPYC Zen 5). The BVH decides
  /// only which face is reported where faces that share no edge meet at one
  /// depth (hit_geometry.h): 1 pixel of 48 train.yaml frames changed.
  BuildQuality mesh_build_quality = BuildQuality::kLow;
  /// Embree RTC_SCENE_FLAG_ROBUST: watertight at shared edges and vertices.
  /// Without it a ray can slip through a closed mesh (a 512x256 sphere showed
  /// one see-through pixel per frame); it costs ~8% on the benchmark frame.
  bool robust = true;
  /// Packet width: 0 = 16 where the CPU has AVX-512, else 8; or 16, 8, 4
  /// (rtcIntersect16/8/4) or 1 (single rays, rtcIntersect1) to force. Frames
  /// are the same bits at every width (depth and NOCS come from the hit
  /// triangle by one fixed formula, see hit_geometry.h), up to Embree picking
  /// another triangle at a shared edge (tests/renderer/cross_path_test.cc).
  int packet_width = 0;
  /// 16-wide packets on a CPU with AVX-512 (F, BW, DQ, VL): set up the rays
  /// and shade each packet in AVX-512 registers. Frames are bit-identical
  /// either way (the same IEEE operations per pixel); false runs the portable
  /// SSE code, for the tests that check this.
  bool avx512 = true;
  /// 8-wide packets on a CPU with AVX2 (the width a CPU without AVX-512
  /// gets): set up the rays and shade each packet in AVX2 registers
  /// (avx2_full_pass.cc). Frames are bit-identical either way; false runs the
  /// portable SSE code. On an AVX-512 host, packet_width=8 forces this path.
  bool avx2 = true;
  /// Embree's own kernels: "" = the best ISA the CPU has, or the highest to
  /// use (Embree's max_isa): "sse2", "sse4.2", "avx", "avx2", "avx512". To
  /// check on one host that frames do not depend on Embree's ISA.
  std::string embree_isa;
  /// The environment variable RBPSIM_RAYCASTER (e.g.
  /// "packet_width=8,avx512=0,embree_isa=avx2") overrides fields left at
  /// their defaults (packet_width 0, avx512 and avx2 true, embree_isa ""), in every
  /// Raycaster of the process: how the whole pipeline (rbpsim render / eval)
  /// is run on forced paths. Throws InputError on a malformed value.
  void ApplyEnvironment();
  void Check() const;
};

class Raycaster {
 public:
  explicit Raycaster(const RaycasterOptions& options = {});
  ~Raycaster();
  Raycaster(const Raycaster&) = delete;
  Raycaster& operator=(const Raycaster&) = delete;

  /// Stores a mesh (vertices in mesh units, e.g. the NOCS frame) and builds its BVH.
  /// \param face_parts optional, one label per face (0-based, e.g. 0 = body,
  ///        1 = mug handle); then ObjectStats count pixels per part.
  /// Throws InputError for an empty mesh, non-finite vertices, bad indices or a
  /// face_parts size that is not NumFaces(). Degenerate (zero-area) triangles
  /// are accepted and never hit.
  MeshId AddMesh(const TriangleMesh& mesh, const std::vector<uint16_t>& face_parts = {});

  /// Replaces the vertices of a stored mesh (same count, e.g. a deformed
  /// instance) and rebuilds its BVH. All instances of the mesh change.
  /// Throws InputError on a wrong count or non-finite vertices.
  void UpdateMeshVertices(MeshId mesh, const std::vector<Vec3f>& vertices);

  /// Renders one frame. Thread-safe with respect to other Render calls (not
  /// to AddMesh / UpdateMeshVertices). Throws InputError for a bad camera,
  /// unknown mesh, non-finite pose, non-positive scale, instance id 0 or a
  /// duplicate id. An empty scene gives an all-zero frame with no objects.
  Frame Render(const RenderScene& scene, const Camera& camera,
               const RenderOptions& options = {}) const;
  /// As Render, into an existing frame whose image buffers are reused when
  /// the size matches (no allocation or clearing per frame).
  void RenderInto(const RenderScene& scene, const Camera& camera, const RenderOptions& options,
                  Frame* frame) const;

  /// Benchmark baseline: the same packets over the same tiles and threads as
  /// Render, but the hits are only counted, nothing is written.
  /// \return number of primary rays that hit something.
  int64_t TraceBare(const RenderScene& scene, const Camera& camera,
                    const RenderOptions& options = {}) const;

  size_t NumMeshes() const;
  /// Triangles stored over all meshes added with AddMesh (instances add none).
  size_t NumStoredTriangles() const;
  /// Triangles of one mesh.
  size_t NumTriangles(MeshId mesh) const;
  /// Axis-aligned bounds of a stored mesh (mesh units, current vertices).
  void MeshBounds(MeshId mesh, Vec3f* lo, Vec3f* hi) const;
  /// A copy of the current vertices of a stored mesh.
  std::vector<Vec3f> MeshVertices(MeshId mesh) const;
  /// 16, 8, 4 or 1: the packet width in use.
  int PacketWidth() const;
  /// Whether packets are set up and shaded in AVX-512 registers.
  bool UsesAvx512Shading() const;
  bool UsesAvx2Shading() const;
  /// E.g. "embree 3.13.5, packets 16 (avx512 shading), mesh build medium, robust".
  std::string Description() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace rbpsim::renderer
