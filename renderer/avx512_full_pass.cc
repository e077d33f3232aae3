// AVX-512 kernels of the full pass (avx512_kernels.h): 16-wide packets set
// up, traced in batches, shaded in registers and streamed to the images;
// also the depth-only pass and the benchmark's bare loop. Compiled with
// -mavx512* (this file only) and called only on CPUs with AVX-512, so it
// defines no inline function or template that the baseline files also use
// (they would share one copy, which could be this file's).
//
// Why registers: the packet arrays used to be written lane by lane and read
// back as vectors (by this code and by Embree's 64-byte loads); such a load
// cannot be forwarded from the smaller stores and waits until every older
// store has reached the cache, including the frame's cache-missing image
// stores, so the frame stores ended up serialised with the ray set-up (~4 ms
// of a 640x480 frame). The arithmetic per lane is the same IEEE operations in
// the same order as the SSE code (no FMA: -ffp-contract=off), so the frames
// are bit-identical.

// GCC 12's AVX-512 intrinsics start from _mm512_undefined_ps() and warn about
// it when inlined (a known false positive in its headers). Clang has no
// -Wmaybe-uninitialized (and would warn about the unknown group).
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wuninitialized"
#if !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
#include <immintrin.h>
#pragma GCC diagnostic pop

#include <algorithm>
#include <cstring>
#include <limits>
#include <memory>
#include <type_traits>
#include <vector>

#include "renderer/avx512_kernels.h"
#include "renderer/hit_geometry.h"
#include "renderer/kernel_shared.h"
#include "renderer/portable_shading.h"

#ifndef __AVX512BW__
#error "avx512_full_pass.cc must be compiled with -mavx512f -mavx512bw -mavx512dq -mavx512vl"
#endif

namespace rbpsim::renderer {
namespace {

// Packets traced before they are shaded (TraceTiles16).
#ifndef RBPSIM_TRACE_BATCH16
#define RBPSIM_TRACE_BATCH16 32
#endif
constexpr int kTraceBatch16 = RBPSIM_TRACE_BATCH16;

// The ray fields of a 16-wide packet, one 64-byte store each (Embree reads
// them with 64-byte loads), and the in-tile flags. Lanes in `valid` are
// traced from tnear (null = 0).
void SetupRays16AndInTile(RTCRayHit16* rh, int* valid_out, int* in_tile_out, __mmask16 valid,
                          __mmask16 in_tile, __m128 dx4, float dy0, float dy1, float dy2, float dy3,
                          const float* tnear) {
  const __m512 dx = _mm512_broadcast_f32x4(dx4);
  const __m512 dy =
      _mm512_permutexvar_ps(_mm512_setr_epi32(0, 0, 0, 0, 1, 1, 1, 1, 2, 2, 2, 2, 3, 3, 3, 3),
                            _mm512_castps128_ps512(_mm_setr_ps(dy0, dy1, dy2, dy3)));
  const __m512i invalid = _mm512_set1_epi32(static_cast<int>(RTC_INVALID_GEOMETRY_ID));
  _mm512_store_si512(valid_out, _mm512_movm_epi32(valid));
  _mm512_store_si512(in_tile_out, _mm512_movm_epi32(in_tile));
  _mm512_store_ps(rh->ray.dir_x, dx);
  _mm512_store_ps(rh->ray.dir_y, dy);
  _mm512_store_ps(rh->ray.tnear, tnear ? _mm512_maskz_loadu_ps(valid, tnear) : _mm512_setzero_ps());
  _mm512_store_ps(rh->ray.tfar, _mm512_set1_ps(std::numeric_limits<float>::infinity()));
  _mm512_store_si512(rh->hit.geomID, invalid);
  _mm512_store_si512(rh->hit.instID[0], invalid);
}

// The lanes whose in_tile flag (written by SetupRays16AndInTile) is set.
__mmask16 InTileMask16(const int* in_tile) {
  return _mm512_test_epi32_mask(_mm512_load_si512(in_tile), _mm512_load_si512(in_tile));
}

// 8 of the 16 float lanes as doubles: the low (H = 0) or high half.
template <int H>
__m512d Half(__m512 v) {
  return _mm512_cvtps_pd(H == 0 ? _mm512_castps512_ps256(v) : _mm512_extractf32x8_ps(v, 1));
}

// The float lanes of two halves.
__m512 Floats(__m512d lo, __m512d hi) {
  return _mm512_insertf32x8(_mm512_castps256_ps512(_mm512_cvtpd_ps(lo)), _mm512_cvtpd_ps(hi), 1);
}

// The hit formula of hit_geometry.h on 8 lanes, the operations of RefineHit
// and CameraPlane (portable_shading.cc) in their order. The face plane in
// camera coordinates, w . p = c, from the lanes' face normals n and plane
// offsets k:
void CameraPlaneHalf(const InstanceInfo& info, __m512d n0, __m512d n1, __m512d n2, __m512d k,
                     __m512d* w, __m512d* c) {
  const double* m = info.mesh_from_camera;
  const double* o = info.camera_in_mesh;
  for (int j = 0; j < 3; ++j) {
    w[j] = _mm512_add_pd(_mm512_add_pd(_mm512_mul_pd(_mm512_set1_pd(m[j]), n0),
                                       _mm512_mul_pd(_mm512_set1_pd(m[3 + j]), n1)),
                         _mm512_mul_pd(_mm512_set1_pd(m[6 + j]), n2));
  }
  const __m512d no = _mm512_add_pd(_mm512_add_pd(_mm512_mul_pd(n0, _mm512_set1_pd(o[0])),
                                                 _mm512_mul_pd(n1, _mm512_set1_pd(o[1]))),
                                   _mm512_mul_pd(n2, _mm512_set1_pd(o[2])));
  *c = _mm512_sub_pd(k, no);
}

// t of the rays (x, y, 1) against the planes (w, c), Embree's tf where the
// plane gives none.
__m512d PlaneT(const __m512d* w, __m512d c, __m512d x, __m512d y, __m512d tf) {
  const __m512d nd =
      _mm512_add_pd(_mm512_add_pd(_mm512_mul_pd(w[0], x), _mm512_mul_pd(w[1], y)), w[2]);
  const __m512d t = _mm512_div_pd(c, nd);
  const __mmask8 ok =
      _mm512_cmp_pd_mask(t, _mm512_setzero_pd(), _CMP_GT_OQ) &
      _mm512_cmp_pd_mask(_mm512_abs_pd(_mm512_sub_pd(t, tf)),
                         _mm512_mul_pd(tf, _mm512_set1_pd(kRefineTolerance)), _CMP_LE_OQ);
  return _mm512_mask_mov_pd(tf, ok, t);
}

// NOCS component r of the hit points at t along (x, y, 1).
__m512d NocsHalf(const InstanceInfo& info, int r, __m512d t, __m512d x, __m512d y) {
  const double* m = info.mesh_from_camera;
  const __m512d dm = _mm512_add_pd(_mm512_add_pd(_mm512_mul_pd(_mm512_set1_pd(m[3 * r]), x),
                                                 _mm512_mul_pd(_mm512_set1_pd(m[3 * r + 1]), y)),
                                   _mm512_set1_pd(m[3 * r + 2]));
  return _mm512_add_pd(_mm512_add_pd(_mm512_set1_pd(info.camera_in_mesh[r]), _mm512_mul_pd(t, dm)),
                       _mm512_set1_pd(0.5));
}

// The face ids of the lanes m (whose hits lie on instance `info`) after the
// tie rule: the lanes whose Embree barycentrics may lie within the tie
// distance of an edge (MayTie's test on 16 lanes) are resolved one by one
// (ResolveTie, portable_shading.cc: the same code on every path).
__m512i ResolveTies16(const InstanceInfo& info, __mmask16 m, const RTCRayHit16& rh, __m512i prim) {
  if (info.mesh->one_plane) return prim;
  const __m512i prim16 = _mm512_slli_epi32(prim, 4);
  auto height = [&](int k) {
    return _mm512_mask_i32gather_ps(
        _mm512_setzero_ps(), m,
        _mm512_add_epi32(prim16, _mm512_set1_epi32(MeshRecord::kRecordHeights + k)),
        info.mesh->face_records, 4);
  };
  const __m512 u = _mm512_load_ps(rh.hit.u), v = _mm512_load_ps(rh.hit.v);
  const __m512 w = _mm512_sub_ps(_mm512_sub_ps(_mm512_set1_ps(1.0f), u), v);
  const __m512 d =
      _mm512_min_ps(_mm512_min_ps(_mm512_mul_ps(w, height(0)), _mm512_mul_ps(u, height(1))),
                    _mm512_mul_ps(v, height(2)));
  const __mmask16 tie = _mm512_mask_cmp_ps_mask(
      m, d, _mm512_set1_ps(static_cast<float>(kTiePreTestMargin * info.tie_epsilon)), _CMP_LE_OQ);
  if (!tie) return prim;
  alignas(64) uint32_t faces[16];
  _mm512_store_si512(faces, prim);
  for (unsigned bits = tie; bits; bits &= bits - 1) {
    const int i = __builtin_ctz(bits);
    faces[i] = ResolveTie(info, faces[i], rh.ray.dir_x[i], rh.ray.dir_y[i], rh.ray.tfar[i]);
  }
  return _mm512_load_si512(faces);
}

// The face normals (*fx, *fy, *fz) and the hit formula's depth (into *z)
// and, with nocs non-null, NOCS values (into nocs[3]) of the lanes m of a
// packet whose hits lie on instance `info`; other lanes are kept. The
// normals and plane offsets are gathered from the face records (prim16 = 16
// * prim id per lane); a mesh whose faces share one plane needs none.
void ShadeGeometry16(const InstanceInfo& info, __mmask16 m, __m512i prim16, __m512 dx, __m512 dy,
                     __m512 tfar, __m512* fx, __m512* fy, __m512* fz, __m512* z, __m512* nocs) {
  const MeshRecord& mesh = *info.mesh;
  const float* rec = mesh.face_records;
  const __m512d x[2] = {Half<0>(dx), Half<1>(dx)};
  const __m512d y[2] = {Half<0>(dy), Half<1>(dy)};
  const __m512d tf[2] = {Half<0>(tfar), Half<1>(tfar)};
  __m512d t[2];
  if (mesh.one_plane) {
    *fx = _mm512_set1_ps(rec[MeshRecord::kRecordNormal]);
    *fy = _mm512_set1_ps(rec[MeshRecord::kRecordNormal + 1]);
    *fz = _mm512_set1_ps(rec[MeshRecord::kRecordNormal + 2]);
    const double* p = info.plane_in_camera;
    const __m512d w[3] = {_mm512_set1_pd(p[0]), _mm512_set1_pd(p[1]), _mm512_set1_pd(p[2])};
    for (int h = 0; h < 2; ++h) t[h] = PlaneT(w, _mm512_set1_pd(p[3]), x[h], y[h], tf[h]);
  } else {
    const __m512 zero = _mm512_setzero_ps();
    auto field = [&](int f) {
      return _mm512_mask_i32gather_ps(zero, m, _mm512_add_epi32(prim16, _mm512_set1_epi32(f)), rec,
                                      4);
    };
    *fx = field(MeshRecord::kRecordNormal);
    *fy = field(MeshRecord::kRecordNormal + 1);
    *fz = field(MeshRecord::kRecordNormal + 2);
    const __m512i k_index =
        _mm512_add_epi32(prim16, _mm512_set1_epi32(MeshRecord::kRecordPlaneOffset));
    const __m512d k[2] = {
        _mm512_mask_i32gather_pd(_mm512_setzero_pd(), static_cast<__mmask8>(m),
                                 _mm512_castsi512_si256(k_index), rec, 4),
        _mm512_mask_i32gather_pd(_mm512_setzero_pd(), static_cast<__mmask8>(m >> 8),
                                 _mm512_extracti64x4_epi64(k_index, 1), rec, 4)};
    const __m512d n0[2] = {Half<0>(*fx), Half<1>(*fx)};
    const __m512d n1[2] = {Half<0>(*fy), Half<1>(*fy)};
    const __m512d n2[2] = {Half<0>(*fz), Half<1>(*fz)};
    for (int h = 0; h < 2; ++h) {
      __m512d w[3], c;
      CameraPlaneHalf(info, n0[h], n1[h], n2[h], k[h], w, &c);
      t[h] = PlaneT(w, c, x[h], y[h], tf[h]);
    }
  }
  *z = _mm512_mask_mov_ps(*z, m, Floats(t[0], t[1]));
  if (!nocs) return;
  for (int r = 0; r < 3; ++r) {
    nocs[r] = _mm512_mask_mov_ps(
        nocs[r], m,
        Floats(NocsHalf(info, r, t[0], x[0], y[0]), NocsHalf(info, r, t[1], x[1], y[1])));
  }
}

// The second half of NormalizeAndIncidence16, given inv = 1 / |n|.
void OrientAndIncidence16(__m512 dx, __m512 dy, __m512 inv, __m512* nx, __m512* ny, __m512* nz,
                          __m512* inc) {
  const __m512 one = _mm512_set1_ps(1.0f), zero = _mm512_setzero_ps();
  const __m512 x = *nx, y = *ny, z = *nz;
  const __m512 dlen2 =
      _mm512_add_ps(_mm512_add_ps(_mm512_mul_ps(dx, dx), _mm512_mul_ps(dy, dy)), one);
  const __m512 dinv = _mm512_div_ps(one, _mm512_sqrt_ps(dlen2));
  const __m512 dot = _mm512_add_ps(_mm512_add_ps(_mm512_mul_ps(x, dx), _mm512_mul_ps(y, dy)), z);
  const __m512 c = _mm512_mul_ps(_mm512_mul_ps(dot, inv), dinv);
  const __mmask16 facing_away = _mm512_cmp_ps_mask(c, zero, _CMP_GT_OQ);
  const __m512 flip = _mm512_mask_sub_ps(inv, facing_away, zero, inv);  // -inv exactly
  *nx = _mm512_mul_ps(x, flip);
  *ny = _mm512_mul_ps(y, flip);
  *nz = _mm512_mul_ps(z, flip);
  const __m512 a = _mm512_min_ps(_mm512_abs_ps(c), one);
  __m512 p = _mm512_set1_ps(kAcosPoly[0]);
  for (int k = 1; k < kAcosPolyTerms; ++k) {
    p = _mm512_add_ps(_mm512_mul_ps(p, a), _mm512_set1_ps(kAcosPoly[k]));
  }
  *inc = _mm512_mul_ps(_mm512_sqrt_ps(_mm512_max_ps(_mm512_sub_ps(one, a), zero)), p);
}

// NormalizeAndIncidence on 16 lanes: the same operations as the SSE version.
void NormalizeAndIncidence16(__m512 dx, __m512 dy, __m512* nx, __m512* ny, __m512* nz,
                             __m512* inc) {
  const __m512 x = *nx, y = *ny, z = *nz;
  const __m512 len2 =
      _mm512_add_ps(_mm512_add_ps(_mm512_mul_ps(x, x), _mm512_mul_ps(y, y)), _mm512_mul_ps(z, z));
  const __m512 inv = _mm512_div_ps(_mm512_set1_ps(1.0f),
                                   _mm512_sqrt_ps(_mm512_max_ps(len2, _mm512_set1_ps(1e-30f))));
  OrientAndIncidence16(dx, dy, inv, nx, ny, nz, inc);
}

// Row r (lanes 4r..4r+3) of a 16-lane register.
template <int R>
__m128 Row(__m512 v) {
  return _mm512_extractf32x4_ps(v, R);
}

// Stores one packet (4x4 pixels at px, py) from registers; labels as 16
// uint16 lanes. Lanes outside the tile (a ragged image edge) are skipped.
void StorePacket16(const PacketTargets& t, int px, int py, __mmask16 in_tile, __m512 z,
                   __m256i inst, __m256i cat, __m256i part, const __m512* nocs, __m512 nx,
                   __m512 ny, __m512 nz, __m512 inc) {
  px -= t.x0;
  py -= t.y0;
  if (in_tile == 0xFFFF) {
    const size_t p0 = static_cast<size_t>(py) * t.width + px;
    const size_t w = t.width;
    _mm_storeu_ps(t.depth + p0, Row<0>(z));
    _mm_storeu_ps(t.depth + p0 + w, Row<1>(z));
    _mm_storeu_ps(t.depth + p0 + 2 * w, Row<2>(z));
    _mm_storeu_ps(t.depth + p0 + 3 * w, Row<3>(z));
    if (t.inst_map) {
      auto rows16 = [&](uint16_t* map, __m256i v) {
        const __m128i lo = _mm256_castsi256_si128(v), hi = _mm256_extracti128_si256(v, 1);
        _mm_storel_epi64(reinterpret_cast<__m128i*>(map + p0), lo);
        _mm_storel_epi64(reinterpret_cast<__m128i*>(map + p0 + w), _mm_unpackhi_epi64(lo, lo));
        _mm_storel_epi64(reinterpret_cast<__m128i*>(map + p0 + 2 * w), hi);
        _mm_storel_epi64(reinterpret_cast<__m128i*>(map + p0 + 3 * w), _mm_unpackhi_epi64(hi, hi));
      };
      rows16(t.inst_map, inst);
      rows16(t.cat_map, cat);
      if (t.part_map) rows16(t.part_map, part);
    }
    if (t.nocs) {
      StoreXyz4(t.nocs + 3 * p0, Row<0>(nocs[0]), Row<0>(nocs[1]), Row<0>(nocs[2]));
      StoreXyz4(t.nocs + 3 * (p0 + w), Row<1>(nocs[0]), Row<1>(nocs[1]), Row<1>(nocs[2]));
      StoreXyz4(t.nocs + 3 * (p0 + 2 * w), Row<2>(nocs[0]), Row<2>(nocs[1]), Row<2>(nocs[2]));
      StoreXyz4(t.nocs + 3 * (p0 + 3 * w), Row<3>(nocs[0]), Row<3>(nocs[1]), Row<3>(nocs[2]));
    }
    if (t.normals) {
      StoreXyz4(t.normals + 3 * p0, Row<0>(nx), Row<0>(ny), Row<0>(nz));
      StoreXyz4(t.normals + 3 * (p0 + w), Row<1>(nx), Row<1>(ny), Row<1>(nz));
      StoreXyz4(t.normals + 3 * (p0 + 2 * w), Row<2>(nx), Row<2>(ny), Row<2>(nz));
      StoreXyz4(t.normals + 3 * (p0 + 3 * w), Row<3>(nx), Row<3>(ny), Row<3>(nz));
      _mm_storeu_ps(t.incidence + p0, Row<0>(inc));
      _mm_storeu_ps(t.incidence + p0 + w, Row<1>(inc));
      _mm_storeu_ps(t.incidence + p0 + 2 * w, Row<2>(inc));
      _mm_storeu_ps(t.incidence + p0 + 3 * w, Row<3>(inc));
    }
    return;
  }
  // Ragged edge: through packet-local arrays (one 64-byte store each, read
  // back lane by lane, which store forwarding serves).
  PacketLanes<16> s;
  _mm512_store_ps(s.z, z);
  for (int k = 0; k < 3; ++k) _mm512_store_ps(s.nocs[k], nocs[k]);
  _mm512_store_ps(s.normal[0], nx);
  _mm512_store_ps(s.normal[1], ny);
  _mm512_store_ps(s.normal[2], nz);
  _mm512_store_ps(s.inc, inc);
  _mm256_store_si256(reinterpret_cast<__m256i*>(s.inst), inst);
  _mm256_store_si256(reinterpret_cast<__m256i*>(s.cat), cat);
  _mm256_store_si256(reinterpret_cast<__m256i*>(s.part), part);
  StoreLanes(t, px, py, in_tile, s);
}

// Depth only: z of the hit (hit_geometry.h) where hit, else 0.
void StoreDepth16(float* depth, int width, int px, int py, __mmask16 in_tile, const RTCRayHit16& rh,
                  const InstanceInfo* table) {
  const __m512i invalid = _mm512_set1_epi32(static_cast<int>(RTC_INVALID_GEOMETRY_ID));
  const __mmask16 hit =
      in_tile & _mm512_cmpneq_epi32_mask(_mm512_load_si512(rh.hit.geomID), invalid);
  const __m512i inst_v = _mm512_load_si512(rh.hit.instID[0]);
  const __m512i prim = _mm512_load_si512(rh.hit.primID);
  const __m512 dx = _mm512_load_ps(rh.ray.dir_x), dy = _mm512_load_ps(rh.ray.dir_y);
  const __m512 tfar = _mm512_load_ps(rh.ray.tfar);
  __m512 z = _mm512_setzero_ps();
  for (__mmask16 remaining = hit; remaining;) {
    const unsigned g = rh.hit.instID[0][__builtin_ctz(remaining)];
    const __mmask16 m =
        remaining & _mm512_cmpeq_epi32_mask(inst_v, _mm512_set1_epi32(static_cast<int>(g)));
    remaining &= static_cast<__mmask16>(~m);
    const __m512i faces16 = _mm512_slli_epi32(ResolveTies16(table[g], m, rh, prim), 4);
    __m512 fx, fy, fz;
    ShadeGeometry16(table[g], m, faces16, dx, dy, tfar, &fx, &fy, &fz, &z, nullptr);
  }
  if (in_tile == 0xFFFF) {
    const size_t p0 = static_cast<size_t>(py) * width + px;
    _mm_storeu_ps(depth + p0, Row<0>(z));
    _mm_storeu_ps(depth + p0 + width, Row<1>(z));
    _mm_storeu_ps(depth + p0 + 2 * width, Row<2>(z));
    _mm_storeu_ps(depth + p0 + 3 * width, Row<3>(z));
    return;
  }
  alignas(64) float za[16];
  _mm512_store_ps(za, z);
  for (int i = 0; i < 16; ++i) {
    if ((in_tile >> i) & 1) depth[static_cast<size_t>(py + i / 4) * width + px + i % 4] = za[i];
  }
}

// Shades one traced 16-lane packet and stores it: per instance present in
// the packet (usually one, at silhouettes two or three) one masked pass of
// gathers (face normal, the triangle's 3 vertex indices and 9 coordinates,
// part label) and the arithmetic of the SSE path on 16 lanes. Visible-pixel
// statistics go to `local` (null = not wanted).
void ShadePacket16(const PacketTargets& t, int px, int py, __mmask16 in_tile, const RTCRayHit16& rh,
                   const InstanceInfo* table, VisibleStats* local, const size_t* part_offset) {
  const __m512i invalid = _mm512_set1_epi32(static_cast<int>(RTC_INVALID_GEOMETRY_ID));
  const __m512i inst_v = _mm512_load_si512(rh.hit.instID[0]);
  const __mmask16 hit =
      in_tile & _mm512_cmpneq_epi32_mask(_mm512_load_si512(rh.hit.geomID), invalid);
  const __m512 tfar = _mm512_load_ps(rh.ray.tfar);
  const __m512 dx = _mm512_load_ps(rh.ray.dir_x), dy = _mm512_load_ps(rh.ray.dir_y);
  const __m512 zero = _mm512_setzero_ps();
  const __m512i prim = _mm512_load_si512(rh.hit.primID);
  const __m512i prim16 = _mm512_slli_epi32(prim, 4);  // MeshRecord::kRecord floats per face
  __m512 z = zero;
  const __m256i zero16 = _mm256_setzero_si256();
  const bool normals = t.normals != nullptr;
  // A whole packet on one support plane (most of a table scene): one normal.
  if (normals && hit == 0xFFFF) {
    const unsigned first = rh.hit.instID[0][0];
    if (table[first].flat &&
        _mm512_cmpeq_epi32_mask(inst_v, _mm512_set1_epi32(static_cast<int>(first))) == 0xFFFF) {
      __m512 fx, fy, fz;
      ShadeGeometry16(table[first], hit, prim16, dx, dy, tfar, &fx, &fy, &fz, &z, nullptr);
      const Vec3f& n = table[first].flat_normal;
      __m512 nx = _mm512_set1_ps(n.x()), ny = _mm512_set1_ps(n.y()), nz = _mm512_set1_ps(n.z());
      __m512 inc;
      // |n| once per frame (InstanceInfo::flat_inv_length): the same bits as
      // normalising per packet.
      OrientAndIncidence16(dx, dy, _mm512_set1_ps(table[first].flat_inv_length), &nx, &ny, &nz,
                           &inc);
      const __m512 nocs[3] = {zero, zero, zero};
      StorePacket16(t, px, py, in_tile, z, zero16, zero16, zero16, nocs, nx, ny, nz, inc);
      return;
    }
  }
  __m512 nx = zero, ny = zero, nz = zero;
  __m512 nocs[3] = {zero, zero, zero};
  __m512i inst = _mm512_setzero_si512(), cat = inst, part = inst;
  __mmask16 remaining = hit;
  while (remaining) {
    const unsigned g = rh.hit.instID[0][__builtin_ctz(remaining)];
    const __mmask16 m =
        remaining & _mm512_cmpeq_epi32_mask(inst_v, _mm512_set1_epi32(static_cast<int>(g)));
    remaining &= static_cast<__mmask16>(~m);
    const InstanceInfo& info = table[g];
    const MeshRecord& mesh = *info.mesh;
    const float* rec = mesh.face_records;
    const __m512i faces16 = _mm512_slli_epi32(ResolveTies16(info, m, rh, prim), 4);
    auto field = [&](int k) {
      return _mm512_mask_i32gather_ps(zero, m, _mm512_add_epi32(faces16, _mm512_set1_epi32(k)), rec,
                                      4);
    };
    __m512 fx, fy, fz;
    ShadeGeometry16(info, m, faces16, dx, dy, tfar, &fx, &fy, &fz, &z,
                    t.nocs && info.object_index >= 0 ? nocs : nullptr);
    if (normals) {
      const Mat3f& r = info.normal_from_mesh;
      auto rot = [&](int row) {
        return _mm512_add_ps(_mm512_add_ps(_mm512_mul_ps(_mm512_set1_ps(r(row, 0)), fx),
                                           _mm512_mul_ps(_mm512_set1_ps(r(row, 1)), fy)),
                             _mm512_mul_ps(_mm512_set1_ps(r(row, 2)), fz));
      };
      nx = _mm512_mask_mov_ps(nx, m, rot(0));
      ny = _mm512_mask_mov_ps(ny, m, rot(1));
      nz = _mm512_mask_mov_ps(nz, m, rot(2));
    }
    if (info.object_index < 0) continue;  // support geometry: no labels
    inst = _mm512_mask_mov_epi32(inst, m, _mm512_set1_epi32(info.instance_id));
    cat = _mm512_mask_mov_epi32(cat, m, _mm512_set1_epi32(info.category_id));
    if (mesh.num_parts) {
      part = _mm512_mask_mov_epi32(part, m, _mm512_castps_si512(field(MeshRecord::kRecordPart)));
    }
    if (local) {
      // Pixel count and bbox from the lane mask: lane i is (px + i % 4, py + i / 4).
      const int k = info.object_index;
      const unsigned bits = m;
      const unsigned cols = (bits | bits >> 4 | bits >> 8 | bits >> 12) & 0xF;
      int row_first = 4, row_last = -1;
      for (int row = 0; row < 4; ++row) {
        if ((bits >> (4 * row)) & 0xF) {
          row_first = std::min(row_first, row);
          row_last = row;
        }
      }
      local->AddBox(k, __builtin_popcount(bits), px + __builtin_ctz(cols), py + row_first,
                    px + 31 - __builtin_clz(cols), py + row_last);
      if (mesh.num_parts) {
        int64_t* counts = &local->parts[part_offset[k]];
        if (mesh.num_parts <= 16) {
          // One compare per label (the categories have 1-4 parts): a lane
          // by lane ++counts[label] made each pixel wait for the previous
          // pixel's store to the same counter.
          for (int p = 0; p < mesh.num_parts; ++p) {
            counts[p] +=
                __builtin_popcount(_mm512_mask_cmpeq_epi32_mask(m, part, _mm512_set1_epi32(p + 1)));
          }
        } else {
          alignas(64) int labels[16];
          _mm512_store_si512(labels, part);
          for (unsigned b = bits; b; b &= b - 1) ++counts[labels[__builtin_ctz(b)] - 1];
        }
      }
    }
  }
  __m512 inc = zero;
  if (normals) NormalizeAndIncidence16(dx, dy, &nx, &ny, &nz, &inc);
  // Lanes that missed: incidence 0 (the SSE path multiplies by hit = 0).
  inc = _mm512_maskz_mov_ps(hit, inc);
  StorePacket16(t, px, py, in_tile, z, _mm512_cvtepi32_epi16(inst), _mm512_cvtepi32_epi16(cat),
                _mm512_cvtepi32_epi16(part), nocs, nx, ny, nz, inc);
}

}  // namespace

RTCIntersectContext CoherentContext16() {
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  return context;
}

void InitFixedRayFields16(RTCRayHit16* rh) { InitFixedRayFields<16>(rh, 0xFFFFFFFFu); }

namespace {

// Copies n bytes: the whole 64-byte lines of [dst, dst + n) with streaming
// stores (no read-for-ownership of lines that are overwritten anyway, and the
// frame does not evict the BVH from the caches), the partial lines at the
// two ends with ordinary stores.
inline void CopyStreaming(char* dst, const char* src, size_t n) {
  const uintptr_t a = reinterpret_cast<uintptr_t>(dst);
  const size_t head = std::min<size_t>(((a + 63) & ~uintptr_t{63}) - a, n);
  // The partial lines by memcpy (masked byte stores are slow here).
  if (head) std::memcpy(dst, src, head);
  size_t i = head;
  for (; i + 64 <= n; i += 64) {
    _mm512_stream_si512(reinterpret_cast<__m512i*>(dst + i), _mm512_loadu_si512(src + i));
  }
  if (i < n) std::memcpy(dst + i, src + i, n - i);
}

// Prefetches the face record of every hit of a traced packet that the
// shading will gather: none for a packet wholly on a support plane (one
// normal for all), the 16 addresses in one vector step for a packet on one
// instance, lane by lane at silhouettes. (Looked up lane by lane for every
// packet, this cost about what it saved.)
inline void PrefetchFaceRecords(const RTCRayHit16& rh, const InstanceInfo* table) {
  const __m512i invalid = _mm512_set1_epi32(static_cast<int>(RTC_INVALID_GEOMETRY_ID));
  const __mmask16 hit = _mm512_cmpneq_epi32_mask(_mm512_load_si512(rh.hit.geomID), invalid);
  if (!hit) return;
  const __m512i inst = _mm512_load_si512(rh.hit.instID[0]);
  const unsigned g = rh.hit.instID[0][__builtin_ctz(hit)];
  const InstanceInfo& info = table[g];
  const bool one_instance =
      _mm512_mask_cmpeq_epi32_mask(hit, inst, _mm512_set1_epi32(static_cast<int>(g))) == hit;
  if (one_instance) {
    if (info.flat) return;
    alignas(64) uint64_t address[16];
    const __m512i base = _mm512_set1_epi64(reinterpret_cast<int64_t>(info.mesh->face_records));
    const __m512i prim = _mm512_load_si512(rh.hit.primID);
    const __m512i lo = _mm512_slli_epi64(_mm512_cvtepu32_epi64(_mm512_castsi512_si256(prim)), 6);
    const __m512i hi =
        _mm512_slli_epi64(_mm512_cvtepu32_epi64(_mm512_extracti64x4_epi64(prim, 1)), 6);
    _mm512_store_si512(address, _mm512_add_epi64(base, lo));
    _mm512_store_si512(address + 8, _mm512_add_epi64(base, hi));
    for (unsigned b = hit; b; b &= b - 1) {
      _mm_prefetch(reinterpret_cast<const char*>(address[__builtin_ctz(b)]), _MM_HINT_T0);
    }
    return;
  }
  for (unsigned b = hit; b; b &= b - 1) {
    const int i = __builtin_ctz(b);
    const MeshRecord& mesh = *table[rh.hit.instID[0][i]].mesh;
    _mm_prefetch(reinterpret_cast<const char*>(mesh.face_records +
                                               MeshRecord::kRecord * size_t{rh.hit.primID[i]}),
                 _MM_HINT_T0);
  }
}

// TraceTiles (packet_tracing.h) for 16-wide packets over every pixel of the
// tiles from tnear 0, with AVX-512 ray set-up, in batches: the
// packets of a batch are traced one after another and only then shaded
// (on_packet), in trace order. Why: Embree writes the hits with masked
// stores, which cannot be forwarded to the shading's loads; read right after
// the trace, each such load waited until every older store, including the
// previous packet's cache-missing image stores, had reached the cache. A
// batch later those stores have long drained.
// With `prefetch` (the frame's instance table), the face records of each
// packet's hits are prefetched while the rest of the batch is traced.
template <typename OnPacket>
void TraceTiles16(RTCScene scene, const RayGen& gen, const TileGrid& grid, int begin, int end,
                  OnPacket&& on_packet, const InstanceInfo* prefetch = nullptr) {
  constexpr int kBatch = kTraceBatch16;
  struct alignas(64) Slot {
    RTCRayHit16 rh;
    int valid[16];
    int in_tile[16];
    int px, py;
  };
  std::vector<Slot> slots(kBatch);  // ~1.6 kB each: on the heap, not the TBB task's stack
  RTCIntersectContext context = CoherentContext16();
  for (Slot& slot : slots) InitFixedRayFields16(&slot.rh);
  int queued = 0;
  auto flush = [&] {
    for (int j = 0; j < queued; ++j) {
      const Slot& slot = slots[j];
      on_packet(slot.px, slot.py, slot.in_tile, slot.valid, slot.rh);
    }
    queued = 0;
  };
  for (int t = begin; t < end; ++t) {
    int tx0, ty0, tx1, ty1;
    grid.Tile(t, &tx0, &ty0, &tx1, &ty1);
    for (int py = ty0; py < ty1; py += 4) {
      const float dy0 = gen.Dy(py), dy1 = gen.Dy(py + 1), dy2 = gen.Dy(py + 2),
                  dy3 = gen.Dy(py + 3);
      const int rows = std::min(ty1 - py, 4);
      for (int px = tx0; px < tx1; px += 4) {
        // Lane i is pixel (px + i % 4, py + i / 4).
        const int cols = std::min(tx1 - px, 4);
        unsigned in_mask = 0;
        for (int r = 0; r < rows; ++r) in_mask |= ((1u << cols) - 1) << (4 * r);
        const __mmask16 valid_mask = static_cast<__mmask16>(in_mask);
        Slot& slot = slots[queued++];
        slot.px = px;
        slot.py = py;
        SetupRays16AndInTile(
            &slot.rh, slot.valid, slot.in_tile, valid_mask, static_cast<__mmask16>(in_mask),
            _mm_setr_ps(gen.Dx(px), gen.Dx(px + 1), gen.Dx(px + 2), gen.Dx(px + 3)), dy0, dy1, dy2,
            dy3, nullptr);
        rtcIntersect16(slot.valid, scene, &context, &slot.rh);
        // A packet late, as RenderTiles16 does.
        if (prefetch && queued >= 2) PrefetchFaceRecords(slots[queued - 2].rh, prefetch);
        if (queued == kBatch) {
          if (prefetch) PrefetchFaceRecords(slots[queued - 1].rh, prefetch);
          flush();
        }
      }
    }
  }
  if (prefetch && queued >= 1) PrefetchFaceRecords(slots[queued - 1].rh, prefetch);
  flush();
}

}  // namespace

// The full-frame pass with 16-wide packets, over tiles as wide as the image
// (or kBandWidth, see packet_tracing.h): per packet row of a tile, trace its
// packets in batches of up to kTraceBatch16 (see TraceTiles16), shading each
// batch into a staging band (4 rows x tile width in the images' layouts),
// and copying the whole lines the batch completed to the images with
// CopyStreaming right after. The frame's ~11 MB then cost no reads for
// ownership and do not push the BVH out of the caches: all outputs 14.1 ->
// 12.4 CPU ms per frame on the benchmark scene (min of 5 alternating runs).
// Same per-pixel values as shading straight into the images.
void RenderTiles16(RTCScene scene, const RayGen& gen, const TileGrid& grid, int begin, int end,
                   const PacketTargets& frame, const InstanceInfo* table, VisibleStats* local,
                   const size_t* part_offset) {
  const int tw = grid.tw();
  const int packets = (tw + 3) / 4;
  const int batch = std::min(packets, kTraceBatch16);
  struct alignas(64) Slot {
    RTCRayHit16 rh;
    int valid[16];
    int px;
    __mmask16 in_tile;
  };
  // Left uninitialised (new T[n]): every field that is read is written
  // first, and zero-filling ~140 kB per TBB task showed in perf.
  const std::unique_ptr<Slot[]> slots(new Slot[batch]);
  RTCIntersectContext context = CoherentContext16();
  for (int j = 0; j < batch; ++j) InitFixedRayFields16(&slots[j].rh);
  StagingBand band(frame, tw, packets, 4);
  alignas(64) int in_tile_flags[16];
  for (int t = begin; t < end; ++t) {
    int tx0, ty0, tx1, ty1;
    grid.Tile(t, &tx0, &ty0, &tx1, &ty1);
    for (int py = ty0; py < ty1; py += 4) {
      const int rows = std::min(ty1 - py, 4);
      const PacketTargets& st = band.Targets(tx0, py);
      for (int cx = tx0; cx < tx1; cx += 4 * batch) {
        const int cx1 = std::min(tx1, cx + 4 * batch);
        int queued = 0;
        for (int px = cx; px < cx1; px += 4) {
          const int cols = std::min(tx1 - px, 4);
          unsigned in_mask = 0;
          for (int r = 0; r < rows; ++r) in_mask |= ((1u << cols) - 1) << (4 * r);
          Slot& slot = slots[queued++];
          slot.px = px;
          slot.in_tile = static_cast<__mmask16>(in_mask);
          SetupRays16AndInTile(
              &slot.rh, slot.valid, in_tile_flags, slot.in_tile, slot.in_tile,
              _mm_setr_ps(gen.Dx(px), gen.Dx(px + 1), gen.Dx(px + 2), gen.Dx(px + 3)), gen.Dy(py),
              gen.Dy(py + 1), gen.Dy(py + 2), gen.Dy(py + 3), nullptr);
          rtcIntersect16(slot.valid, scene, &context, &slot.rh);
          // The face records the shading will gather, requested a packet late
          // (the hits of the packet just traced are not yet readable without
          // a stall) so that they arrive while the rest of the batch is traced.
          if (queued >= 2) PrefetchFaceRecords(slots[queued - 2].rh, table);
        }
        if (queued >= 1) PrefetchFaceRecords(slots[queued - 1].rh, table);
        for (int j = 0; j < queued; ++j) {
          ShadePacket16(st, slots[j].px, py, slots[j].in_tile, slots[j].rh, table, local,
                        part_offset);
        }
        // Copy out what the batch completed while it is still in L1 (a whole
        // band row copied at its end came back from L2/L3 after Embree's
        // traversal had run through the caches: 0.6-0.8 of ~1 ms per frame):
        // per channel and row, the whole 64-byte lines up to the batch's end,
        // and at the row's end the rest.
        band.CopyOut(rows, cx1, tx1, CopyStreaming);
      }
    }
  }
  _mm_sfence();  // streaming stores are weakly ordered: publish them before the task ends
}

void TraceDepth16(RTCScene scene, const RayGen& gen, const TileGrid& grid, int begin, int end,
                  const InstanceInfo* table, float* depth, int width) {
  TraceTiles16(
      scene, gen, grid, begin, end,
      [&](int px, int py, const int* in_tile, const int*, const RTCRayHit16& rh) {
        StoreDepth16(depth, width, px, py, InTileMask16(in_tile), rh, table);
      },
      table);
}

int64_t TraceBare16(RTCScene scene, const RayGen& gen, const TileGrid& grid, int begin, int end) {
  int64_t hits = 0;
  TraceTiles16(scene, gen, grid, begin, end,
               [&hits](int, int, const int* in_tile, const int*, const RTCRayHit16& rh) {
                 for (int i = 0; i < 16; ++i) {
                   hits += in_tile[i] && rh.hit.geomID[i] != RTC_INVALID_GEOMETRY_ID;
                 }
               });
  return hits;
}

}  // namespace rbpsim::renderer
