#include "shapes/generate.h"

#include <cmath>

#include "core/error.h"
#include "shapes/generators_internal.h"
#include "shapes/mesh_topology.h"
#include "shapes/param_space.h"

namespace rbpsim::shapes {
namespace {

internal::BuiltMesh Build(Category c, const std::vector<double>& p, double res,
                          internal::BuildArticulation* art) {
  switch (c) {
    case Category::kBottle:
      return internal::BuildBottle(ReadBottleParams(p), res);
    case Category::kBowl:
      return internal::BuildBowl(ReadBowlParams(p), res);
    case Category::kCamera:
      return internal::BuildCamera(ReadCameraParams(p), res);
    case Category::kCan:
      return internal::BuildCan(ReadCanParams(p), res);
    case Category::kLaptop:
      return internal::BuildLaptop(ReadLaptopParams(p), res, art);
    case Category::kMug:
      return internal::BuildMug(ReadMugParams(p), res);
  }
  RBPSIM_CHECK(false);
}

}  // namespace

void GeneratorOptions::Check() const {
  if (target_triangles < 500 || target_triangles > 2000000) {
    ThrowInputError("target triangle count {} outside [500, 2000000]", target_triangles);
  }
  if (!(scale_jitter >= 0 && scale_jitter < 1)) {
    ThrowInputError("scale jitter {} outside [0, 1)", scale_jitter);
  }
}

ShapeInstance GenerateFromParams(Category category, Family family,
                                 const std::vector<double>& params, double scale,
                                 const GeneratorOptions& options) {
  options.Check();
  CheckParams(category, params);
  if (!(scale > 0) || !std::isfinite(scale)) ThrowInputError("metric scale {} must be > 0", scale);
  // Counts grow about quadratically with the resolution factor: probe at 1.
  internal::BuildArticulation art;
  const size_t probe = Build(category, params, 1.0, &art).faces.size();
  const double res = std::sqrt(options.target_triangles / static_cast<double>(probe));
  internal::BuiltMesh built = Build(category, params, res, &art);

  // Normalize in double, convert once.
  Vec3d lo = Vec3d::Constant(INFINITY), hi = -lo;
  for (const Vec3d& v : built.vertices) {
    lo = lo.cwiseMin(v);
    hi = hi.cwiseMax(v);
  }
  const Vec3d centre = 0.5 * (lo + hi);
  const double diag = (hi - lo).norm();
  auto nocs = [&](const Vec3d& v) { return Vec3d((v - centre) / diag); };

  ShapeInstance inst;
  inst.category = category;
  inst.family = family;
  inst.params = params;
  inst.mesh.vertices.reserve(built.vertices.size());
  for (const Vec3d& v : built.vertices) inst.mesh.vertices.push_back(nocs(v).cast<float>());
  inst.mesh.faces = std::move(built.faces);
  inst.face_part = std::move(built.face_part);
  Vec3d flo, fhi;
  BoundsD(inst.mesh.vertices, &flo, &fhi);
  inst.size = (fhi - flo) * scale;
  inst.scale = scale;
  if (category == Category::kLaptop) {
    Articulation& a = inst.articulation;
    a.valid = true;
    a.hinge = nocs(art.hinge);
    a.opening_angle = art.opening_angle;
    a.base_lo = nocs(art.base_lo);
    a.base_hi = nocs(art.base_hi);
    for (int i = 0; i < 8; ++i) a.lid_corners[i] = nocs(art.lid_corners[i]);
  }
  return inst;
}

ShapeInstance Generate(Category category, Family family, Rng& rng,
                       const GeneratorOptions& options) {
  options.Check();
  std::vector<double> params = SampleParams(category, family, rng);
  const double scale = MeanSizeReal(category).norm() *
                       rng.Uniform(1.0 - options.scale_jitter, 1.0 + options.scale_jitter);
  return GenerateFromParams(category, family, params, scale, options);
}

}  // namespace rbpsim::shapes
