#pragma once
// Internal to rbpsim_renderer: how a pixel's depth and NOCS value follow from
// its hit. Comments and constants only: the portable code (RefineHit,
// portable_shading.cc) and the AVX-512 kernels (avx512_full_pass.cc) each
// implement the formula below, with the same IEEE double operations in the
// same order (no FMA: -ffp-contract=off, and neither uses std::fma), so
// they give the same bits; Avx512PathEqualsPortablePath and
// cross_path_test check it.
//
// Why not Embree's t, u, v: Embree's kernels for other ISAs (SSE4.2, AVX2,
// AVX-512) round the instance transform and the triangle test differently.
// Measured on the 48 frames of scenes/ci.yaml (14.7M pixels; AMD EPYC with
// AVX-512, tests/renderer/cross_path_test.cc), with Embree's t, u, v:
// Embree capped at AVX2 changed the depth of 3.03M pixels and the NOCS of
// 19k (and 63 sensor-depth pixels), capped at SSE4.2 6.36M and 2.74M; 8-,
// 4-wide packets and single rays changed up to 19 depth and 377 NOCS
// pixels. With this formula: 0 on all of these but SSE4.2 (README of the
// renderer has the table). Only which triangle was hit is taken from
// Embree (instance id + prim id); the rest is computed here from that
// triangle and the ray, in double:
//
//   ray       d = (dx, dy, 1), the RayGen floats (dz = 1: t is the depth z)
//   instance  M = linear^-1 and o = -M * translation, in double from the
//             float transform Embree was given (InstanceInfo::mesh_from_camera,
//             camera_in_mesh; cofactors, SetHitTerms in raycaster.cc)
//   face      n = its unit normal (floats, MeshRecord::face_normals) and
//             k = n . a in double (record float 14, PlaneOffset)
//   the face's plane in camera coordinates (CameraPlane; once per frame
//   for a one_plane mesh such as the table quad, per pixel otherwise),
//   each line left to right:
//     w_j   = (M_0j * n_0 + M_1j * n_1) + M_2j * n_2       j = 0, 1, 2
//     c     = k - ((n_0 * o_0 + n_1 * o_1) + n_2 * o_2)
//   per pixel:
//     t     = c / ((w_0 * dx + w_1 * dy) + w_2)             the ray meets the plane
//     t     = tfar where not (t > 0 and |t - tfar| <= kRefineTolerance * tfar)
//     depth = float(t)
//     dm_r  = (M_r0 * dx + M_r1 * dy) + M_r2                 the ray in mesh units
//     NOCS_r = float((o_r + t * dm_r) + 0.5)                 the hit point + 0.5
//
// The plane is the hit triangle's, so the point is on the triangle (to
// double rounding), and at a shared edge both triangles' planes contain the
// edge. The fallback to tfar covers a ray in the triangle's plane (the
// plane gives no usable t); it takes Embree's value, which may differ
// between ISAs.
//
// Tie rule at shared edges and vertices (ResolveTie, portable_shading.cc,
// called by every path): where the hit point p (from Embree's face) lies
// within the tie distance (kTieRelative below) of an edge or vertex, the
// candidates are the faces reached from Embree's face through the edges
// and vertices within that distance of p; the face is the candidate whose
// plane t (the formula above) is smallest, the lowest face id among equal
// t. Lanes are picked for it by a conservative pre-test on Embree's
// barycentrics (MayTie), so only ~1 in 1000 hits runs it. Not covered:
// coincident faces that share no edge (z-fighting: the camera generator's
// grip and body +z faces), and hit-versus-miss at silhouettes, where
// Embree's SSE4.2 kernels (a BVH4 with other leaves) decided a few pixels
// differently from its AVX2 and AVX-512 ones.

namespace rbpsim::renderer {

// Beyond this relative distance from Embree's tfar the plane's t is not
// used (a ray grazing the triangle's plane).
constexpr double kRefineTolerance = 0.01;

// The tie rule's distance: hit points within kTieRelative * (|o| + mesh
// diagonal) mesh units of an edge or vertex are resolved (o = the camera
// centre in mesh units; Embree's float ray in mesh units is uncertain by
// a few 6e-8 of that, so this is ~10x the width of the band where its
// decisions can differ). At 1 m from a 0.1 m object: 2e-6 m, 1/850 of a
// REAL275 pixel.
constexpr double kTieRelative = 2e-6;
// The pre-test on Embree's barycentrics (its distance to the nearest edge,
// barycentric times height, <= margin * the tie distance) keeps a margin
// over their float rounding; only the lanes it passes are resolved.
constexpr double kTiePreTestMargin = 2.0;

}  // namespace rbpsim::renderer
