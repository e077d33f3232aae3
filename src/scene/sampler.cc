#include "scene/sampler.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"
#include "core/rng.h"
#include "shapes/generate.h"
#include "shapes/mesh_import.h"
#include "shapes/param_space.h"

namespace rbpsim::scene {
namespace {

constexpr double kDeg = M_PI / 180.0;

double Uniform(Rng& rng, const Range& r) { return r.lo == r.hi ? r.lo : rng.Uniform(r.lo, r.hi); }

shapes::DeformMode ToShapes(DeformMode mode) {
  switch (mode) {
    case DeformMode::kLinear:
      return shapes::DeformMode::kLinear;
    case DeformMode::kNonLinear:
      return shapes::DeformMode::kNonLinear;
    default:
      return shapes::DeformMode::kNone;
  }
}

// One object's shape: generated from its family, deformed as the cell says,
// and (laptops, when the cell fixes it) with the lid at a sampled opening angle.
shapes::ShapeInstance MakeShape(const Suite& suite, const CellSpec& cell, Category category,
                                Rng& rng, const shapes::ShapeInstance* imported) {
  shapes::ShapeInstance shape;
  if (imported) {
    shape = *imported;
    shape.scale = MeanSizeReal(category).norm() * rng.Uniform(0.85, 1.15);
    Vec3f lo, hi;
    shape.mesh.Bounds(&lo, &hi);
    shape.size = (hi - lo).cast<double>() * shape.scale;
  } else {
    shapes::GeneratorOptions generator;
    generator.target_triangles = suite.objects.triangles;
    const shapes::Family family = shapes::ParseFamily(cell.family);
    shape = shapes::Generate(category, family, rng, generator);
  }
  const DeformationSpec& d = cell.deformation;
  const shapes::DeformMode mode = d.strength > 0 ? ToShapes(d.mode) : shapes::DeformMode::kNone;
  return DeformLikeCell(std::move(shape), category, mode, DeformationOptionsFor(d.strength),
                        d.has_lid_angle ? &d.lid_angle_deg : nullptr, rng);
}

}  // namespace

shapes::ShapeInstance DeformLikeCell(shapes::ShapeInstance shape, Category category,
                                     shapes::DeformMode mode,
                                     const shapes::DeformationOptions& options,
                                     const Range* lid_angle_deg, Rng& rng) {
  // A2 needs the laptop's articulation, which imported meshes do not have.
  const bool can_deform = category != Category::kLaptop || shape.articulation.valid;
  if (mode != shapes::DeformMode::kNone && can_deform) {
    const shapes::DeformationRecord record =
        shapes::SampleDeformation(category, mode, options, rng);
    shape = shapes::Deform(shape, record, options);
  }
  if (category == Category::kLaptop && lid_angle_deg && shape.articulation.valid) {
    // A2 as the articulation: rotate the lid to the sampled opening angle.
    shapes::DeformationOptions lid = options;
    lid.min_opening_deg = 0.5;
    lid.max_opening_deg = 179.5;
    lid.lid_delta_max_deg = 180;
    const double target = Uniform(rng, *lid_angle_deg) * kDeg;
    shapes::DeformationRecord record;
    record.kind = shapes::DeformKind::kLidRotation;
    record.lid_angle = target - shape.articulation.opening_angle;
    if (std::fabs(record.lid_angle) > 1e-9) shape = shapes::Deform(shape, record, lid);
  }
  return shape;
}

shapes::DeformationOptions DeformationOptionsFor(double strength) {
  shapes::DeformationOptions o;
  const double s = strength;
  // Deviations from 1 scale with strength; floors keep every factor positive
  // and A1 monotone (3 gamma_max > 2 gamma_min holds since gamma_max >= 1 >= gamma_min).
  o.gamma_max_lo = 1.0;
  o.gamma_max_hi = 1.0 + 0.3 * s;
  o.gamma_min_lo = std::max(0.25, 1.0 - 0.3 * s);
  o.gamma_min_hi = 1.0;
  o.gamma_lo = std::max(0.25, 1.0 - 0.2 * s);
  o.gamma_hi = 1.0 + 0.2 * s;
  o.linear_lo = std::max(0.25, 1.0 - 0.2 * s);
  o.linear_hi = 1.0 + 0.2 * s;
  o.lid_delta_max_deg = std::min(150.0, 20.0 * s);
  return o;
}

Pose LookAt(const Vec3d& eye, const Vec3d& target, double roll) {
  const Vec3d up = Vec3d::UnitY();
  const Vec3d z = (target - eye).normalized();
  Vec3d x = z.cross(up);
  if (x.norm() < 1e-9) x = Vec3d::UnitX();  // looking straight down
  x.normalize();
  const Vec3d y = z.cross(x);
  Mat3d R;
  R.col(0) = x;
  R.col(1) = y;
  R.col(2) = z;
  R = R * AxisAngle(Vec3d::UnitZ(), roll);
  return Pose::FromRt(R, eye);
}

std::vector<shapes::ShapeInstance> ImportMeshes(const Suite& suite) {
  std::vector<shapes::ShapeInstance> out;
  for (const MeshSource& source : suite.objects.meshes) {
    try {
      out.push_back(shapes::InstanceFromImport(shapes::ImportMesh(source.path), source.category));
    } catch (const InputError& e) {
      ThrowInputError("{}: objects.meshes: {}", suite.path, e.what());
    }
  }
  return out;
}

SampledScene SampleScene(const Suite& suite, int frame,
                         const std::vector<shapes::ShapeInstance>* imported) {
  if (imported) RBPSIM_CHECK_EQ(imported->size(), suite.objects.meshes.size());
  RBPSIM_CHECK_GE(frame, 0);
  RBPSIM_CHECK_LT(frame, suite.NumFrames());
  SampledScene scene;
  scene.frame = frame;
  scene.cell = suite.CellOfFrame(frame);
  const uint64_t k = static_cast<uint64_t>(frame);
  Rng layout = Rng::Derive(suite.seed, {k, kLayoutStream});

  const int count =
      static_cast<int>(layout.UniformInt(suite.objects.count.lo, suite.objects.count.hi));
  const auto& categories = suite.objects.categories;
  const TableSpec& table = suite.table;
  for (int i = 0; i < count; ++i) {
    const shapes::ShapeInstance* source = nullptr;
    Category category;
    if (imported && !imported->empty()) {
      source = &(*imported)[layout.UniformInt(0, static_cast<int64_t>(imported->size()) - 1)];
      category = source->category;
    } else {
      category = categories[layout.UniformInt(0, static_cast<int64_t>(categories.size()) - 1)];
    }
    Rng shape_rng = Rng::Derive(suite.seed, {k, kShapeStream, static_cast<uint64_t>(i)});
    SceneObject object;
    object.shape = MakeShape(suite, scene.cell, category, shape_rng, source);
    const Vec3d& size = object.shape.size;
    object.footprint_radius_m = 0.5 * std::hypot(size.x(), size.z());
    // Rejection sampling in the spread disc; the disc widens slowly when the
    // table is crowded, and an object that still does not fit is left out.
    bool placed = false;
    double radius = table.spread_m;
    for (int attempt = 0; attempt < 200 && !placed; ++attempt) {
      if (attempt > 0 && attempt % 25 == 0) radius *= 1.15;
      const double r = radius * std::sqrt(layout.Uniform()), phi = layout.Uniform(0, 2 * M_PI);
      const Vec3d centre(r * std::cos(phi), 0.5 * size.y(), r * std::sin(phi));
      if (std::fabs(centre.x()) + object.footprint_radius_m > 0.5 * table.size_x_m ||
          std::fabs(centre.z()) + object.footprint_radius_m > 0.5 * table.size_z_m)
        continue;
      bool clear = true;
      for (const SceneObject& other : scene.objects) {
        const Vec3d d = centre - other.world_from_object.t;
        clear &= std::hypot(d.x(), d.z()) >=
                 object.footprint_radius_m + other.footprint_radius_m + table.min_gap_m;
      }
      if (!clear) continue;
      object.world_from_object =
          Pose::FromRt(AxisAngle(Vec3d::UnitY(), layout.Uniform(0, 2 * M_PI)), centre);
      placed = true;
    }
    if (!placed) continue;
    object.instance_id = static_cast<int>(scene.objects.size()) + 1;
    scene.objects.push_back(std::move(object));
  }

  const CameraPoseSpec& cp = suite.camera_pose;
  const double distance = Uniform(layout, cp.distance_m);
  const double elevation = Uniform(layout, cp.elevation_deg) * kDeg;
  const double azimuth = Uniform(layout, cp.azimuth_deg) * kDeg;
  const double roll = Uniform(layout, cp.roll_deg) * kDeg;
  const double jr = cp.look_at_jitter_m * std::sqrt(layout.Uniform());
  const double jphi = layout.Uniform(0, 2 * M_PI);
  const Vec3d target(jr * std::cos(jphi), 0.03, jr * std::sin(jphi));  // a little above the table
  const Vec3d eye =
      target + distance * Vec3d(std::cos(elevation) * std::sin(azimuth), std::sin(elevation),
                                std::cos(elevation) * std::cos(azimuth));
  scene.camera_from_world = LookAt(eye, target, roll).Inverse();
  return scene;
}

}  // namespace rbpsim::scene
