#include "harness/example_frames.h"

#include <fmt/format.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <set>

#include "core/image.h"
#include "core/parallel.h"
#ifdef RBPSIM_HARNESS_HAVE_PNG
#include "dataset/bop_png.h"
#endif

namespace rbpsim::harness {
namespace {

using Rgb = std::array<uint8_t, 3>;

// Viridis at t in [0, 1] (a 5-stop piecewise-linear fit, plenty for a preview).
Rgb Viridis(double t) {
  static constexpr double kStops[5][3] = {
      {68, 1, 84}, {59, 82, 139}, {33, 145, 140}, {94, 201, 98}, {253, 231, 37}};
  t = std::clamp(t, 0.0, 1.0) * 4.0;
  const int i = std::min(static_cast<int>(t), 3);
  const double f = t - i;
  Rgb c;
  for (int k = 0; k < 3; ++k)
    c[k] = static_cast<uint8_t>(std::lround(kStops[i][k] + f * (kStops[i + 1][k] - kStops[i][k])));
  return c;
}

Image<uint8_t> ColourDepth(const DepthImage& depth) {
  std::vector<float> valid;
  for (float z : depth.data)
    if (z > 0 && std::isfinite(z)) valid.push_back(z);
  std::sort(valid.begin(), valid.end());
  const double lo = valid.empty() ? 0.0 : valid[valid.size() / 50];
  const double hi = valid.empty() ? 1.0 : valid[valid.size() - 1 - valid.size() / 50];
  Image<uint8_t> out(depth.width, depth.height, 3, 40);
  for (int v = 0; v < depth.height; ++v)
    for (int u = 0; u < depth.width; ++u) {
      const float z = depth.at(u, v);
      if (!(z > 0) || !std::isfinite(z)) continue;
      // Near is bright: the objects on the table stand out from the floor.
      const Rgb c = Viridis(1.0 - (z - lo) / std::max(hi - lo, 1e-6));
      for (int k = 0; k < 3; ++k) out.at(u, v, k) = c[k];
    }
  return out;
}

void Dot(Image<uint8_t>& image, double x, double y, int radius, const Rgb& c) {
  const int cu = static_cast<int>(std::lround(x)), cv = static_cast<int>(std::lround(y));
  for (int dv = -radius; dv <= radius; ++dv)
    for (int du = -radius; du <= radius; ++du)
      if (du * du + dv * dv <= radius * radius + radius && image.Contains(cu + du, cv + dv))
        for (int k = 0; k < 3; ++k) image.at(cu + du, cv + dv, k) = c[k];
}

void Line(Image<uint8_t>& image, const Vec2d& a, const Vec2d& b, int radius, const Rgb& c) {
  const double length = (b - a).norm();
  if (!std::isfinite(length) || length > 1e5) return;  // far outside the image
  const int steps = std::max(1, static_cast<int>(std::ceil(length * 2)));
  for (int i = 0; i <= steps; ++i) {
    const Vec2d p = a + (b - a) * (static_cast<double>(i) / steps);
    Dot(image, p.x(), p.y(), radius, c);
  }
}

// The 12 edges of a box (corners in Box9D::CornersInCamera's sign order: bit 2 = x,
// bit 1 = y, bit 0 = z, so edges join corners that differ in one bit).
void DrawBox(Image<uint8_t>& image, const Camera& camera, const Box9D& box, int radius,
             const Rgb& c) {
  const Eigen::Matrix<double, 3, 8> corners = box.CornersInCamera();
  for (int i = 0; i < 8; ++i)
    for (int bit : {1, 2, 4}) {
      const int j = i ^ bit;
      if (j < i) continue;
      if (corners(2, i) <= 0.01 || corners(2, j) <= 0.01) continue;  // behind the camera
      Line(image, camera.Project(corners.col(i)), camera.Project(corners.col(j)), radius, c);
    }
}

std::string Encode(const Image<uint8_t>& image) {
#ifdef RBPSIM_HARNESS_HAVE_PNG
  return dataset::EncodePng8(image, 6);
#else
  (void)image;
  return "";
#endif
}

}  // namespace

std::vector<ExampleFrame> RenderExampleFrames(const scene::FrameSynthesizer& synthesizer,
                                              const std::vector<eval::Record>& records,
                                              const ExampleOptions& options) {
  std::vector<ExampleFrame> examples;
#ifndef RBPSIM_HARNESS_HAVE_PNG
  return examples;
#endif
  std::set<int> frames;
  for (const eval::Record& r : records) frames.insert(r.frame);
  for (int f : frames) {
    if (static_cast<int>(examples.size()) >= options.fixed) break;
    examples.push_back({fmt::format("examples/frame_{:04d}.png", f), f, -1, "fixed", ""});
  }
  std::vector<const eval::Record*> predicted;
  for (const eval::Record& r : records)
    if (r.has_prediction) predicted.push_back(&r);
  std::set<std::pair<int, int>> chosen;
  auto worst = [&](const char* why, auto error) {
    std::vector<const eval::Record*> sorted = predicted;
    // Largest error first; ties by (frame, instance), so the choice is deterministic.
    std::stable_sort(
        sorted.begin(), sorted.end(),
        [&](const eval::Record* a, const eval::Record* b) { return error(*a) > error(*b); });
    int taken = 0;
    for (const eval::Record* r : sorted) {
      if (taken >= options.worst) break;
      if (!chosen.insert({r->frame, r->instance}).second) continue;
      examples.push_back({fmt::format("examples/frame_{:04d}_obj_{}.png", r->frame, r->instance),
                          r->frame, r->instance, why, ""});
      ++taken;
    }
  };
  worst("worst rotation", [](const eval::Record& r) { return r.errors.rotation_deg; });
  worst("worst translation", [](const eval::Record& r) { return r.errors.translation_cm; });

  tbb::task_arena arena(std::max(options.threads, 1));
  arena.execute([&] {
    ParallelFor(size_t{0}, examples.size(), [&](size_t index) {
      ExampleFrame& e = examples[index];
      const scene::Observation obs = synthesizer.Synthesize(e.frame);
      Image<uint8_t> image = ColourDepth(obs.depth);
      // Thin boxes for every object, then the object of interest thick on top.
      for (int pass = 0; pass < 2; ++pass)
        for (const eval::Record& r : records) {
          if (r.frame != e.frame) continue;
          const bool focus = r.instance == e.instance;
          if ((pass == 1) != focus) continue;
          const int radius = focus ? 2 : (e.instance < 0 ? 1 : 0);
          DrawBox(image, obs.camera, r.gt, radius, {40, 220, 70});
          if (r.has_prediction) DrawBox(image, obs.camera, r.pred, radius, {235, 40, 40});
        }
      e.png = Encode(image);
    });
  });
  return examples;
}

void WriteExampleFrames(const fs::path& dir, const std::vector<ExampleFrame>& examples,
                        const std::vector<eval::Record>& records) {
  if (examples.empty()) return;
  fs::create_directories(dir / "examples");
  nlohmann::json list = nlohmann::json::array();
  for (const ExampleFrame& e : examples) {
    WriteFileAtomic(dir / e.file, e.png);
    nlohmann::json j = {{"file", e.file},           {"frame", e.frame},
                        {"instance", e.instance},   {"why", e.why},
                        {"category", nullptr},      {"rotation_deg", nullptr},
                        {"translation_cm", nullptr}};
    for (const eval::Record& r : records)
      if (r.frame == e.frame && r.instance == e.instance) {
        j["category"] = std::string(CategoryName(r.category));
        if (r.has_prediction) {
          j["rotation_deg"] = r.errors.rotation_deg;
          j["translation_cm"] = r.errors.translation_cm;
        }
      }
    list.push_back(std::move(j));
  }
  const nlohmann::json doc = {
      {"schema", "rbpsim.examples"}, {"schema_version", 1}, {"examples", list}};
  WriteFileAtomic(dir / "examples.json", doc.dump(1) + "\n");
}

}  // namespace rbpsim::harness
