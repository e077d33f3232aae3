// Shading of one traced packet with SSE (any x86-64 CPU): labels, NOCS,
// normals, incidence and visible-pixel statistics, written straight into the
// images. Used for 8-wide packets and when the AVX-512 path is off; the
// AVX-512 path (avx512_full_pass.cc) computes the same bits.

#include "renderer/portable_shading.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include "renderer/hit_geometry.h"

namespace rbpsim::renderer {

void CameraPlane(const InstanceInfo& info, const float* record, double* w, double* c) {
  const double* m = info.mesh_from_camera;
  const double* o = info.camera_in_mesh;
  const double n0 = record[MeshRecord::kRecordNormal];
  const double n1 = record[MeshRecord::kRecordNormal + 1];
  const double n2 = record[MeshRecord::kRecordNormal + 2];
  double k;
  std::memcpy(&k, record + MeshRecord::kRecordPlaneOffset, sizeof(k));
  for (int j = 0; j < 3; ++j) w[j] = (m[j] * n0 + m[3 + j] * n1) + m[6 + j] * n2;
  *c = k - ((n0 * o[0] + n1 * o[1]) + n2 * o[2]);
}

namespace {

inline const float* FaceRecord(const MeshRecord& mesh, unsigned prim) {
  return mesh.face_records + MeshRecord::kRecord * size_t{prim};
}

// The plane's t of the ray (x, y, 1) (hit_geometry.h), before the fallback.
double PlaneT(const InstanceInfo& info, const float* record, double x, double y) {
  double w[3], c;
  if (info.mesh->one_plane) {  // CameraPlane's result, computed once per frame
    for (int j = 0; j < 3; ++j) w[j] = info.plane_in_camera[j];
    c = info.plane_in_camera[3];
  } else {
    CameraPlane(info, record, w, &c);
  }
  return c / ((w[0] * x + w[1] * y) + w[2]);
}

bool UsablePlaneT(double t, double tf) {
  return t > 0.0 && std::abs(t - tf) <= tf * kRefineTolerance;
}

// The hit point at t in mesh units, component r.
double MeshPoint(const InstanceInfo& info, int r, double t, double x, double y) {
  const double* m = info.mesh_from_camera;
  const double dm = (m[3 * r] * x + m[3 * r + 1] * y) + m[3 * r + 2];
  return info.camera_in_mesh[r] + t * dm;
}

double Distance2(const double* p, const double* q) {
  const double a = p[0] - q[0], b = p[1] - q[1], c = p[2] - q[2];
  return (a * a + b * b) + c * c;
}

// Squared distance from p to the segment [a, b].
double SegmentDistance2(const double* p, const double* a, const double* b) {
  double d[3], ap[3];
  for (int k = 0; k < 3; ++k) {
    d[k] = b[k] - a[k];
    ap[k] = p[k] - a[k];
  }
  const double dd = (d[0] * d[0] + d[1] * d[1]) + d[2] * d[2];
  double s = dd > 0.0 ? ((ap[0] * d[0] + ap[1] * d[1]) + ap[2] * d[2]) / dd : 0.0;
  s = std::min(1.0, std::max(0.0, s));
  double q[3];
  for (int k = 0; k < 3; ++k) q[k] = a[k] + s * d[k];
  return Distance2(p, q);
}

}  // namespace

void RefineHit(const InstanceInfo& info, const float* record, float dx, float dy, float tfar,
               float* depth, float* nocs) {
  const double x = dx, y = dy;
  double t = PlaneT(info, record, x, y);
  const double tf = tfar;
  if (!UsablePlaneT(t, tf)) t = tf;
  *depth = static_cast<float>(t);
  if (nocs) {
    for (int r = 0; r < 3; ++r) nocs[r] = static_cast<float>(MeshPoint(info, r, t, x, y) + 0.5);
  }
}

bool MayTie(const InstanceInfo& info, const float* record, float u, float v) {
  if (info.mesh->one_plane) return false;
  // Embree's u, v weigh b and c; the distance to the edge opposite a vertex
  // is its weight times the height over that edge.
  const float* h = record + MeshRecord::kRecordHeights;
  const float w = (1.0f - u) - v;
  const float d = std::min(std::min(w * h[0], u * h[1]), v * h[2]);
  return d <= static_cast<float>(kTiePreTestMargin * info.tie_epsilon);
}

unsigned ResolveTie(const InstanceInfo& info, unsigned prim, float dx, float dy, float tfar) {
  const MeshRecord& mesh = *info.mesh;
  const double x = dx, y = dy, tf = tfar;
  double t = PlaneT(info, FaceRecord(mesh, prim), x, y);
  if (!UsablePlaneT(t, tf)) t = tf;
  double p[3];
  for (int r = 0; r < 3; ++r) p[r] = MeshPoint(info, r, t, x, y);
  const double eps2 = info.tie_epsilon * info.tie_epsilon;
  // The faces reached from prim through edges and vertices near p.
  constexpr int kMaxFaces = 64;
  uint32_t faces[kMaxFaces];
  int n = 0;
  auto add = [&](uint32_t f) {
    for (int i = 0; i < n; ++i) {
      if (faces[i] == f) return;
    }
    if (n < kMaxFaces) faces[n++] = f;
  };
  const uint32_t* fan = mesh.fan_faces.data();
  const uint32_t* offset = mesh.fan_offset.data();
  add(prim);
  for (int i = 0; i < n; ++i) {
    const uint32_t* tri = mesh.indices + 3 * size_t{faces[i]};
    double vert[3][3];
    for (int j = 0; j < 3; ++j) {
      for (int k = 0; k < 3; ++k) vert[j][k] = mesh.vertices[3 * size_t{tri[j]} + k];
    }
    for (int j = 0; j < 3; ++j) {
      if (Distance2(p, vert[j]) <= eps2) {
        for (uint32_t q = offset[tri[j]]; q < offset[tri[j] + 1]; ++q) add(fan[q]);
      }
      const int j1 = (j + 1) % 3;
      if (SegmentDistance2(p, vert[j], vert[j1]) <= eps2) {
        // The faces of edge (tri[j], tri[j1]): both fans hold them (ascending lists).
        uint32_t a = offset[tri[j]], b = offset[tri[j1]];
        const uint32_t a1 = offset[tri[j] + 1], b1 = offset[tri[j1] + 1];
        while (a < a1 && b < b1) {
          if (fan[a] < fan[b]) {
            ++a;
          } else if (fan[b] < fan[a]) {
            ++b;
          } else {
            add(fan[a]);
            ++a;
            ++b;
          }
        }
      }
    }
  }
  unsigned best = prim;
  double best_t = std::numeric_limits<double>::infinity();
  bool found = false;
  for (int i = 0; i < n; ++i) {
    const double tc = PlaneT(info, FaceRecord(mesh, faces[i]), x, y);
    if (!UsablePlaneT(tc, tf)) continue;
    if (!found || tc < best_t || (tc == best_t && faces[i] < best)) {
      best = faces[i];
      best_t = tc;
      found = true;
    }
  }
  return best;
}

unsigned HitFace(const InstanceInfo& info, unsigned prim, float u, float v, float dx, float dy,
                 float tfar) {
  if (!MayTie(info, FaceRecord(*info.mesh, prim), u, v)) return prim;
  return ResolveTie(info, prim, dx, dy, tfar);
}

namespace {

// A shaded packet, gathered into packet-local arrays before StorePacket
// scatters it into the images: no output store can then alias an input the
// compiler would have to reload.
template <int N>
struct ShadedPacket {
  alignas(64) float z[N], nx[N], ny[N], nz[N], hitf[N], nocs[3][N], inc[N];
  alignas(64) uint16_t inst[N], cat[N], part[N];
};

// Fast path: a whole packet on one support plane (most of a table scene)
// needs only depth and one normal. Returns false (nothing written) when the
// packet is not wholly on one flat support.
template <int N>
bool ShadeFlatPacket(const PacketTargets& t, int px, int py, const int* in_tile,
                     const typename Packet<N>::RayHit& rh, const InstanceInfo* info_table) {
  constexpr int kW = Packet<N>::kW;
  const unsigned first = rh.hit.instID[0][0];
  bool flat = first != RTC_INVALID_GEOMETRY_ID && info_table[first].flat;
  for (int i = 0; i < N && flat; ++i) {
    flat =
        in_tile[i] && rh.hit.geomID[i] != RTC_INVALID_GEOMETRY_ID && rh.hit.instID[0][i] == first;
  }
  if (!flat) return false;
  const Vec3f& n = info_table[first].flat_normal;
  alignas(64) float fx[N], fy[N], fz[N], one[N], inc[N];
  for (int i = 0; i < N; ++i) {
    fx[i] = n.x();
    fy[i] = n.y();
    fz[i] = n.z();
    one[i] = 1.0f;
  }
  NormalizeAndIncidence<N>(rh.ray.dir_x, rh.ray.dir_y, one, fx, fy, fz, inc);
  alignas(64) float zf[N];
  const InstanceInfo& info = info_table[first];
  for (int i = 0; i < N; ++i) {
    RefineHit(info, FaceRecord(*info.mesh, rh.hit.primID[i]), rh.ray.dir_x[i], rh.ray.dir_y[i],
              rh.ray.tfar[i], &zf[i], nullptr);
  }
  static_assert(kW == 4, "rows of 4 lanes");
  const __m128 zero = _mm_setzero_ps();
  for (int row = 0; row < N / kW; ++row) {
    const size_t p = static_cast<size_t>(py + row) * t.width + px;
    const int i = row * kW;
    _mm_storeu_ps(t.depth + p, _mm_load_ps(zf + i));
    if (t.inst_map) {
      std::memset(t.inst_map + p, 0, kW * sizeof(uint16_t));
      std::memset(t.cat_map + p, 0, kW * sizeof(uint16_t));
      if (t.part_map) std::memset(t.part_map + p, 0, kW * sizeof(uint16_t));
    }
    if (t.nocs) StoreXyz4(t.nocs + 3 * p, zero, zero, zero);
    StoreXyz4(t.normals + 3 * p, _mm_load_ps(fx + i), _mm_load_ps(fy + i), _mm_load_ps(fz + i));
    _mm_storeu_ps(t.incidence + p, _mm_load_ps(inc + i));
  }
  return true;
}

// Whether every lane of the packet is in the image and hit object instance
// `g0` (a support does not count): then the instance, mesh and statistics
// are looked up once per packet, not per lane.
template <int N>
bool OnOneObject(const int* in_tile, const typename Packet<N>::RayHit& rh,
                 const InstanceInfo* info_table) {
  const unsigned g0 = rh.hit.instID[0][0];
  bool uniform = g0 != RTC_INVALID_GEOMETRY_ID && info_table[g0].object_index >= 0;
  for (int i = 0; i < N && uniform; ++i) {
    uniform =
        in_tile[i] && rh.hit.geomID[i] != RTC_INVALID_GEOMETRY_ID && rh.hit.instID[0][i] == g0;
  }
  return uniform;
}

// A packet wholly on one object (OnOneObject).
template <int N>
void ShadeObjectPacket(const PacketTargets& t, int px, int py, const typename Packet<N>::RayHit& rh,
                       const InstanceInfo& info, VisibleStats* local, const size_t* part_offset,
                       ShadedPacket<N>* s) {
  constexpr int kW = Packet<N>::kW;
  const MeshRecord& mesh = *info.mesh;
  const uint16_t* face_parts = mesh.num_parts ? mesh.parts.data() : nullptr;
  const float* face_normals = mesh.face_normals.data();
  const Mat3f& m = info.normal_from_mesh;
  for (int i = 0; i < N; ++i) {
    s->inst[i] = info.instance_id;
    s->cat[i] = info.category_id;
    const unsigned prim = HitFace(info, rh.hit.primID[i], rh.hit.u[i], rh.hit.v[i], rh.ray.dir_x[i],
                                  rh.ray.dir_y[i], rh.ray.tfar[i]);
    s->part[i] = face_parts ? static_cast<uint16_t>(face_parts[prim] + 1) : 0;
    float nocs_i[3] = {0.0f, 0.0f, 0.0f};
    RefineHit(info, FaceRecord(mesh, prim), rh.ray.dir_x[i], rh.ray.dir_y[i], rh.ray.tfar[i],
              &s->z[i], t.nocs ? nocs_i : nullptr);
    for (int k = 0; k < 3; ++k) s->nocs[k][i] = nocs_i[k];
    if (t.normals) {
      const float* f = face_normals + 3 * prim;
      s->nx[i] = m(0, 0) * f[0] + m(0, 1) * f[1] + m(0, 2) * f[2];
      s->ny[i] = m(1, 0) * f[0] + m(1, 1) * f[1] + m(1, 2) * f[2];
      s->nz[i] = m(2, 0) * f[0] + m(2, 1) * f[1] + m(2, 2) * f[2];
    } else {
      s->nx[i] = s->ny[i] = s->nz[i] = 0.0f;
    }
    s->hitf[i] = t.normals ? 1.0f : 0.0f;
  }
  if (local) {
    const int k = info.object_index;
    local->AddBox(k, N, px, py, px + kW - 1, py + N / kW - 1);
    if (face_parts) {
      int64_t* counts = &local->parts[part_offset[k]];
      for (int i = 0; i < N; ++i) ++counts[s->part[i] - 1];
    }
  }
}

// Any other packet, lane by lane: misses, lanes outside the image, several
// instances, supports mixed with objects.
template <int N>
void ShadeMixedPacket(const PacketTargets& t, int px, int py, const int* in_tile,
                      const typename Packet<N>::RayHit& rh, const InstanceInfo* info_table,
                      VisibleStats* local, const size_t* part_offset, ShadedPacket<N>* s) {
  constexpr int kW = Packet<N>::kW;
  for (int i = 0; i < N; ++i) {
    s->z[i] = s->nx[i] = s->ny[i] = s->nz[i] = s->hitf[i] = 0.0f;
    s->nocs[0][i] = s->nocs[1][i] = s->nocs[2][i] = 0.0f;
    s->inst[i] = s->cat[i] = s->part[i] = 0;
    if (!in_tile[i] || rh.hit.geomID[i] == RTC_INVALID_GEOMETRY_ID) continue;
    const InstanceInfo& info = info_table[rh.hit.instID[0][i]];
    const MeshRecord& mesh = *info.mesh;
    const unsigned prim = HitFace(info, rh.hit.primID[i], rh.hit.u[i], rh.hit.v[i], rh.ray.dir_x[i],
                                  rh.ray.dir_y[i], rh.ray.tfar[i]);
    float nocs_i[3];
    const bool object = info.object_index >= 0;
    RefineHit(info, FaceRecord(mesh, prim), rh.ray.dir_x[i], rh.ray.dir_y[i], rh.ray.tfar[i],
              &s->z[i], t.nocs && object ? nocs_i : nullptr);
    if (object) {
      s->inst[i] = info.instance_id;
      s->cat[i] = info.category_id;
      if (mesh.num_parts) s->part[i] = static_cast<uint16_t>(mesh.parts[prim] + 1);
      if (local) {
        local->Add(info.object_index, px + i % kW, py + i / kW);
        if (s->part[i]) ++local->parts[part_offset[info.object_index] + s->part[i] - 1];
      }
      if (t.nocs) {
        for (int k = 0; k < 3; ++k) s->nocs[k][i] = nocs_i[k];
      }
    }
    if (t.normals) {
      const float* f = &mesh.face_normals[3 * prim];
      const Mat3f& m = info.normal_from_mesh;
      s->nx[i] = m(0, 0) * f[0] + m(0, 1) * f[1] + m(0, 2) * f[2];
      s->ny[i] = m(1, 0) * f[0] + m(1, 1) * f[1] + m(1, 2) * f[2];
      s->nz[i] = m(2, 0) * f[0] + m(2, 1) * f[1] + m(2, 2) * f[2];
      s->hitf[i] = 1.0f;
    }
  }
}

// Scatters a shaded packet into the images: whole rows of 4 in-tile lanes
// (every row but at a ragged image edge) with vector stores, the rest lane
// by lane.
template <int N>
void StorePacket(const PacketTargets& t, int px, int py, const int* in_tile,
                 const ShadedPacket<N>& s) {
  constexpr int kW = Packet<N>::kW;
  const int w = t.width;
  for (int row = 0; row < N / kW; ++row) {
    const int i = row * kW;
    if (!(in_tile[i] && in_tile[i + kW - 1])) continue;
    const size_t p = static_cast<size_t>(py + row) * w + px;
    _mm_storeu_ps(t.depth + p, _mm_load_ps(s.z + i));
    if (t.inst_map) {
      std::memcpy(t.inst_map + p, s.inst + i, kW * sizeof(uint16_t));
      std::memcpy(t.cat_map + p, s.cat + i, kW * sizeof(uint16_t));
      if (t.part_map) std::memcpy(t.part_map + p, s.part + i, kW * sizeof(uint16_t));
    }
    if (t.nocs) {
      StoreXyz4(t.nocs + 3 * p, _mm_load_ps(s.nocs[0] + i), _mm_load_ps(s.nocs[1] + i),
                _mm_load_ps(s.nocs[2] + i));
    }
    if (t.normals) {
      StoreXyz4(t.normals + 3 * p, _mm_load_ps(s.nx + i), _mm_load_ps(s.ny + i),
                _mm_load_ps(s.nz + i));
      _mm_storeu_ps(t.incidence + p, _mm_load_ps(s.inc + i));
    }
  }
  for (int i = 0; i < N; ++i) {
    if (!in_tile[i] || (in_tile[i - i % kW] && in_tile[i - i % kW + kW - 1])) continue;
    const size_t p = static_cast<size_t>(py + i / kW) * w + px + i % kW;
    t.depth[p] = s.z[i];
    if (t.inst_map) {
      t.inst_map[p] = s.inst[i];
      t.cat_map[p] = s.cat[i];
      if (t.part_map) t.part_map[p] = s.part[i];
    }
    if (t.nocs) {
      t.nocs[3 * p] = s.nocs[0][i];
      t.nocs[3 * p + 1] = s.nocs[1][i];
      t.nocs[3 * p + 2] = s.nocs[2][i];
    }
    if (t.normals) {
      t.normals[3 * p] = s.nx[i];
      t.normals[3 * p + 1] = s.ny[i];
      t.normals[3 * p + 2] = s.nz[i];
      t.incidence[p] = s.inc[i];
    }
  }
}

}  // namespace

template <int N>
void ShadePacketPortable(const PacketTargets& t, int px, int py, const int* in_tile,
                         const typename Packet<N>::RayHit& rh, const InstanceInfo* info_table,
                         VisibleStats* local, const size_t* part_offset) {
  if (t.normals && ShadeFlatPacket<N>(t, px, py, in_tile, rh, info_table)) return;
  ShadedPacket<N> s;
  if (OnOneObject<N>(in_tile, rh, info_table)) {
    ShadeObjectPacket<N>(t, px, py, rh, info_table[rh.hit.instID[0][0]], local, part_offset, &s);
  } else {
    ShadeMixedPacket<N>(t, px, py, in_tile, rh, info_table, local, part_offset, &s);
  }
  if (t.normals)
    NormalizeAndIncidence<N>(rh.ray.dir_x, rh.ray.dir_y, s.hitf, s.nx, s.ny, s.nz, s.inc);
  StorePacket<N>(t, px, py, in_tile, s);
}

template void ShadePacketPortable<4>(const PacketTargets&, int, int, const int*, const RTCRayHit4&,
                                     const InstanceInfo*, VisibleStats*, const size_t*);
template void ShadePacketPortable<8>(const PacketTargets&, int, int, const int*, const RTCRayHit8&,
                                     const InstanceInfo*, VisibleStats*, const size_t*);
template void ShadePacketPortable<16>(const PacketTargets&, int, int, const int*,
                                      const RTCRayHit16&, const InstanceInfo*, VisibleStats*,
                                      const size_t*);

}  // namespace rbpsim::renderer
