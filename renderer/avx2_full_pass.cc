// AVX2 kernels of the full pass (avx2_kernels.h): 8-wide packets (4x2
// pixels) set up, traced in batches, shaded in registers and streamed to the
// images; also the depth-only pass and the bare loop. The design of
// avx512_full_pass.cc (read its comments for the reasons) on 8 lanes of
// float and 4 of double, with vector masks instead of mask registers.
// Compiled with -mavx2 (this file only, no -mfma) and called only on CPUs
// with AVX2. Everything here is in an anonymous namespace but the kernels
// avx2_kernels.h declares, so that no inline function or template is shared
// with the baseline files (the linker could keep this file's AVX2 copy for
// them).
//
// Lane i of a packet is pixel (px + i % 4, py + i / 4): row 0 is the low
// 128 bits, row 1 the high 128. The arithmetic per lane is the same IEEE
// operations in the same order as the SSE code (portable_shading.cc and
// packet_tracing.h), so the frames are bit-identical.

#include <immintrin.h>

#include <algorithm>
#include <cstring>
#include <limits>
#include <memory>

#include "renderer/avx2_kernels.h"
#include "renderer/avx2_simd.h"
#include "renderer/hit_geometry.h"
#include "renderer/kernel_shared.h"
#include "renderer/portable_shading.h"

#ifndef __AVX2__
#error "avx2_full_pass.cc must be compiled with -mavx2"
#endif
#ifdef __FMA__
#error "avx2_full_pass.cc must be compiled without -mfma (unfused products and sums)"
#endif

namespace rbpsim::renderer {
namespace {

// Packets traced before they are shaded (one packet row of a 128-pixel span).
constexpr int kTraceBatch8 = 32;

// The lanes of a packet whose ray hit something.
unsigned HitBits8(const RTCRayHit8& rh) {
  const __m256i invalid = _mm256_set1_epi32(static_cast<int>(RTC_INVALID_GEOMETRY_ID));
  return ~Bits8(_mm256_cmpeq_epi32(
             _mm256_load_si256(reinterpret_cast<const __m256i*>(rh.hit.geomID)), invalid)) &
         0xFFu;
}

__m256i LoadInt8(const unsigned* p) {
  return _mm256_load_si256(reinterpret_cast<const __m256i*>(p));
}

// The ray fields of an 8-wide packet (one 32-byte store each) and its valid
// flags (lanes in `valid` are traced from tnear 0).
void SetupRays8(RTCRayHit8* rh, int* valid_out, unsigned valid, __m128 dx4, float dy0, float dy1) {
  const __m256i invalid = _mm256_set1_epi32(static_cast<int>(RTC_INVALID_GEOMETRY_ID));
  _mm256_store_si256(reinterpret_cast<__m256i*>(valid_out), LaneMask8(valid));
  _mm256_store_ps(rh->ray.dir_x, _mm256_set_m128(dx4, dx4));
  _mm256_store_ps(rh->ray.dir_y, _mm256_set_m128(_mm_set1_ps(dy1), _mm_set1_ps(dy0)));
  _mm256_store_ps(rh->ray.tnear, _mm256_setzero_ps());
  _mm256_store_ps(rh->ray.tfar, _mm256_set1_ps(std::numeric_limits<float>::infinity()));
  _mm256_store_si256(reinterpret_cast<__m256i*>(rh->hit.geomID), invalid);
  _mm256_store_si256(reinterpret_cast<__m256i*>(rh->hit.instID[0]), invalid);
}

RTCIntersectContext CoherentContext8() {
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  return context;
}

// The valid-lane bits of the packet at (px, py) of a tile ending at (tx1, ty1).
unsigned InTileBits8(int px, int py, int tx1, int ty1) {
  const int cols = std::min(tx1 - px, 4);
  const unsigned row = (1u << cols) - 1;
  return ty1 - py >= 2 ? row | row << 4 : row;
}

// The four float lanes of one half as doubles, and back.
__m256d Lo(__m256 v) { return _mm256_cvtps_pd(_mm256_castps256_ps128(v)); }
__m256d Hi(__m256 v) { return _mm256_cvtps_pd(_mm256_extractf128_ps(v, 1)); }
__m256 Floats(__m256d lo, __m256d hi) {
  return _mm256_set_m128(_mm256_cvtpd_ps(hi), _mm256_cvtpd_ps(lo));
}

__m256d AbsPd(__m256d v) { return _mm256_andnot_pd(_mm256_set1_pd(-0.0), v); }

// CameraPlane (portable_shading.cc) on 4 lanes: the face plane in camera
// coordinates, w . p = c, from face normals n and plane offsets k.
void CameraPlane4(const InstanceInfo& info, __m256d n0, __m256d n1, __m256d n2, __m256d k,
                  __m256d* w, __m256d* c) {
  const double* m = info.mesh_from_camera;
  const double* o = info.camera_in_mesh;
  for (int j = 0; j < 3; ++j) {
    w[j] = _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(_mm256_set1_pd(m[j]), n0),
                                       _mm256_mul_pd(_mm256_set1_pd(m[3 + j]), n1)),
                         _mm256_mul_pd(_mm256_set1_pd(m[6 + j]), n2));
  }
  const __m256d no = _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(n0, _mm256_set1_pd(o[0])),
                                                 _mm256_mul_pd(n1, _mm256_set1_pd(o[1]))),
                                   _mm256_mul_pd(n2, _mm256_set1_pd(o[2])));
  *c = _mm256_sub_pd(k, no);
}

// t of the rays (x, y, 1) against the planes (w, c); Embree's tf where the
// plane gives none (RefineHit's UsablePlaneT).
__m256d PlaneT4(const __m256d* w, __m256d c, __m256d x, __m256d y, __m256d tf) {
  const __m256d nd =
      _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(w[0], x), _mm256_mul_pd(w[1], y)), w[2]);
  const __m256d t = _mm256_div_pd(c, nd);
  const __m256d ok =
      _mm256_and_pd(_mm256_cmp_pd(t, _mm256_setzero_pd(), _CMP_GT_OQ),
                    _mm256_cmp_pd(AbsPd(_mm256_sub_pd(t, tf)),
                                  _mm256_mul_pd(tf, _mm256_set1_pd(kRefineTolerance)), _CMP_LE_OQ));
  return _mm256_blendv_pd(tf, t, ok);
}

// NOCS component r of the hit points at t along (x, y, 1).
__m256d Nocs4(const InstanceInfo& info, int r, __m256d t, __m256d x, __m256d y) {
  const double* m = info.mesh_from_camera;
  const __m256d dm = _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(_mm256_set1_pd(m[3 * r]), x),
                                                 _mm256_mul_pd(_mm256_set1_pd(m[3 * r + 1]), y)),
                                   _mm256_set1_pd(m[3 * r + 2]));
  return _mm256_add_pd(_mm256_add_pd(_mm256_set1_pd(info.camera_in_mesh[r]), _mm256_mul_pd(t, dm)),
                       _mm256_set1_pd(0.5));
}

// The face records of a packet's lanes: rows[i] = lane i's record (record 0
// for lanes outside the instance pass's mask, whose values are blended away).
// The shading reads them with plain loads and transposes in registers
// instead of 9 AVX2 gathers per packet: the same time on this Zen 5 (the
// cost is the records' cache misses either way), and gathers are slow on
// microcoded and slow on the AVX2-only AMD CPUs this path is for (Zen 1-3).
struct FaceRows8 {
  const float* rows[8];
};

FaceRows8 Rows8(const float* rec, __m256i prim, __m256i mask_i) {
  alignas(32) uint32_t p[8];
  _mm256_store_si256(reinterpret_cast<__m256i*>(p), _mm256_and_si256(prim, mask_i));
  FaceRows8 r;
  for (int i = 0; i < 8; ++i) r.rows[i] = rec + MeshRecord::kRecord * size_t{p[i]};
  return r;
}

// Record floats f .. f + 3 of the 8 lanes: out[k] = float f + k of every lane.
void Fields8(const FaceRows8& r, int f, __m256* out) {
  __m256 v[4];
  for (int j = 0; j < 4; ++j) v[j] = _mm256_loadu2_m128(r.rows[j + 4] + f, r.rows[j] + f);
  const __m256 t0 = _mm256_unpacklo_ps(v[0], v[1]), t1 = _mm256_unpackhi_ps(v[0], v[1]);
  const __m256 t2 = _mm256_unpacklo_ps(v[2], v[3]), t3 = _mm256_unpackhi_ps(v[2], v[3]);
  out[0] = _mm256_shuffle_ps(t0, t2, _MM_SHUFFLE(1, 0, 1, 0));
  out[1] = _mm256_shuffle_ps(t0, t2, _MM_SHUFFLE(3, 2, 3, 2));
  out[2] = _mm256_shuffle_ps(t1, t3, _MM_SHUFFLE(1, 0, 1, 0));
  out[3] = _mm256_shuffle_ps(t1, t3, _MM_SHUFFLE(3, 2, 3, 2));
}

// The face normals, part labels (+1) and plane offsets of the 8 lanes.
struct FaceFields8 {
  __m256 n[3];
  __m256i part;
  __m256d k[2];  // lanes 0-3, 4-7
};

FaceFields8 LoadFaceFields8(const FaceRows8& r) {
  static_assert(MeshRecord::kRecordNormal == 9 && MeshRecord::kRecordPart == 12 &&
                    MeshRecord::kRecordPlaneOffset == 14,
                "the loads below follow the record layout");
  FaceFields8 f;
  __m256 b[4];
  Fields8(r, 8, b);  // unused, normal x, y, z
  f.n[0] = b[1];
  f.n[1] = b[2];
  f.n[2] = b[3];
  // Floats 12-15: part, unused, plane offset (a double).
  __m256 c[4];
  for (int j = 0; j < 4; ++j) c[j] = _mm256_loadu2_m128(r.rows[j + 4] + 12, r.rows[j] + 12);
  const __m256 p01 = _mm256_unpacklo_ps(c[0], c[1]), p23 = _mm256_unpacklo_ps(c[2], c[3]);
  f.part = _mm256_castps_si256(_mm256_shuffle_ps(p01, p23, _MM_SHUFFLE(1, 0, 1, 0)));
  const __m256d k01 = _mm256_unpackhi_pd(_mm256_castps_pd(c[0]), _mm256_castps_pd(c[1]));
  const __m256d k23 = _mm256_unpackhi_pd(_mm256_castps_pd(c[2]), _mm256_castps_pd(c[3]));
  f.k[0] = _mm256_permute2f128_pd(k01, k23, 0x20);  // lanes 0 1 2 3
  f.k[1] = _mm256_permute2f128_pd(k01, k23, 0x31);  // lanes 4 5 6 7
  return f;
}

// The face ids of the lanes m (hits on instance `info`, not a one_plane
// mesh) after the tie rule: MayTie's pre-test on 8 lanes, ResolveTie
// (portable_shading.cc) lane by lane where it fires. *rows: the records of
// prim on entry, of the returned faces on exit.
__m256i ResolveTies8(const InstanceInfo& info, unsigned m, __m256i mask_i, const RTCRayHit8& rh,
                     __m256i prim, FaceRows8* rows) {
  __m256 h[4];
  Fields8(*rows, MeshRecord::kRecordHeights, h);
  const __m256 u = _mm256_load_ps(rh.hit.u), v = _mm256_load_ps(rh.hit.v);
  const __m256 w = _mm256_sub_ps(_mm256_sub_ps(_mm256_set1_ps(1.0f), u), v);
  const __m256 d = _mm256_min_ps(_mm256_min_ps(_mm256_mul_ps(w, h[0]), _mm256_mul_ps(u, h[1])),
                                 _mm256_mul_ps(v, h[2]));
  const unsigned tie =
      m &
      Bits8(_mm256_cmp_ps(
          d, _mm256_set1_ps(static_cast<float>(kTiePreTestMargin * info.tie_epsilon)), _CMP_LE_OQ));
  if (!tie) return prim;
  alignas(32) uint32_t faces[8];
  _mm256_store_si256(reinterpret_cast<__m256i*>(faces), prim);
  for (unsigned bits = tie; bits; bits &= bits - 1) {
    const int i = __builtin_ctz(bits);
    faces[i] = ResolveTie(info, faces[i], rh.ray.dir_x[i], rh.ray.dir_y[i], rh.ray.tfar[i]);
  }
  const __m256i resolved = _mm256_load_si256(reinterpret_cast<const __m256i*>(faces));
  *rows = Rows8(info.mesh->face_records, resolved, mask_i);
  return resolved;
}

// The face normals (*fx, *fy, *fz), part labels (*part, the record's part
// + 1) and the hit formula's depth (into *z) and, with nocs non-null, NOCS
// (into nocs[3]) of the lanes `mask` of a packet whose hits lie on instance
// `info`, faces `faces` (after the tie rule); other lanes keep their z and
// NOCS (ShadeGeometry16 on 8 lanes). A one_plane mesh needs no per-lane
// record.
void ShadeGeometry8(const InstanceInfo& info, __m256i mask_i, __m256i faces, const FaceRows8* rows,
                    __m256 dx, __m256 dy, __m256 tfar, __m256* fx, __m256* fy, __m256* fz,
                    __m256i* part, __m256* z, __m256* nocs) {
  const MeshRecord& mesh = *info.mesh;
  const float* rec = mesh.face_records;
  const __m256 mask = _mm256_castsi256_ps(mask_i);
  const __m256d x[2] = {Lo(dx), Hi(dx)};
  const __m256d y[2] = {Lo(dy), Hi(dy)};
  const __m256d tf[2] = {Lo(tfar), Hi(tfar)};
  __m256d t[2];
  if (mesh.one_plane) {
    *fx = _mm256_set1_ps(rec[MeshRecord::kRecordNormal]);
    *fy = _mm256_set1_ps(rec[MeshRecord::kRecordNormal + 1]);
    *fz = _mm256_set1_ps(rec[MeshRecord::kRecordNormal + 2]);
    if (part) *part = LoadFaceFields8(Rows8(rec, faces, mask_i)).part;  // parts may differ
    const double* p = info.plane_in_camera;
    const __m256d w[3] = {_mm256_set1_pd(p[0]), _mm256_set1_pd(p[1]), _mm256_set1_pd(p[2])};
    for (int h = 0; h < 2; ++h) t[h] = PlaneT4(w, _mm256_set1_pd(p[3]), x[h], y[h], tf[h]);
  } else {
    const FaceRows8 own = rows ? FaceRows8{} : Rows8(rec, faces, mask_i);
    const FaceFields8 f = LoadFaceFields8(rows ? *rows : own);
    *fx = f.n[0];
    *fy = f.n[1];
    *fz = f.n[2];
    if (part) *part = f.part;
    const __m256d n0[2] = {Lo(*fx), Hi(*fx)};
    const __m256d n1[2] = {Lo(*fy), Hi(*fy)};
    const __m256d n2[2] = {Lo(*fz), Hi(*fz)};
    for (int h = 0; h < 2; ++h) {
      __m256d w[3], c;
      CameraPlane4(info, n0[h], n1[h], n2[h], f.k[h], w, &c);
      t[h] = PlaneT4(w, c, x[h], y[h], tf[h]);
    }
  }
  *z = _mm256_blendv_ps(*z, Floats(t[0], t[1]), mask);
  if (!nocs) return;
  for (int r = 0; r < 3; ++r) {
    nocs[r] = _mm256_blendv_ps(
        nocs[r], Floats(Nocs4(info, r, t[0], x[0], y[0]), Nocs4(info, r, t[1], x[1], y[1])), mask);
  }
}

// The faces of the lanes m of instance `info` after the tie rule, and their
// records in *rows (left unset for a one_plane mesh, which needs none).
__m256i HitFaces8(const InstanceInfo& info, unsigned m, __m256i mask_i, const RTCRayHit8& rh,
                  __m256i prim, FaceRows8* rows) {
  if (info.mesh->one_plane) return prim;
  *rows = Rows8(info.mesh->face_records, prim, mask_i);
  return ResolveTies8(info, m, mask_i, rh, prim, rows);
}

// The second half of NormalizeAndIncidence (packet_tracing.h), given
// inv = 1 / |n|: the same operations on 8 lanes.
void OrientAndIncidence8(__m256 dx, __m256 dy, __m256 inv, __m256* nx, __m256* ny, __m256* nz,
                         __m256* inc) {
  const __m256 one = _mm256_set1_ps(1.0f), zero = _mm256_setzero_ps();
  const __m256 sign_bit = _mm256_set1_ps(-0.0f);
  const __m256 x = *nx, y = *ny, z = *nz;
  const __m256 dlen2 =
      _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(dx, dx), _mm256_mul_ps(dy, dy)), one);
  const __m256 dinv = _mm256_div_ps(one, _mm256_sqrt_ps(dlen2));
  const __m256 dot = _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(x, dx), _mm256_mul_ps(y, dy)), z);
  const __m256 c = _mm256_mul_ps(_mm256_mul_ps(dot, inv), dinv);
  const __m256 flip =
      _mm256_xor_ps(inv, _mm256_and_ps(_mm256_cmp_ps(c, zero, _CMP_GT_OQ), sign_bit));
  *nx = _mm256_mul_ps(x, flip);
  *ny = _mm256_mul_ps(y, flip);
  *nz = _mm256_mul_ps(z, flip);
  const __m256 a = _mm256_min_ps(AbsPs(c), one);
  __m256 p = _mm256_set1_ps(kAcosPoly[0]);
  for (int k = 1; k < kAcosPolyTerms; ++k) {
    p = _mm256_add_ps(_mm256_mul_ps(p, a), _mm256_set1_ps(kAcosPoly[k]));
  }
  *inc = _mm256_mul_ps(_mm256_sqrt_ps(_mm256_max_ps(_mm256_sub_ps(one, a), zero)), p);
}

void NormalizeAndIncidence8(__m256 dx, __m256 dy, __m256* nx, __m256* ny, __m256* nz, __m256* inc) {
  const __m256 x = *nx, y = *ny, z = *nz;
  const __m256 len2 =
      _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(x, x), _mm256_mul_ps(y, y)), _mm256_mul_ps(z, z));
  const __m256 inv = _mm256_div_ps(_mm256_set1_ps(1.0f),
                                   _mm256_sqrt_ps(_mm256_max_ps(len2, _mm256_set1_ps(1e-30f))));
  OrientAndIncidence8(dx, dy, inv, nx, ny, nz, inc);
}

// StoreXyz4 (packet_tracing.h), kept in this file: 4 pixels' (x, y, z) as
// the {H, W, 3} images hold them, x0 y0 z0 x1 | y1 z1 x2 y2 | z2 x3 y3 z3.
void StoreXyz4Avx2(float* dst, __m128 x, __m128 y, __m128 z) {
  const __m128 xy_lo = _mm_unpacklo_ps(x, y);
  const __m128 xy_hi = _mm_unpackhi_ps(x, y);
  const __m128 a = _mm_shuffle_ps(z, x, _MM_SHUFFLE(1, 1, 0, 0));
  const __m128 b = _mm_shuffle_ps(y, z, _MM_SHUFFLE(1, 1, 1, 1));
  const __m128 c = _mm_shuffle_ps(z, xy_hi, _MM_SHUFFLE(3, 2, 3, 2));
  _mm_storeu_ps(dst, _mm_shuffle_ps(xy_lo, a, _MM_SHUFFLE(2, 0, 1, 0)));
  _mm_storeu_ps(dst + 4, _mm_shuffle_ps(b, xy_hi, _MM_SHUFFLE(1, 0, 2, 0)));
  _mm_storeu_ps(dst + 8, _mm_shuffle_ps(c, c, _MM_SHUFFLE(1, 3, 2, 0)));
}

__m128 Row0(__m256 v) { return _mm256_castps256_ps128(v); }
__m128 Row1(__m256 v) { return _mm256_extractf128_ps(v, 1); }

// 8 labels (32-bit lanes, each < 65536) as 8 uint16.
__m128i Labels16(__m256i v) {
  return _mm_packus_epi32(_mm256_castsi256_si128(v), _mm256_extracti128_si256(v, 1));
}

// Stores one shaded packet (4x2 pixels at px, py); lanes outside the tile
// (a ragged image edge) are skipped.
void StorePacket8(const PacketTargets& t, int px, int py, unsigned in_tile, __m256 z, __m128i inst,
                  __m128i cat, __m128i part, const __m256* nocs, __m256 nx, __m256 ny, __m256 nz,
                  __m256 inc) {
  px -= t.x0;
  py -= t.y0;
  if (in_tile == 0xFF) {
    const size_t p0 = static_cast<size_t>(py) * t.width + px;
    const size_t p1 = p0 + t.width;
    _mm_storeu_ps(t.depth + p0, Row0(z));
    _mm_storeu_ps(t.depth + p1, Row1(z));
    if (t.inst_map) {
      auto rows = [&](uint16_t* map, __m128i v) {
        _mm_storel_epi64(reinterpret_cast<__m128i*>(map + p0), v);
        _mm_storel_epi64(reinterpret_cast<__m128i*>(map + p1), _mm_unpackhi_epi64(v, v));
      };
      rows(t.inst_map, inst);
      rows(t.cat_map, cat);
      if (t.part_map) rows(t.part_map, part);
    }
    if (t.nocs) {
      StoreXyz4Avx2(t.nocs + 3 * p0, Row0(nocs[0]), Row0(nocs[1]), Row0(nocs[2]));
      StoreXyz4Avx2(t.nocs + 3 * p1, Row1(nocs[0]), Row1(nocs[1]), Row1(nocs[2]));
    }
    if (t.normals) {
      StoreXyz4Avx2(t.normals + 3 * p0, Row0(nx), Row0(ny), Row0(nz));
      StoreXyz4Avx2(t.normals + 3 * p1, Row1(nx), Row1(ny), Row1(nz));
      _mm_storeu_ps(t.incidence + p0, Row0(inc));
      _mm_storeu_ps(t.incidence + p1, Row1(inc));
    }
    return;
  }
  PacketLanes<8> s;
  _mm256_store_ps(s.z, z);
  for (int k = 0; k < 3; ++k) _mm256_store_ps(s.nocs[k], nocs[k]);
  _mm256_store_ps(s.normal[0], nx);
  _mm256_store_ps(s.normal[1], ny);
  _mm256_store_ps(s.normal[2], nz);
  _mm256_store_ps(s.inc, inc);
  _mm_store_si128(reinterpret_cast<__m128i*>(s.inst), inst);
  _mm_store_si128(reinterpret_cast<__m128i*>(s.cat), cat);
  _mm_store_si128(reinterpret_cast<__m128i*>(s.part), part);
  StoreLanes(t, px, py, in_tile, s);
}

// The depth of each hit lane (hit_geometry.h), 0 elsewhere.
__m256 Depth8(unsigned hit, const RTCRayHit8& rh, const InstanceInfo* table) {
  const __m256i inst_v = LoadInt8(rh.hit.instID[0]);
  const __m256i prim = LoadInt8(rh.hit.primID);
  const __m256 dx = _mm256_load_ps(rh.ray.dir_x), dy = _mm256_load_ps(rh.ray.dir_y);
  const __m256 tfar = _mm256_load_ps(rh.ray.tfar);
  __m256 z = _mm256_setzero_ps();
  for (unsigned remaining = hit; remaining;) {
    const unsigned g = rh.hit.instID[0][__builtin_ctz(remaining)];
    const unsigned m =
        remaining & Bits8(_mm256_cmpeq_epi32(inst_v, _mm256_set1_epi32(static_cast<int>(g))));
    remaining &= ~m;
    const __m256i mask_i = LaneMask8(m);
    FaceRows8 rows;
    const __m256i faces = HitFaces8(table[g], m, mask_i, rh, prim, &rows);
    __m256 fx, fy, fz;
    ShadeGeometry8(table[g], mask_i, faces, table[g].mesh->one_plane ? nullptr : &rows, dx, dy,
                   tfar, &fx, &fy, &fz, nullptr, &z, nullptr);
  }
  return z;
}

// Shades one traced 8-lane packet and stores it (ShadePacket16 on 8 lanes):
// one masked pass per instance present in the packet.
void ShadePacket8(const PacketTargets& t, int px, int py, unsigned in_tile, const RTCRayHit8& rh,
                  const InstanceInfo* table, VisibleStats* local, const size_t* part_offset) {
  const __m256i inst_v = LoadInt8(rh.hit.instID[0]);
  const unsigned hit = in_tile & HitBits8(rh);
  const __m256 tfar = _mm256_load_ps(rh.ray.tfar);
  const __m256 dx = _mm256_load_ps(rh.ray.dir_x), dy = _mm256_load_ps(rh.ray.dir_y);
  const __m256 zero = _mm256_setzero_ps();
  const __m256i prim = LoadInt8(rh.hit.primID);
  const __m128i zero16 = _mm_setzero_si128();
  const bool normals = t.normals != nullptr;
  __m256 z = zero;
  // A whole packet on one support plane: one normal.
  if (normals && hit == 0xFF) {
    const unsigned first = rh.hit.instID[0][0];
    if (table[first].flat &&
        Bits8(_mm256_cmpeq_epi32(inst_v, _mm256_set1_epi32(static_cast<int>(first)))) == 0xFF) {
      __m256 fx, fy, fz;
      ShadeGeometry8(table[first], _mm256_set1_epi32(-1), prim, nullptr, dx, dy, tfar, &fx, &fy,
                     &fz, nullptr, &z, nullptr);
      const Vec3f& n = table[first].flat_normal;
      __m256 nx = _mm256_set1_ps(n.x()), ny = _mm256_set1_ps(n.y()), nz = _mm256_set1_ps(n.z());
      __m256 inc;
      OrientAndIncidence8(dx, dy, _mm256_set1_ps(table[first].flat_inv_length), &nx, &ny, &nz,
                          &inc);
      const __m256 nocs[3] = {zero, zero, zero};
      StorePacket8(t, px, py, in_tile, z, zero16, zero16, zero16, nocs, nx, ny, nz, inc);
      return;
    }
  }
  __m256 nx = zero, ny = zero, nz = zero;
  __m256 nocs[3] = {zero, zero, zero};
  __m256i inst = _mm256_setzero_si256(), cat = inst, part = inst;
  unsigned remaining = hit;
  while (remaining) {
    const unsigned g = rh.hit.instID[0][__builtin_ctz(remaining)];
    const __m256i same = _mm256_cmpeq_epi32(inst_v, _mm256_set1_epi32(static_cast<int>(g)));
    const unsigned m = remaining & Bits8(same);
    remaining &= ~m;
    const __m256i mask_i = LaneMask8(m);
    const __m256 mask = _mm256_castsi256_ps(mask_i);
    const InstanceInfo& info = table[g];
    const MeshRecord& mesh = *info.mesh;
    FaceRows8 rows;
    const __m256i faces = HitFaces8(info, m, mask_i, rh, prim, &rows);
    __m256 fx, fy, fz;
    __m256i labels = _mm256_setzero_si256();
    ShadeGeometry8(info, mask_i, faces, mesh.one_plane ? nullptr : &rows, dx, dy, tfar, &fx, &fy,
                   &fz, mesh.num_parts ? &labels : nullptr, &z,
                   t.nocs && info.object_index >= 0 ? nocs : nullptr);
    if (normals) {
      const float* r = info.normal_from_mesh.data();  // column-major: r[row + 3 * col]
      auto rot = [&](int row) {
        return _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(_mm256_set1_ps(r[row]), fx),
                                           _mm256_mul_ps(_mm256_set1_ps(r[row + 3]), fy)),
                             _mm256_mul_ps(_mm256_set1_ps(r[row + 6]), fz));
      };
      nx = _mm256_blendv_ps(nx, rot(0), mask);
      ny = _mm256_blendv_ps(ny, rot(1), mask);
      nz = _mm256_blendv_ps(nz, rot(2), mask);
    }
    if (info.object_index < 0) continue;  // support geometry: no labels
    inst = _mm256_blendv_epi8(inst, _mm256_set1_epi32(info.instance_id), mask_i);
    cat = _mm256_blendv_epi8(cat, _mm256_set1_epi32(info.category_id), mask_i);
    if (mesh.num_parts) part = _mm256_blendv_epi8(part, labels, mask_i);
    if (local) {
      // Pixel count and bbox from the lane bits: lane i is (px + i % 4, py + i / 4).
      const int k = info.object_index;
      const unsigned cols = (m | m >> 4) & 0xF;
      const int row_first = (m & 0xF) ? 0 : 1;
      const int row_last = (m & 0xF0) ? 1 : 0;
      local->AddBox(k, __builtin_popcount(m), px + __builtin_ctz(cols), py + row_first,
                    px + 31 - __builtin_clz(cols), py + row_last);
      if (mesh.num_parts) {
        int64_t* counts = &local->parts[part_offset[k]];
        if (mesh.num_parts <= 16) {
          // One compare per label (see ShadePacket16).
          for (int p = 0; p < mesh.num_parts; ++p) {
            counts[p] +=
                __builtin_popcount(m & Bits8(_mm256_cmpeq_epi32(labels, _mm256_set1_epi32(p + 1))));
          }
        } else {
          alignas(32) int lane_labels[8];
          _mm256_store_si256(reinterpret_cast<__m256i*>(lane_labels), labels);
          for (unsigned b = m; b; b &= b - 1) ++counts[lane_labels[__builtin_ctz(b)] - 1];
        }
      }
    }
  }
  __m256 inc = zero;
  if (normals) NormalizeAndIncidence8(dx, dy, &nx, &ny, &nz, &inc);
  // Lanes that missed: incidence 0 (the SSE path multiplies by hit = 0).
  inc = _mm256_and_ps(inc, _mm256_castsi256_ps(LaneMask8(hit)));
  StorePacket8(t, px, py, in_tile, z, Labels16(inst), Labels16(cat), Labels16(part), nocs, nx, ny,
               nz, inc);
}

// Copies n bytes: whole 64-byte lines of the destination with streaming
// stores, the partial lines at the two ends with ordinary ones (see
// CopyStreaming in avx512_full_pass.cc).
void CopyStreaming8(char* dst, const char* src, size_t n) {
  const uintptr_t a = reinterpret_cast<uintptr_t>(dst);
  const size_t head = std::min<size_t>(((a + 63) & ~uintptr_t{63}) - a, n);
  if (head) std::memcpy(dst, src, head);
  size_t i = head;
  for (; i + 64 <= n; i += 64) {
    _mm256_stream_si256(reinterpret_cast<__m256i*>(dst + i),
                        _mm256_loadu_si256(reinterpret_cast<const __m256i*>(src + i)));
    _mm256_stream_si256(reinterpret_cast<__m256i*>(dst + i + 32),
                        _mm256_loadu_si256(reinterpret_cast<const __m256i*>(src + i + 32)));
  }
  if (i < n) std::memcpy(dst + i, src + i, n - i);
}

// Prefetches the face records the shading will gather (none for a packet
// wholly on a support plane).
void PrefetchFaceRecords8(const RTCRayHit8& rh, const InstanceInfo* table) {
  const unsigned hit = HitBits8(rh);
  if (!hit) return;
  const unsigned g = rh.hit.instID[0][__builtin_ctz(hit)];
  const bool one_instance = (Bits8(_mm256_cmpeq_epi32(LoadInt8(rh.hit.instID[0]),
                                                      _mm256_set1_epi32(static_cast<int>(g)))) &
                             hit) == hit;
  if (one_instance) {
    if (table[g].flat) return;
    const float* rec = table[g].mesh->face_records;
    for (unsigned b = hit; b; b &= b - 1) {
      const int i = __builtin_ctz(b);
      _mm_prefetch(
          reinterpret_cast<const char*>(rec + MeshRecord::kRecord * size_t{rh.hit.primID[i]}),
          _MM_HINT_T0);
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

// One traced packet of a batch.
struct alignas(32) Slot8 {
  RTCRayHit8 rh;
  int valid[8];
  int px, py;
  unsigned in_tile;
};

// TraceTiles (packet_tracing.h) for 8-wide packets over every pixel of the
// tiles from tnear 0, in batches of kTraceBatch8: the packets of a batch are
// traced one after another and only then handed to on_packet (in trace
// order), so that Embree's masked hit stores have drained when they are
// read (see TraceTiles16). With `prefetch`, each packet's face records are
// prefetched while the rest of the batch is traced.
template <typename OnPacket>
void TraceTiles8(RTCScene scene, const RayGen& gen, const TileGrid& grid, int begin, int end,
                 OnPacket&& on_packet, const InstanceInfo* prefetch) {
  const std::unique_ptr<Slot8[]> slots(new Slot8[kTraceBatch8]);
  RTCIntersectContext context = CoherentContext8();
  for (int j = 0; j < kTraceBatch8; ++j) InitFixedRayFields<8>(&slots[j].rh, 0xFFFFFFFFu);
  int queued = 0;
  auto flush = [&] {
    if (prefetch && queued >= 1) PrefetchFaceRecords8(slots[queued - 1].rh, prefetch);
    for (int j = 0; j < queued; ++j) on_packet(slots[j]);
    queued = 0;
  };
  for (int t = begin; t < end; ++t) {
    int tx0, ty0, tx1, ty1;
    grid.Tile(t, &tx0, &ty0, &tx1, &ty1);
    for (int py = ty0; py < ty1; py += 2) {
      const float dy0 = gen.Dy(py), dy1 = gen.Dy(py + 1);
      for (int px = tx0; px < tx1; px += 4) {
        Slot8& slot = slots[queued++];
        slot.px = px;
        slot.py = py;
        slot.in_tile = InTileBits8(px, py, tx1, ty1);
        SetupRays8(&slot.rh, slot.valid, slot.in_tile,
                   _mm_setr_ps(gen.Dx(px), gen.Dx(px + 1), gen.Dx(px + 2), gen.Dx(px + 3)), dy0,
                   dy1);
        rtcIntersect8(slot.valid, scene, &context, &slot.rh);
        if (prefetch && queued >= 2) PrefetchFaceRecords8(slots[queued - 2].rh, prefetch);
        if (queued == kTraceBatch8) flush();
      }
    }
  }
  flush();
}

}  // namespace

// The full pass (RenderTiles16's staging band on 2-pixel-high packet rows).
void RenderTiles8(RTCScene scene, const RayGen& gen, const TileGrid& grid, int begin, int end,
                  const PacketTargets& frame, const InstanceInfo* table, VisibleStats* local,
                  const size_t* part_offset) {
  const int tw = grid.tw();
  const int packets = (tw + 3) / 4;
  const int batch = std::min(packets, kTraceBatch8);
  // Left uninitialised: every field and band pixel that is read is written first.
  const std::unique_ptr<Slot8[]> slots(new Slot8[batch]);
  RTCIntersectContext context = CoherentContext8();
  for (int j = 0; j < batch; ++j) InitFixedRayFields<8>(&slots[j].rh, 0xFFFFFFFFu);
  StagingBand band(frame, tw, packets, 2);
  for (int t = begin; t < end; ++t) {
    int tx0, ty0, tx1, ty1;
    grid.Tile(t, &tx0, &ty0, &tx1, &ty1);
    for (int py = ty0; py < ty1; py += 2) {
      const int rows = std::min(ty1 - py, 2);
      const PacketTargets& st = band.Targets(tx0, py);
      const float dy0 = gen.Dy(py), dy1 = gen.Dy(py + 1);
      for (int cx = tx0; cx < tx1; cx += 4 * batch) {
        const int cx1 = std::min(tx1, cx + 4 * batch);
        int queued = 0;
        for (int px = cx; px < cx1; px += 4) {
          Slot8& slot = slots[queued++];
          slot.px = px;
          slot.in_tile = InTileBits8(px, py, tx1, ty1);
          SetupRays8(&slot.rh, slot.valid, slot.in_tile,
                     _mm_setr_ps(gen.Dx(px), gen.Dx(px + 1), gen.Dx(px + 2), gen.Dx(px + 3)), dy0,
                     dy1);
          rtcIntersect8(slot.valid, scene, &context, &slot.rh);
          if (queued >= 2) PrefetchFaceRecords8(slots[queued - 2].rh, table);
        }
        if (queued >= 1) PrefetchFaceRecords8(slots[queued - 1].rh, table);
        for (int j = 0; j < queued; ++j) {
          ShadePacket8(st, slots[j].px, py, slots[j].in_tile, slots[j].rh, table, local,
                       part_offset);
        }
        // Copy out the whole lines the batch completed, while still in L1.
        band.CopyOut(rows, cx1, tx1, CopyStreaming8);
      }
    }
  }
  _mm_sfence();  // streaming stores are weakly ordered: publish them before the task ends
}

void TraceDepth8(RTCScene scene, const RayGen& gen, const TileGrid& grid, int begin, int end,
                 const InstanceInfo* table, float* depth, int width) {
  TraceTiles8(
      scene, gen, grid, begin, end,
      [&](const Slot8& slot) {
        const __m256 z = Depth8(slot.in_tile & HitBits8(slot.rh), slot.rh, table);
        const size_t p0 = static_cast<size_t>(slot.py) * width + slot.px;
        if (slot.in_tile == 0xFF) {
          _mm_storeu_ps(depth + p0, Row0(z));
          _mm_storeu_ps(depth + p0 + width, Row1(z));
          return;
        }
        alignas(32) float za[8];
        _mm256_store_ps(za, z);
        for (int i = 0; i < 8; ++i) {
          if ((slot.in_tile >> i) & 1)
            depth[p0 + static_cast<size_t>(i / 4) * width + i % 4] = za[i];
        }
      },
      table);
}

int64_t TraceBare8(RTCScene scene, const RayGen& gen, const TileGrid& grid, int begin, int end) {
  int64_t hits = 0;
  TraceTiles8(
      scene, gen, grid, begin, end,
      [&hits](const Slot8& slot) { hits += __builtin_popcount(slot.in_tile & HitBits8(slot.rh)); },
      nullptr);
  return hits;
}

}  // namespace rbpsim::renderer
