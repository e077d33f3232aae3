// Contact sheet of generated instances for eyeballing the generators (not a
// test): rows = categories, columns = instances (train then held-out), flat
// shaded, orthographic, painter's algorithm. Usage:
//   shapes_preview_tool out.png [deform: none|linear|nonlinear] [seed]
#include <algorithm>
#include <cstdio>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <string>

#include "shapes/deform.h"
#include "shapes/generate.h"

using namespace rbpsim;
using namespace rbpsim::shapes;

namespace {

void Draw(const ShapeInstance& inst, cv::Mat& canvas, int x0, int y0, int cell) {
  const double az = 35 * M_PI / 180, el = 20 * M_PI / 180;
  const Eigen::Matrix3d view =
      (Eigen::AngleAxisd(el, Vec3d::UnitX()) * Eigen::AngleAxisd(-az, Vec3d::UnitY()))
          .toRotationMatrix();
  std::vector<Vec3d> p;
  for (const Vec3f& v : inst.mesh.vertices) p.push_back(view * v.cast<double>());
  std::vector<int> order(inst.mesh.NumFaces());
  for (size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int>(i);
  auto depth = [&](int i) {
    const Vec3i& f = inst.mesh.faces[i];
    return p[f[0]].z() + p[f[1]].z() + p[f[2]].z();
  };
  std::sort(order.begin(), order.end(), [&](int a, int b) { return depth(a) < depth(b); });
  const Vec3d light = Vec3d(0.3, 0.6, 1.0).normalized();
  for (int i : order) {
    const Vec3i& f = inst.mesh.faces[i];
    const Vec3d n = (p[f[1]] - p[f[0]]).cross(p[f[2]] - p[f[0]]);
    if (n.z() <= 0) continue;  // back face (camera looks along -z)
    const double shade = 0.25 + 0.75 * std::max(0.0, n.normalized().dot(light));
    cv::Point pts[3];
    for (int k = 0; k < 3; ++k) {
      pts[k] = cv::Point(static_cast<int>(x0 + cell * (0.5 + 0.9 * p[f[k]].x())),
                         static_cast<int>(y0 + cell * (0.5 - 0.9 * p[f[k]].y())));
    }
    const int part = inst.face_part[i];
    const cv::Scalar base =
        part == 0 ? cv::Scalar(200, 200, 200)
                  : (part == 1 ? cv::Scalar(80, 160, 255) : cv::Scalar(120, 220, 120));
    cv::fillConvexPoly(canvas, pts, 3, base * shade, cv::LINE_AA);
  }
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s out.png [none|linear|nonlinear] [seed]\n", argv[0]);
    return 2;
  }
  const std::string mode = argc > 2 ? argv[2] : "none";
  const uint64_t seed = argc > 3 ? std::stoull(argv[3]) : 0;
  const int cell = 200, cols = 6;
  cv::Mat canvas(cell * kNumCategories, cell * cols, CV_8UC3, cv::Scalar(255, 255, 255));
  for (Category c : kAllCategories) {
    for (int j = 0; j < cols; ++j) {
      const Family family = j < cols / 2 ? Family::kTrain : Family::kHeldOut;
      Rng rng = Rng::Derive(seed, {static_cast<uint64_t>(c), static_cast<uint64_t>(j)});
      ShapeInstance inst = Generate(c, family, rng);
      if (mode != "none") {
        DeformationRecord d = SampleDeformation(c, ParseDeformMode(mode), {}, rng);
        inst = Deform(inst, d);
      }
      Draw(inst, canvas, j * cell, CategoryId(c) * cell, cell);
    }
  }
  cv::imwrite(argv[1], canvas);
  return 0;
}
