// Closed-form checks of what a pixel sees: depth of a plane and of a sphere,
// the sphere's silhouette area, normals and incidence, and NOCS coordinates
// against the back-projected depth.

#include <gtest/gtest.h>

#include <cmath>

#include "renderer/primitive_meshes.h"
#include "renderer/raycaster.h"

namespace rbpsim::renderer {
namespace {

constexpr double kPi = 3.14159265358979323846;

Vec3d Ray(const Camera& c, int u, int v) { return {(u - c.cx) / c.fx, (v - c.cy) / c.fy, 1.0}; }

// Depth z = t (the ray direction has z = 1) of the first hit of a ray from the
// origin with the sphere (centre, radius); NaN on a miss.
double SphereDepth(const Vec3d& d, const Vec3d& centre, double radius) {
  const double b = d.dot(centre);
  const double disc = b * b - d.squaredNorm() * (centre.squaredNorm() - radius * radius);
  if (disc < 0) return std::nan("");
  return (b - std::sqrt(disc)) / d.squaredNorm();
}

TEST(Depth, TiltedPlaneMatchesAnalyticDepthNormalAndIncidence) {
  Raycaster raycaster;
  const Camera camera = Camera::Real275();
  RenderScene scene;
  Pose camera_from_plane;
  camera_from_plane.R = AxisAngle(Vec3d(1, 0.3, 0).normalized(), 0.6);
  camera_from_plane.t = Vec3d(0.02, -0.01, 0.8);
  scene.supports.push_back(SupportPrimitive::Plane(camera_from_plane, 0.6, 0.5));
  const Frame frame = raycaster.Render(scene, camera);
  const Vec3d n = camera_from_plane.R.col(1);  // the quad's normal is local y
  const double c = n.dot(camera_from_plane.t);
  int hits = 0;
  for (int v = 0; v < camera.height; ++v) {
    for (int u = 0; u < camera.width; ++u) {
      const float z = frame.depth.at(u, v);
      if (z == 0.0f) continue;
      ++hits;
      const Vec3d d = Ray(camera, u, v);
      ASSERT_NEAR(z, c / n.dot(d), 1e-5) << u << "," << v;
      const Vec3d normal(frame.normals.at(u, v, 0), frame.normals.at(u, v, 1),
                         frame.normals.at(u, v, 2));
      ASSERT_NEAR(std::abs(normal.dot(n)), 1.0, 1e-5);
      ASSERT_LT(normal.dot(d), 0.0) << "normal must face the camera";
      ASSERT_NEAR(frame.incidence.at(u, v), std::acos(std::abs(n.dot(d)) / d.norm()), 1e-4);
      // Support geometry is not an object.
      ASSERT_EQ(frame.instance_ids.at(u, v), 0);
      ASSERT_EQ(frame.nocs.at(u, v, 0), 0.0f);
    }
  }
  EXPECT_GT(hits, 50000);
  EXPECT_TRUE(frame.objects.empty());
}

TEST(Depth, SphereDepthAndSilhouetteMatchClosedForm) {
  Raycaster raycaster;
  const double radius = 0.05;
  // 512 x 256 bands: the facets lie within 4e-6 m of the sphere.
  const MeshId sphere = raycaster.AddMesh(MakeUvSphere(radius, 512, 256));
  const Camera camera = Camera::Camera25();
  const Vec3d centre(0.0, 0.0, 0.5);
  RenderScene scene;
  ObjectInstance object;
  object.mesh = sphere;
  object.camera_from_object.t = centre;
  scene.objects.push_back(object);
  const Frame frame = raycaster.Render(scene, camera);

  // Facets sit between the sphere and a sphere of radius r cos(theta), theta
  // = angular circumradius of a facet (<= one band step).
  const double inner = radius * std::cos(2 * kPi / 512);
  int hits = 0, central = 0;
  for (int v = 0; v < camera.height; ++v) {
    for (int u = 0; u < camera.width; ++u) {
      const float z = frame.depth.at(u, v);
      if (z == 0.0f) continue;
      ++hits;
      const Vec3d d = Ray(camera, u, v);
      const double outer_z = SphereDepth(d, centre, radius);
      ASSERT_FALSE(std::isnan(outer_z)) << "hit outside the sphere at " << u << "," << v;
      ASSERT_GE(z, outer_z - 1e-6);
      const double inner_z = SphereDepth(d, centre, inner);
      if (!std::isnan(inner_z)) {
        ASSERT_LE(z, inner_z + 1e-6);
      }
      if (frame.incidence.at(u, v) < kPi / 3) {  // away from the grazing rim
        ++central;
        ASSERT_NEAR(z, outer_z, 1e-5) << u << "," << v;
      }
    }
  }
  // Silhouette of a sphere seen from distance D: a circle of angular radius
  // asin(r / D); on axis its image radius is f tan(asin(r / D)).
  const double image_radius =
      camera.fx * radius / std::sqrt(centre.squaredNorm() - radius * radius);
  const double area = kPi * image_radius * image_radius;
  EXPECT_NEAR(hits, area, 0.01 * area);
  EXPECT_GT(central, hits / 2);
  ASSERT_EQ(frame.objects.size(), 1u);
  EXPECT_EQ(frame.objects[0].px_count_visib, hits);
  EXPECT_EQ(frame.objects[0].px_count_all, hits);
  EXPECT_DOUBLE_EQ(frame.objects[0].visib_fract, 1.0);
}

TEST(Depth, BackProjectedDepthThroughInversePoseEqualsNocs) {
  Raycaster raycaster;
  TriangleMesh mesh = MakeBumpySphere(1.0, 0.1, 5, 96, 48);
  for (Vec3f& p : mesh.vertices) p.y() *= 1.6f;  // not a sphere: NOCS must follow the shape
  NormalizeToNocsFrame(&mesh);
  const MeshId id = raycaster.AddMesh(mesh);
  const Camera camera = Camera::Real275();
  RenderScene scene;
  ObjectInstance object;
  object.mesh = id;
  object.scale = 0.21;
  object.camera_from_object =
      Pose::FromRt(AxisAngle(Vec3d(0.2, 1.0, -0.4).normalized(), 1.1), Vec3d(-0.04, 0.03, 0.62));
  scene.objects.push_back(object);
  scene.supports.push_back(SupportPrimitive::Background(1.5, 0.6, 0.45));
  const Frame frame = raycaster.Render(scene, camera);
  const Pose object_from_camera = object.camera_from_object.Inverse();
  int checked = 0;
  double max_err = 0.0;
  for (int v = 0; v < camera.height; ++v) {
    for (int u = 0; u < camera.width; ++u) {
      if (frame.instance_ids.at(u, v) != 1) {
        ASSERT_EQ(frame.nocs.at(u, v, 0), 0.0f);
        continue;
      }
      const Vec3d p_in_camera = camera.Backproject(u, v, frame.depth.at(u, v));
      const Vec3d nocs = object_from_camera * p_in_camera / object.scale + Vec3d::Constant(0.5);
      for (int k = 0; k < 3; ++k) {
        ASSERT_GE(frame.nocs.at(u, v, k), 0.0f);
        ASSERT_LE(frame.nocs.at(u, v, k), 1.0f);
        max_err = std::max(max_err, std::abs(nocs[k] - frame.nocs.at(u, v, k)));
      }
      ++checked;
    }
  }
  EXPECT_GT(checked, 5000);
  EXPECT_LT(max_err, 1e-4);
}

TEST(Depth, BoxOccluderFrontFaceDepth) {
  Raycaster raycaster;
  const Camera camera = Camera::Camera25();
  RenderScene scene;
  Pose camera_from_box;
  camera_from_box.t = Vec3d(0.0, 0.0, 0.7);
  scene.supports.push_back(SupportPrimitive::Box(camera_from_box, Vec3d(0.2, 0.1, 0.1)));
  const Frame frame = raycaster.Render(scene, camera);
  // Front face at z = 0.65 spans x in [-0.1, 0.1], y in [-0.05, 0.05].
  int hits = 0;
  for (int v = 0; v < camera.height; ++v) {
    for (int u = 0; u < camera.width; ++u) {
      if (frame.depth.at(u, v) == 0.0f) continue;
      ++hits;
      ASSERT_NEAR(frame.depth.at(u, v), 0.65, 1e-5);
    }
  }
  const double area = (camera.fx * 0.2 / 0.65) * (camera.fy * 0.1 / 0.65);
  EXPECT_NEAR(hits, area, 0.01 * area);
}

TEST(Depth, CylinderOccluderDepthAndSilhouette) {
  Raycaster raycaster;
  const Camera camera = Camera::Camera25();
  RenderScene scene;
  Pose camera_from_cylinder;
  camera_from_cylinder.t = Vec3d(0.0, 0.0, 1.0);
  const double radius = 0.05, height = 0.2;
  scene.supports.push_back(SupportPrimitive::Cylinder(camera_from_cylinder, radius, height));
  const Frame frame = raycaster.Render(scene, camera);
  // The front generator line (x = 0, z = 1 - r) is an edge of the 64-gon.
  int hits = 0;
  for (float z : frame.depth.data) hits += z > 0.0f;
  const int u = 319, v = 239;  // pixel centres 0.5 px off the axis
  const double x = (u - camera.cx) / camera.fx;
  EXPECT_NEAR(frame.depth.at(u, v), 1.0 - radius + 1e-4, 2e-4) << x;
  // Seen from 1 m the silhouette is about 2 r wide (tangent rays) and h tall
  // at the front, a bit taller at the far rim of the top and bottom caps.
  const double width = 2.0 * camera.fx * radius / std::sqrt(1.0 - radius * radius);
  const double tall = camera.fy * height / (1.0 - radius);
  EXPECT_GT(hits, 0.98 * width * tall);
  EXPECT_LT(hits, 1.02 * width * camera.fy * height / (1.0 - 2 * radius));
  EXPECT_TRUE(frame.objects.empty());
}

}  // namespace
}  // namespace rbpsim::renderer
