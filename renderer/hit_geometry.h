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
// Measured on 4 frames of scenes/ci.yaml (AMD EPYC, AVX-512), Embree capped
// at AVX2 changed the depth of 239k of 1.23M pixels and the NOCS of 2k,
// capped at SSE4.2 545k and 271k; the packet width (16, 8, 4, single rays)
// on one ISA changed nothing. Only which triangle was hit is taken from
// Embree (instance id + prim id); the rest is computed here from that
// triangle and the ray, in double:
//
//   ray       d = (dx, dy, 1), the RayGen floats (dz = 1: t is the depth z)
//   instance  M = linear^-1 and o = -M * translation, in double from the
//             float transform Embree was given (InstanceInfo::mesh_from_camera,
//             camera_in_mesh; cofactors, SetHitTerms in raycaster.cc)
//   face      n = its unit normal (floats, MeshRecord::face_normals) and
//             k = n . a in double (record float 14, PlaneOffset)
//   per pixel, each line left to right:
//     dm_r  = (M_r0 * dx + M_r1 * dy) + M_r2            r = 0, 1, 2
//     nd    = (n_0 * dm_0 + n_1 * dm_1) + n_2 * dm_2
//     no    = (n_0 * o_0 + n_1 * o_1) + n_2 * o_2
//     t     = (k - no) / nd                              the ray meets the plane
//     t     = tfar where not (t > 0 and |t - tfar| <= kRefineTolerance * tfar)
//     depth = float(t)
//     NOCS_r = float((o_r + t * dm_r) + 0.5)             the hit point, mesh units
//
// The plane is the hit triangle's, so the point is on the triangle (to
// double rounding of the plane's normal, ~1e-16 relative), and at a shared
// edge both triangles' planes contain the edge: depth and NOCS there are the
// same whichever of the two Embree reports, up to the last float bit. The
// fallback to tfar covers a ray in the triangle's plane (nd ~ 0), where the
// plane gives no usable t; it takes Embree's value, which then may differ
// between ISAs (none of the CI suite's pixels needed it).
//
// Tie rule at shared edges and vertices: the triangle Embree reports. On
// one Embree ISA it did not change with the packet width on the CI suite
// (cross_path_test); between ISAs the robust (watertight) test decided 2 of
// 1.23M pixels differently (SSE4.2 vs AVX-512, normals only: the same
// instance, depth and NOCS to the last bit after this formula).

namespace rbpsim::renderer {

// Beyond this relative distance from Embree's tfar the plane's t is not
// used (a ray grazing the triangle's plane).
constexpr double kRefineTolerance = 0.01;

}  // namespace rbpsim::renderer
