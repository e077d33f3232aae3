// Raycaster's API and its mesh and scene management: meshes stored as
// Embree scenes (so they can be instanced) with the per-face records the
// shading reads, validation of a RenderScene, and the per-frame top-level
// scene of instances. The passes of a frame live in full_pass.cc and
// amodal_pass.cc (see raycaster_impl.h for the map of the files).

#include "renderer/raycaster.h"

#include <embree3/rtcore.h>
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <iterator>
#include <string>

#include "core/error.h"
#include "core/parallel.h"
#include "renderer/hit_geometry.h"
#include "renderer/portable_shading.h"
#include "renderer/primitive_meshes.h"
#include "renderer/raycaster_impl.h"

namespace rbpsim::renderer {
namespace {

void EmbreeError(void* /*user*/, RTCError code, const char* message) {
  spdlog::error("embree error {}: {}", static_cast<int>(code), message ? message : "");
}

// Builds a scene's BVH. Embree builds with TBB tasks in its caller's task
// group, so inside a cancelled group (see core/parallel.h) the build stops
// early and the scene stays uncommitted: every ray of the frame then misses,
// with only a logged error. Committing from a task of an isolated group keeps
// the build whole, and an error Embree still reports is thrown.
void CommitScene(RTCDevice device, RTCScene scene) {
  ParallelFor(0, 1, [&](int) {
    FlushDenormalsScope ftz;
    rtcCommitScene(scene);
  });
  const RTCError error = rtcGetDeviceError(device);
  if (error != RTC_ERROR_NONE)
    throw std::runtime_error(
        fmt::format("embree: rtcCommitScene failed (error {})", static_cast<int>(error)));
}

RTCBuildQuality ToEmbree(BuildQuality q) {
  switch (q) {
    case BuildQuality::kLow:
      return RTC_BUILD_QUALITY_LOW;
    case BuildQuality::kMedium:
      return RTC_BUILD_QUALITY_MEDIUM;
    case BuildQuality::kHigh:
      return RTC_BUILD_QUALITY_HIGH;
  }
  return RTC_BUILD_QUALITY_MEDIUM;
}

const char* Name(BuildQuality q) {
  switch (q) {
    case BuildQuality::kLow:
      return "low";
    case BuildQuality::kMedium:
      return "medium";
    case BuildQuality::kHigh:
      return "high";
  }
  return "?";
}

Mat3f ToFloat(const Mat3d& m) { return m.cast<float>(); }

// n . a of a face in double (hit_geometry.h), in this order.
double PlaneOffset(const float* n, const float* a) {
  const double n0 = n[0], n1 = n[1], n2 = n[2];
  return (n0 * a[0] + n1 * a[1]) + n2 * a[2];
}

// The hit formula's per-instance terms (hit_geometry.h): the inverse of the
// float linear part Embree was given, in double, and the camera centre in
// mesh units. Cofactors written out (not Eigen's inverse, whose code path
// may change with its version or vectorisation).
void SetHitTerms(InstanceInfo* info) {
  double l[3][3];
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) l[r][c] = info->linear(r, c);
  }
  const double c00 = l[1][1] * l[2][2] - l[1][2] * l[2][1];
  const double c01 = l[1][2] * l[2][0] - l[1][0] * l[2][2];
  const double c02 = l[1][0] * l[2][1] - l[1][1] * l[2][0];
  const double det = (l[0][0] * c00 + l[0][1] * c01) + l[0][2] * c02;
  const double inv_det = 1.0 / det;
  double* m = info->mesh_from_camera;
  m[0] = c00 * inv_det;
  m[1] = (l[0][2] * l[2][1] - l[0][1] * l[2][2]) * inv_det;
  m[2] = (l[0][1] * l[1][2] - l[0][2] * l[1][1]) * inv_det;
  m[3] = c01 * inv_det;
  m[4] = (l[0][0] * l[2][2] - l[0][2] * l[2][0]) * inv_det;
  m[5] = (l[0][2] * l[1][0] - l[0][0] * l[1][2]) * inv_det;
  m[6] = c02 * inv_det;
  m[7] = (l[0][1] * l[2][0] - l[0][0] * l[2][1]) * inv_det;
  m[8] = (l[0][0] * l[1][1] - l[0][1] * l[1][0]) * inv_det;
  const double t0 = info->translation[0], t1 = info->translation[1], t2 = info->translation[2];
  for (int r = 0; r < 3; ++r) {
    info->camera_in_mesh[r] = -((m[3 * r] * t0 + m[3 * r + 1] * t1) + m[3 * r + 2] * t2);
  }
  if (info->mesh->one_plane) {
    CameraPlane(*info, info->mesh->face_records, info->plane_in_camera, info->plane_in_camera + 3);
  }
  const double* o = info->camera_in_mesh;
  info->tie_epsilon = kTieRelative * (std::sqrt((o[0] * o[0] + o[1] * o[1]) + o[2] * o[2]) +
                                      static_cast<double>(info->mesh->diagonal));
}

void CheckPose(const Pose& pose, const char* what, size_t index) {
  if (!pose.IsFinite()) ThrowInputError("render scene: {} {} has a non-finite pose", what, index);
  const double orth = (pose.R.transpose() * pose.R - Mat3d::Identity()).cwiseAbs().maxCoeff();
  if (orth > 1e-4 || pose.R.determinant() < 0.0) {
    ThrowInputError("render scene: {} {} rotation is not a rotation (|RtR - I| = {:.3g})", what,
                    index, orth);
  }
}

}  // namespace

void MeshRecord::RecomputeNormalsAndBounds() {
  face_normals.assign(3 * num_faces, 0.0f);
  for (size_t f = 0; f < num_faces; ++f) {
    const float* a = vertices + 3 * indices[3 * f];
    const float* b = vertices + 3 * indices[3 * f + 1];
    const float* c = vertices + 3 * indices[3 * f + 2];
    const Vec3d e1(b[0] - a[0], b[1] - a[1], b[2] - a[2]);
    const Vec3d e2(c[0] - a[0], c[1] - a[1], c[2] - a[2]);
    const Vec3d n = e1.cross(e2);
    const double len = n.norm();
    if (len > 0.0) {
      for (int k = 0; k < 3; ++k) face_normals[3 * f + k] = static_cast<float>(n[k] / len);
    }
  }
  record_storage.assign(kRecord * num_faces + kRecord, 0.0f);
  face_records = reinterpret_cast<float*>(
      (reinterpret_cast<uintptr_t>(record_storage.data()) + 63) & ~uintptr_t{63});
  for (size_t f = 0; f < num_faces; ++f) {
    const float* a = vertices + 3 * indices[3 * f];
    const float* b = vertices + 3 * indices[3 * f + 1];
    const float* c = vertices + 3 * indices[3 * f + 2];
    float* r = face_records + kRecord * f;
    const Vec3d e1(b[0] - a[0], b[1] - a[1], b[2] - a[2]);
    const Vec3d e2(c[0] - a[0], c[1] - a[1], c[2] - a[2]);
    for (int k = 0; k < 3; ++k) {
      r[k] = a[k];
      r[kRecordNormal + k] = face_normals[3 * f + k];
    }
    const int32_t part = part_plus1.empty() ? 0 : part_plus1[f];
    std::memcpy(r + kRecordPart, &part, sizeof(part));
    // Heights over the edges opposite a, b, c: 2 area / edge (0 when degenerate).
    const double area2 = e1.cross(e2).norm();
    const double edges[3] = {(e2 - e1).norm(), e2.norm(), e1.norm()};
    for (int k = 0; k < 3; ++k) {
      r[kRecordHeights + k] = edges[k] > 0.0 ? static_cast<float>(area2 / edges[k]) : 0.0f;
    }
    const double offset = PlaneOffset(r + kRecordNormal, a);
    std::memcpy(r + kRecordPlaneOffset, &offset, sizeof(offset));
  }
  one_plane = num_faces > 0;
  for (size_t f = 1; f < num_faces && one_plane; ++f) {
    one_plane = std::memcmp(face_records + kRecordNormal,
                            face_records + kRecord * f + kRecordNormal, 3 * sizeof(float)) == 0 &&
                std::memcmp(face_records + kRecordPlaneOffset,
                            face_records + kRecord * f + kRecordPlaneOffset, sizeof(double)) == 0;
  }
  lo = hi = Vec3f(vertices[0], vertices[1], vertices[2]);
  for (size_t i = 0; i < num_vertices; ++i) {
    const Vec3f v(vertices[3 * i], vertices[3 * i + 1], vertices[3 * i + 2]);
    lo = lo.cwiseMin(v);
    hi = hi.cwiseMax(v);
  }
  diagonal = (hi - lo).norm();
}

SupportPrimitive SupportPrimitive::Plane(const Pose& camera_from_plane, double size_x,
                                         double size_z) {
  return {SupportKind::kPlane, camera_from_plane, Vec3d(size_x, 1.0, size_z)};
}
SupportPrimitive SupportPrimitive::Box(const Pose& camera_from_box, const Vec3d& size) {
  return {SupportKind::kBox, camera_from_box, size};
}
SupportPrimitive SupportPrimitive::Cylinder(const Pose& camera_from_cylinder, double radius,
                                            double height) {
  return {SupportKind::kCylinder, camera_from_cylinder, Vec3d(2 * radius, height, 2 * radius)};
}
SupportPrimitive SupportPrimitive::Background(double z, double tan_half_fov_x,
                                              double tan_half_fov_y) {
  // The unit quad lies in y = 0; turn it to face the camera (plane z = const).
  Pose camera_from_plane;
  camera_from_plane.R = AxisAngle(Vec3d::UnitX(), -0.5 * 3.14159265358979323846);
  camera_from_plane.t = Vec3d(0, 0, z);
  const double margin = 1.2;
  return Plane(camera_from_plane, 2 * margin * z * tan_half_fov_x, 2 * margin * z * tan_half_fov_y);
}

RenderOptions RenderOptions::DepthOnly() {
  RenderOptions o;
  o.labels = o.nocs = o.normals = o.object_stats = o.amodal_masks = false;
  return o;
}

void RenderOptions::Check() const {
  if (tile_size < 4 || tile_size % 4 != 0 || tile_size > 256) {
    ThrowInputError("render options: tile_size must be a multiple of 4 in [4, 256] (got {})",
                    tile_size);
  }
  if (!(amodal_margin >= 0.0 && amodal_margin <= 8.0)) {
    ThrowInputError("render options: amodal_margin must be in [0, 8] (got {})", amodal_margin);
  }
}

void RaycasterOptions::Check() const {
  if (packet_width != 0 && packet_width != 1 && packet_width != 4 && packet_width != 8 &&
      packet_width != 16) {
    ThrowInputError("raycaster options: packet_width must be 0, 1, 4, 8 or 16 (got {})",
                    packet_width);
  }
  static const char* const kIsas[] = {"", "sse2", "sse4.2", "avx", "avx2", "avx512"};
  if (std::find(std::begin(kIsas), std::end(kIsas), embree_isa) == std::end(kIsas)) {
    ThrowInputError(
        "raycaster options: embree_isa must be empty, sse2, sse4.2, avx, avx2 or avx512 "
        "(got '{}')",
        embree_isa);
  }
}

void RaycasterOptions::ApplyEnvironment() {
  const char* env = std::getenv("RBPSIM_RAYCASTER");
  if (!env || !*env) return;
  const std::string text(env);
  size_t begin = 0;
  while (begin <= text.size()) {
    const size_t end = std::min(text.find(',', begin), text.size());
    const std::string item = text.substr(begin, end - begin);
    begin = end + 1;
    if (item.empty()) continue;
    const size_t eq = item.find('=');
    const std::string key = item.substr(0, eq);
    const std::string value = eq == std::string::npos ? "" : item.substr(eq + 1);
    if (key == "packet_width" && (value == "1" || value == "4" || value == "8" || value == "16")) {
      if (packet_width == 0) packet_width = std::stoi(value);
    } else if (key == "avx512" && (value == "0" || value == "1")) {
      if (value == "0") avx512 = false;
    } else if (key == "avx2" && (value == "0" || value == "1")) {
      if (value == "0") avx2 = false;
    } else if (key == "embree_isa") {
      if (embree_isa.empty()) embree_isa = value;
    } else {
      ThrowInputError(
          "RBPSIM_RAYCASTER: '{}' is not packet_width=1|4|8|16, avx512=0|1, avx2=0|1 or "
          "embree_isa=ISA "
          "(in '{}')",
          item, text);
    }
  }
  Check();
}

void Raycaster::Impl::Build(const TriangleMesh& mesh, MeshRecord* rec) {
  rec->num_vertices = mesh.NumVertices();
  rec->num_faces = mesh.NumFaces();
  rec->geometry = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
  rec->vertices = static_cast<float*>(
      rtcSetNewGeometryBuffer(rec->geometry, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                              3 * sizeof(float), rec->num_vertices));
  auto* idx = static_cast<uint32_t*>(rtcSetNewGeometryBuffer(rec->geometry, RTC_BUFFER_TYPE_INDEX,
                                                             0, RTC_FORMAT_UINT3,
                                                             3 * sizeof(uint32_t), rec->num_faces));
  if (!rec->vertices || !idx) ThrowInputError("embree: cannot allocate mesh buffers");
  for (size_t i = 0; i < rec->num_vertices; ++i) {
    for (int k = 0; k < 3; ++k) rec->vertices[3 * i + k] = mesh.vertices[i][k];
  }
  for (size_t f = 0; f < rec->num_faces; ++f) {
    for (int k = 0; k < 3; ++k) idx[3 * f + k] = static_cast<uint32_t>(mesh.faces[f][k]);
  }
  rec->indices = idx;
  // The faces around each vertex, ascending (the tie rule's candidates).
  rec->fan_offset.assign(rec->num_vertices + 1, 0);
  for (size_t i = 0; i < 3 * rec->num_faces; ++i) ++rec->fan_offset[idx[i] + 1];
  for (size_t v = 0; v < rec->num_vertices; ++v) rec->fan_offset[v + 1] += rec->fan_offset[v];
  rec->fan_faces.assign(3 * rec->num_faces, 0);
  {
    std::vector<uint32_t> fill(rec->fan_offset.begin(), rec->fan_offset.end() - 1);
    for (size_t f = 0; f < rec->num_faces; ++f) {
      for (int k = 0; k < 3; ++k) rec->fan_faces[fill[idx[3 * f + k]]++] = static_cast<uint32_t>(f);
    }
  }
  rtcSetGeometryBuildQuality(rec->geometry, ToEmbree(options.mesh_build_quality));
  rtcCommitGeometry(rec->geometry);
  rec->scene = rtcNewScene(device);
  if (options.robust) rtcSetSceneFlags(rec->scene, RTC_SCENE_FLAG_ROBUST);
  rtcSetSceneBuildQuality(rec->scene, ToEmbree(options.mesh_build_quality));
  rtcAttachGeometryByID(rec->scene, rec->geometry, 0);
  rtcReleaseGeometry(rec->geometry);  // the scene holds the reference
  CommitScene(device, rec->scene);
  rec->RecomputeNormalsAndBounds();
}

const MeshRecord& Raycaster::Impl::Support(SupportKind kind) const {
  switch (kind) {
    case SupportKind::kPlane:
      return quad;
    case SupportKind::kBox:
      return box;
    case SupportKind::kCylinder:
      return cylinder;
  }
  return quad;
}

// Validates the scene and lists what each instance geomID means.
std::vector<InstanceInfo> Raycaster::Impl::Instances(const RenderScene& scene) const {
  std::vector<InstanceInfo> infos;
  infos.reserve(scene.objects.size() + scene.supports.size());
  std::vector<uint16_t> ids;
  for (size_t i = 0; i < scene.objects.size(); ++i) {
    const ObjectInstance& o = scene.objects[i];
    if (o.mesh < 0 || o.mesh >= static_cast<int>(meshes.size())) {
      ThrowInputError("render scene: object {} uses mesh {}, but {} meshes are stored", i, o.mesh,
                      meshes.size());
    }
    CheckPose(o.camera_from_object, "object", i);
    if (!(std::isfinite(o.scale) && o.scale > 0.0)) {
      ThrowInputError("render scene: object {} scale must be positive and finite (got {})", i,
                      o.scale);
    }
    if (o.instance_id == 0) ThrowInputError("render scene: object {} has instance_id 0", i);
    ids.push_back(o.instance_id);
    InstanceInfo info;
    info.mesh = meshes[o.mesh].get();
    info.object_index = static_cast<int>(i);
    info.instance_id = o.instance_id;
    info.category_id = o.category_id;
    info.linear = ToFloat(o.camera_from_object.R * o.scale);
    info.normal_from_mesh = ToFloat(o.camera_from_object.R);
    info.translation = o.camera_from_object.t.cast<float>();
    SetHitTerms(&info);
    infos.push_back(info);
  }
  std::sort(ids.begin(), ids.end());
  if (std::adjacent_find(ids.begin(), ids.end()) != ids.end()) {
    ThrowInputError("render scene: instance ids must be unique (id {} repeats)",
                    *std::adjacent_find(ids.begin(), ids.end()));
  }
  for (size_t i = 0; i < scene.supports.size(); ++i) {
    const SupportPrimitive& s = scene.supports[i];
    CheckPose(s.camera_from_primitive, "support", i);
    Vec3d size = s.size;
    if (s.kind == SupportKind::kPlane) size.y() = 1.0;
    if (!(size.allFinite() && (size.array() > 0.0).all())) {
      ThrowInputError("render scene: support {} size must be positive and finite", i);
    }
    InstanceInfo info;
    info.mesh = &Support(s.kind);
    info.linear = ToFloat(s.camera_from_primitive.R * size.asDiagonal());
    info.normal_from_mesh = ToFloat(s.camera_from_primitive.R * size.cwiseInverse().asDiagonal());
    if (s.kind == SupportKind::kPlane) {
      RBPSIM_CHECK(info.mesh->one_plane);  // the flat packets' shortcut needs it
      info.flat = true;
      info.flat_normal =
          info.normal_from_mesh *
          Vec3f(info.mesh->face_normals[0], info.mesh->face_normals[1], info.mesh->face_normals[2]);
      // The shading's float operations in its order (no FMA in this library).
      const Vec3f& n = info.flat_normal;
      const float len2 = (n.x() * n.x() + n.y() * n.y()) + n.z() * n.z();
      info.flat_inv_length = 1.0f / std::sqrt(std::max(len2, 1e-30f));
    }
    info.translation = s.camera_from_primitive.t.cast<float>();
    SetHitTerms(&info);
    infos.push_back(info);
  }
  return infos;
}

// A top-level scene of instances: all of them, or only `only` (>= 0).
SceneHandle Raycaster::Impl::MakeScene(const std::vector<InstanceInfo>& infos, int only) const {
  SceneHandle handle(rtcNewScene(device));
  rtcSetSceneBuildQuality(handle.scene, RTC_BUILD_QUALITY_MEDIUM);
  for (size_t i = 0; i < infos.size(); ++i) {
    if (only >= 0 && static_cast<int>(i) != only) continue;
    const InstanceInfo& info = infos[i];
    RTCGeometry g = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_INSTANCE);
    rtcSetGeometryInstancedScene(g, info.mesh->scene);
    float xfm[12];  // column-major 3x4
    for (int c = 0; c < 3; ++c) {
      for (int r = 0; r < 3; ++r) xfm[3 * c + r] = info.linear(r, c);
    }
    for (int r = 0; r < 3; ++r) xfm[9 + r] = info.translation[r];
    rtcSetGeometryTransform(g, 0, RTC_FORMAT_FLOAT3X4_COLUMN_MAJOR, xfm);
    rtcSetGeometryMask(g, AmodalRayMask(info.object_index));
    rtcCommitGeometry(g);
    rtcAttachGeometryByID(handle.scene, g, static_cast<unsigned>(i));
    rtcReleaseGeometry(g);
  }
  CommitScene(device, handle.scene);
  return handle;
}

Raycaster::Raycaster(const RaycasterOptions& requested) : impl_(std::make_unique<Impl>()) {
  requested.Check();
  RaycasterOptions options = requested;
  options.ApplyEnvironment();
  impl_->options = options;
  const std::string config =
      options.embree_isa.empty() ? std::string() : "max_isa=" + options.embree_isa;
  impl_->device = rtcNewDevice(config.empty() ? nullptr : config.c_str());
  if (!impl_->device)
    ThrowInputError("embree: rtcNewDevice failed (error {})", rtcGetDeviceError(nullptr));
  rtcSetDeviceErrorFunction(impl_->device, EmbreeError, nullptr);
  const bool native16 =
      rtcGetDeviceProperty(impl_->device, RTC_DEVICE_PROPERTY_NATIVE_RAY16_SUPPORTED);
  const bool avx512 = __builtin_cpu_supports("avx512f");
  impl_->packet_width = options.packet_width ? options.packet_width : (native16 && avx512 ? 16 : 8);
  impl_->avx512 = options.avx512 && impl_->packet_width == 16 && avx512 &&
                  __builtin_cpu_supports("avx512bw") && __builtin_cpu_supports("avx512dq") &&
                  __builtin_cpu_supports("avx512vl");
  impl_->avx2 = options.avx2 && impl_->packet_width == 8 && __builtin_cpu_supports("avx2");
  impl_->Build(MakeUnitQuadXZ(), &impl_->quad);
  impl_->Build(MakeUnitBox(), &impl_->box);
  impl_->Build(MakeUnitCylinder(64), &impl_->cylinder);
}

Raycaster::~Raycaster() = default;

MeshId Raycaster::AddMesh(const TriangleMesh& mesh, const std::vector<uint16_t>& face_parts) {
  const std::string what = fmt::format("mesh {}", impl_->meshes.size());
  mesh.Validate(what);
  if (!face_parts.empty() && face_parts.size() != mesh.NumFaces()) {
    ThrowInputError("{}: face_parts has {} labels for {} faces", what, face_parts.size(),
                    mesh.NumFaces());
  }
  // 16 * face index must fit the signed 32-bit lanes of the AVX-512 gathers.
  if (mesh.NumFaces() >= (size_t{1} << 27)) {
    ThrowInputError("{}: too many faces (2^27 or more)", what);
  }
  auto rec = std::make_unique<MeshRecord>();
  rec->parts = face_parts;
  for (uint16_t p : face_parts) {
    if (p == 65535) ThrowInputError("{}: part label 65535 is reserved", what);
    rec->num_parts = std::max<int>(rec->num_parts, p + 1);
  }
  for (uint16_t p : face_parts) rec->part_plus1.push_back(static_cast<int32_t>(p) + 1);
  impl_->Build(mesh, rec.get());
  impl_->stored_triangles += rec->num_faces;
  impl_->meshes.push_back(std::move(rec));
  return static_cast<MeshId>(impl_->meshes.size() - 1);
}

void Raycaster::UpdateMeshVertices(MeshId id, const std::vector<Vec3f>& vertices) {
  if (id < 0 || id >= static_cast<int>(impl_->meshes.size())) {
    ThrowInputError("UpdateMeshVertices: unknown mesh {}", id);
  }
  MeshRecord& rec = *impl_->meshes[id];
  if (vertices.size() != rec.num_vertices) {
    ThrowInputError("UpdateMeshVertices: mesh {} has {} vertices, got {}", id, rec.num_vertices,
                    vertices.size());
  }
  for (size_t i = 0; i < vertices.size(); ++i) {
    if (!vertices[i].allFinite()) ThrowInputError("UpdateMeshVertices: vertex {} is not finite", i);
  }
  for (size_t i = 0; i < vertices.size(); ++i) {
    for (int k = 0; k < 3; ++k) rec.vertices[3 * i + k] = vertices[i][k];
  }
  rtcUpdateGeometryBuffer(rec.geometry, RTC_BUFFER_TYPE_VERTEX, 0);
  rtcCommitGeometry(rec.geometry);
  CommitScene(impl_->device, rec.scene);
  rec.RecomputeNormalsAndBounds();
}

Frame Raycaster::Render(const RenderScene& scene, const Camera& camera,
                        const RenderOptions& options) const {
  Frame frame;
  RenderInto(scene, camera, options, &frame);
  return frame;
}

void Raycaster::RenderInto(const RenderScene& scene, const Camera& camera,
                           const RenderOptions& options, Frame* frame) const {
  RBPSIM_CHECK(frame != nullptr);
  camera.Check();
  options.Check();
  switch (impl_->packet_width) {
    case 16:
      impl_->RenderN<16>(scene, camera, options, frame);
      break;
    case 8:
      impl_->RenderN<8>(scene, camera, options, frame);
      break;
    default:  // 4, or single rays in 4-pixel rows
      impl_->RenderN<4>(scene, camera, options, frame);
      break;
  }
}

int64_t Raycaster::TraceBare(const RenderScene& scene, const Camera& camera,
                             const RenderOptions& options) const {
  camera.Check();
  options.Check();
  switch (impl_->packet_width) {
    case 16:
      return impl_->TraceBareN<16>(scene, camera, options);
    case 8:
      return impl_->TraceBareN<8>(scene, camera, options);
    default:
      return impl_->TraceBareN<4>(scene, camera, options);
  }
}

size_t Raycaster::NumMeshes() const { return impl_->meshes.size(); }
size_t Raycaster::NumStoredTriangles() const { return impl_->stored_triangles; }
size_t Raycaster::NumTriangles(MeshId mesh) const {
  RBPSIM_CHECK(mesh >= 0 && mesh < static_cast<int>(impl_->meshes.size()));
  return impl_->meshes[mesh]->num_faces;
}
void Raycaster::MeshBounds(MeshId mesh, Vec3f* lo, Vec3f* hi) const {
  RBPSIM_CHECK(mesh >= 0 && mesh < static_cast<int>(impl_->meshes.size()));
  *lo = impl_->meshes[mesh]->lo;
  *hi = impl_->meshes[mesh]->hi;
}

std::vector<Vec3f> Raycaster::MeshVertices(MeshId mesh) const {
  RBPSIM_CHECK(mesh >= 0 && mesh < static_cast<int>(impl_->meshes.size()));
  const MeshRecord& rec = *impl_->meshes[mesh];
  std::vector<Vec3f> out(rec.num_vertices);
  for (size_t i = 0; i < rec.num_vertices; ++i) {
    out[i] = Vec3f(rec.vertices[3 * i], rec.vertices[3 * i + 1], rec.vertices[3 * i + 2]);
  }
  return out;
}

int Raycaster::PacketWidth() const { return impl_->packet_width; }
bool Raycaster::UsesAvx512Shading() const { return impl_->avx512; }
bool Raycaster::UsesAvx2Shading() const { return impl_->avx2; }

std::string Raycaster::Description() const {
  return fmt::format(
      "embree {}.{}.{}{}, packets {} ({}), mesh build {}{}", RTC_VERSION_MAJOR, RTC_VERSION_MINOR,
      RTC_VERSION_PATCH,
      impl_->options.embree_isa.empty() ? "" : " max_isa " + impl_->options.embree_isa,
      impl_->packet_width,
      impl_->avx512 ? "avx512 shading"
      : impl_->avx2 ? "avx2 shading"
                    : "portable shading",
      Name(impl_->options.mesh_build_quality), impl_->options.robust ? ", robust" : "");
}

}  // namespace rbpsim::renderer
