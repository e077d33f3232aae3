#pragma once
// Procedural meshes with closed-form geometry: the support primitives of the
// renderer (unit quad, box, cylinder) and shapes for tests and benchmarks
// (spheres, bumpy spheres, discs). Counter-clockwise faces seen from outside.

#include "core/mesh.h"

namespace rbpsim::renderer {

/// Unit square |x|, |z| <= 0.5 in the plane y = 0 (2 triangles, normal -y).
TriangleMesh MakeUnitQuadXZ();
/// Unit cube |x|, |y|, |z| <= 0.5 (12 triangles).
TriangleMesh MakeUnitBox();
/// Cylinder of radius 0.5 about y, |y| <= 0.5, with caps: `segments` around
/// (>= 3), `rings` bands along the axis (>= 1). 2*segments*(rings+1) triangles.
TriangleMesh MakeUnitCylinder(int segments, int rings = 1);
/// Latitude-longitude sphere: n_azimuth (>= 3) x n_polar (>= 2) bands,
/// vertices on the sphere of `radius` (the mesh lies inside it).
TriangleMesh MakeUvSphere(double radius, int n_azimuth, int n_polar);
/// A sphere whose radius is modulated by
/// radius * (1 + amplitude * sin(k*azimuth) * sin(k*polar)): ~2 * n_azimuth * n_polar triangles.
TriangleMesh MakeBumpySphere(double radius, double amplitude, int k, int n_azimuth, int n_polar);
/// Disc of `radius` in the plane z = 0, centred at the origin (triangle fan of
/// `segments` triangles, vertices on the circle), facing -z.
TriangleMesh MakeDisc(double radius, int segments);

/// Moves and scales a mesh into the NOCS frame: tight bbox centred at the
/// origin, bbox diagonal 1. \return the diagonal before scaling (its metric
/// size factor). Throws InputError for an empty or flat-to-a-point mesh.
double NormalizeToNocsFrame(TriangleMesh* mesh);

}  // namespace rbpsim::renderer
