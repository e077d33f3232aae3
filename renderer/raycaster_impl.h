#pragma once
// Internal to rbpsim_renderer (not part of its API; include only from
// renderer/*.cc): the state behind Raycaster's PImpl, which the pass files
// share. A stored mesh is one Embree scene (so it can be instanced), a frame
// is a top-level scene of instances plus a table saying what each instance
// geomID means. Where each part lives:
//   raycaster.cc         API, mesh storage, scene validation and building
//   full_pass.cc         the visible-surface pass (RenderN) and the bare loop
//   portable_shading.cc  per-packet shading with SSE (any x86-64 CPU)
//   amodal_pass.cc       per-object amodal counts and masks
//   avx512_full_pass.cc  AVX-512 set-up and shading of the full pass
//   avx512_amodal.cc     AVX-512 lane selection and tracing of the amodal pass
//   avx2_full_pass.cc    AVX2 set-up and shading of the full pass (8-wide)
//   avx2_amodal.cc       AVX2 lane selection and tracing of the amodal pass
// The avx512_*.cc files alone are compiled with -mavx512*, the avx2_*.cc
// files alone with -mavx2; they are called only when the CPU has the ISA
// (Impl::avx512, Impl::avx2, checked at run time).

#include <embree3/rtcore.h>
#include <pmmintrin.h>
#include <xmmintrin.h>

#include <cstdint>
#include <memory>
#include <utility>
#include <vector>

#include "core/mesh.h"
#include "core/types.h"
#include "renderer/raycaster.h"

namespace rbpsim::renderer {

// Sets flush-to-zero and denormals-are-zero for the current thread (Embree's
// CPU recommendation: denormals slow traversal) and restores MXCSR on exit.
class FlushDenormalsScope {
 public:
  FlushDenormalsScope() : saved_(_mm_getcsr()) {
    _MM_SET_FLUSH_ZERO_MODE(_MM_FLUSH_ZERO_ON);
    _MM_SET_DENORMALS_ZERO_MODE(_MM_DENORMALS_ZERO_ON);
  }
  ~FlushDenormalsScope() { _mm_setcsr(saved_); }

 private:
  unsigned int saved_;
};

// Releases an Embree scene at the end of a frame.
struct SceneHandle {
  RTCScene scene = nullptr;
  SceneHandle() = default;
  explicit SceneHandle(RTCScene s) : scene(s) {}
  SceneHandle(SceneHandle&& o) noexcept : scene(o.scene) { o.scene = nullptr; }
  SceneHandle& operator=(SceneHandle&& o) noexcept {
    std::swap(scene, o.scene);
    return *this;
  }
  SceneHandle(const SceneHandle&) = delete;
  ~SceneHandle() {
    if (scene) rtcReleaseScene(scene);
  }
};

// A stored mesh: an Embree scene holding one triangle geometry (geomID 0),
// which instances reference. Vertex and index buffers are Embree-owned (they
// carry the padding Embree's SIMD loads need) and read back for shading.
struct MeshRecord {
  RTCScene scene = nullptr;
  RTCGeometry geometry = nullptr;
  float* vertices = nullptr;          // 3 floats per vertex
  const uint32_t* indices = nullptr;  // 3 per face
  size_t num_vertices = 0;
  size_t num_faces = 0;
  std::vector<float> face_normals;  // 3 per face, unit; 0 for degenerate faces
  std::vector<uint16_t> parts;      // per face, or empty
  std::vector<int32_t> part_plus1;  // parts + 1 as 32-bit lanes, or empty
  // Per face, one 64-byte line for the AVX-512 shading's gathers (all of a
  // hit's data in one cache line, no vertex-index indirection): a (3 floats),
  // the triangle's heights over the edges opposite a, b and c (3; the tie
  // pre-test, hit_geometry.h), 3 unused, face normal n (3), part + 1 (int32
  // bits, 0 = none), 1 unused, and at float 14 the plane offset n . a as a
  // double (the hit's depth and NOCS come from n and n . a).
  static constexpr int kRecord = 16;
  static constexpr int kRecordHeights = 3;
  static constexpr int kRecordNormal = 9;
  static constexpr int kRecordPart = 12;
  static constexpr int kRecordPlaneOffset = 14;  // double, 8-byte aligned
  // The faces around each vertex (CSR: faces fan_faces[fan_offset[v] ..
  // fan_offset[v + 1]), ascending), for the tie rule at shared edges and
  // vertices (ResolveTie).
  std::vector<uint32_t> fan_offset, fan_faces;
  float diagonal = 0.0f;  // of the bounds
  // Every face has the same normal and plane offset, bit for bit (the table
  // quad): a packet on it needs no per-lane look-up.
  bool one_plane = false;
  std::vector<float> record_storage;
  float* face_records = nullptr;  // 64-byte aligned, inside record_storage
  int num_parts = 0;
  Vec3f lo = Vec3f::Zero(), hi = Vec3f::Zero();

  // Face normals, face records and bounds from the current vertices.
  void RecomputeNormalsAndBounds();
};

// What a hit on instance geomID i means, for one frame.
struct InstanceInfo {
  const MeshRecord* mesh = nullptr;
  int object_index = -1;  // -1 = support geometry
  uint16_t instance_id = 0;
  uint16_t category_id = 0;
  Mat3f normal_from_mesh;  // inverse transpose of the linear part (up to scale)
  bool flat = false;       // support plane: one normal for every face
  Vec3f flat_normal = Vec3f::Zero();
  float flat_inv_length = 0.0f;  // 1 / |flat_normal| as the shading computes it
  Mat3f linear;                  // camera_from_mesh linear part (R * scale)
  Vec3f translation;
  // The hit formula's per-instance terms (hit_geometry.h), in double from
  // the float transform Embree was given: mesh_from_camera = linear^-1
  // (row-major) and the camera centre in mesh units, -linear^-1 translation.
  double mesh_from_camera[9] = {};
  double camera_in_mesh[3] = {};
  // For a mesh with one_plane: its plane in camera coordinates (w, c), as
  // CameraPlane computes it per pixel for other meshes.
  double plane_in_camera[4] = {};
  // The tie rule's distance (hit_geometry.h), mesh units.
  double tie_epsilon = 0.0;
};

// Embree geometry masks: object k < kMaskedObjects has bit k + 1 alone, so a
// ray with mask AmodalRayMask(k) hits only that object; supports and the
// later objects share bit 0. The full pass's rays have every bit set.
constexpr int kMaskedObjects = 31;
inline unsigned AmodalRayMask(int object_index) {
  return object_index >= 0 && object_index < kMaskedObjects ? 2u << object_index : 1u;
}

struct Raycaster::Impl {
  RaycasterOptions options;
  RTCDevice device = nullptr;
  int packet_width = 16;  // 16, 8, 4, or 1 (4-wide rows traced ray by ray)
  bool avx512 = false;    // 16-wide packets set up and shaded in AVX-512 registers
  bool avx2 = false;      // 8-wide packets set up and shaded in AVX2 registers
  std::vector<std::unique_ptr<MeshRecord>> meshes;  // user meshes
  MeshRecord quad, box, cylinder;                   // support prototypes
  size_t stored_triangles = 0;

  ~Impl() {
    for (auto& m : meshes) Release(m.get());
    Release(&quad);
    Release(&box);
    Release(&cylinder);
    if (device) rtcReleaseDevice(device);
  }

  static void Release(MeshRecord* m) {
    if (m->scene) rtcReleaseScene(m->scene);
    m->scene = nullptr;
  }

  // Copies the mesh into Embree-owned buffers, builds its BVH and the face
  // records the shading reads.
  void Build(const TriangleMesh& mesh, MeshRecord* rec);
  const MeshRecord& Support(SupportKind kind) const;

  // Validates the scene and lists what each instance geomID means.
  std::vector<InstanceInfo> Instances(const RenderScene& scene) const;

  // A top-level scene of instances: all of them, or only `only` (>= 0).
  // Each instance carries the Embree geometry mask AmodalRayMask gives, so
  // that a ray with that mask sees only its object.
  SceneHandle MakeScene(const std::vector<InstanceInfo>& infos, int only = -1) const;

  template <int N>
  void RenderN(const RenderScene& scene, const Camera& camera, const RenderOptions& options,
               Frame* frame) const;
  template <int N>
  int64_t TraceBareN(const RenderScene& scene, const Camera& camera,
                     const RenderOptions& options) const;
  // `top` is the frame's scene (MakeScene(infos)): the amodal rays of the
  // first kMaskedObjects objects are traced in it with their object's mask,
  // the others against a one-instance scene.
  template <int N>
  void AmodalPass(const std::vector<InstanceInfo>& infos, const Camera& camera,
                  const RenderOptions& options, RTCScene top, Frame* frame) const;
};

}  // namespace rbpsim::renderer
