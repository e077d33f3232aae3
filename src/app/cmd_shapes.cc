// `rbpsim shapes`: generate category instances (train / held-out families,
// optional deformation) as .glb files plus manifest.json, assembled in a
// staging folder and moved into place only when complete. With --preview it
// also writes contact_sheet.png: the instances ray-cast with the renderer at
// one fixed 3/4 view, shaded from their camera-frame normals.

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "app/commands.h"
#include "core/error.h"
#include "core/fs.h"
#include "shapes/deform.h"
#include "shapes/generate.h"
#include "shapes/gltf_io.h"

#ifdef RBPSIM_HAVE_SHAPES_PREVIEW
#include <opencv2/imgproc.hpp>

#include "dataset/preview.h"
#include "renderer/raycaster.h"
#endif

namespace rbpsim::app {
namespace {

struct ShapesOptions {
  std::string category = "all";     ///< a category name or id, or "all"
  std::string family = "train";     ///< train | heldout
  int count = 4;                    ///< instances per category
  std::string deform = "none";      ///< none | linear | nonlinear (A1; A2 for laptops)
  std::string a1_ranges = "paper";  ///< paper | code
  uint64_t seed = 0;
  int triangles = 10000;   ///< target triangle count per instance
  std::string out;         ///< output folder (replaced when complete)
  bool preview = false;    ///< also write contact_sheet.png
  int preview_tile = 256;  ///< contact-sheet tile side, pixels
};

// Contact sheet layout: all categories -> one row each, one column per
// instance (the first kMaxColumns); one category -> a near-square grid of its
// first kMaxTiles instances.
constexpr int kMaxColumns = 8;
constexpr int kMaxTiles = 64;

struct SheetTile {
  shapes::ShapeInstance instance;
  int index = 0;  ///< instance index within its category
  int row = 0, col = 0;
};

#ifdef RBPSIM_HAVE_SHAPES_PREVIEW
// One tile: the NOCS-frame mesh (diagonal 1, so inside a sphere of radius
// 1/2) seen from azimuth 40 deg (from +z toward +x) and elevation 25 deg,
// which shows the mug handle and camera lens (+x) and the laptop screen.
// Rendered at 2x and averaged down for smooth edges. Shading: ambient +
// Lambert from a light above and behind the viewer, on the
// renderer's camera-frame normals; the colour is the face's part (body grey,
// lid/handle/lens orange, grip green, viewfinder violet).
void RenderTile(const shapes::ShapeInstance& inst, int tile, cv::Mat* out_rgb) {
  constexpr int kSuper = 2;
  const double distance = 2.5, radius = 0.5;
  const int n = tile * kSuper;
  Camera camera;
  camera.width = camera.height = n;
  // The bounding sphere's silhouette has radius f r / sqrt(d^2 - r^2): 0.42 n.
  camera.fx = camera.fy = 0.42 * n * std::sqrt(distance * distance - radius * radius) / radius;
  camera.cx = camera.cy = 0.5 * (n - 1);
  const double az = 40.0 * M_PI / 180.0, el = 25.0 * M_PI / 180.0;
  const Vec3d eye =
      distance * Vec3d(std::sin(az) * std::cos(el), std::sin(el), std::cos(az) * std::cos(el));
  const Vec3d z_cam = -eye.normalized();
  const Vec3d x_cam = z_cam.cross(Vec3d::UnitY()).normalized();  // image right
  const Vec3d y_cam = z_cam.cross(x_cam);                        // image down
  Mat3d object_from_camera;
  object_from_camera << x_cam, y_cam, z_cam;
  const Pose camera_from_object = Pose::FromRt(object_from_camera, eye).Inverse();

  renderer::Raycaster raycaster;
  std::vector<uint16_t> parts(inst.face_part.begin(), inst.face_part.end());
  renderer::RenderScene scene;
  scene.objects.push_back({raycaster.AddMesh(inst.mesh, parts), camera_from_object, 1.0, 1, 1});
  renderer::RenderOptions options;
  options.nocs = options.object_stats = options.amodal_masks = false;
  const renderer::Frame frame = raycaster.Render(scene, camera, options);

  static const float kPartRgb[4][3] = {
      {0.80f, 0.82f, 0.86f}, {0.98f, 0.62f, 0.25f}, {0.45f, 0.78f, 0.45f}, {0.70f, 0.55f, 0.90f}};
  const Vec3f light = Vec3f(0.1f, -0.6f, -1.0f).normalized();  // toward the light, camera frame
  cv::Mat big(n, n, CV_8UC3, cv::Scalar(255, 255, 255));
  for (int v = 0; v < n; ++v) {
    for (int u = 0; u < n; ++u) {
      if (frame.depth.at(u, v) == 0.0f) continue;
      const Vec3f normal(frame.normals.at(u, v, 0), frame.normals.at(u, v, 1),
                         frame.normals.at(u, v, 2));
      const float shade = 0.35f + 0.65f * std::max(0.0f, normal.dot(light));
      const int part =
          frame.part_ids.empty() ? 0 : std::clamp<int>(frame.part_ids.at(u, v) - 1, 0, 3);
      cv::Vec3b& px = big.at<cv::Vec3b>(v, u);
      for (int c = 0; c < 3; ++c) {
        px[c] =
            static_cast<uint8_t>(std::lround(255.0f * std::min(1.0f, shade * kPartRgb[part][c])));
      }
    }
  }
  cv::resize(big, *out_rgb, cv::Size(tile, tile), 0, 0, cv::INTER_AREA);
}
#endif

// Renders the tiles into one RGB image (white background, a label per tile:
// category and instance index) and writes it to `path` (atomically).
void WriteContactSheet(const fs::path& path, const std::vector<SheetTile>& tiles, int tile) {
#ifdef RBPSIM_HAVE_SHAPES_PREVIEW
  int rows = 0, cols = 0;
  for (const SheetTile& t : tiles) {
    rows = std::max(rows, t.row + 1);
    cols = std::max(cols, t.col + 1);
  }
  if (tiles.empty()) return;
  Image<uint8_t> sheet(cols * tile, rows * tile, 3, 255);
  cv::Mat canvas(sheet.height, sheet.width, CV_8UC3, sheet.data.data());  // R, G, B
  std::vector<cv::Mat> rendered(tiles.size());
  // Tiles render in parallel inside the renderer (TBB), one after another here.
  for (size_t i = 0; i < tiles.size(); ++i) {
    const SheetTile& t = tiles[i];
    cv::Mat roi = canvas(cv::Rect(t.col * tile, t.row * tile, tile, tile));
    cv::Mat rgb;
    RenderTile(t.instance, tile, &rgb);
    rgb.copyTo(roi);
    const std::string label = fmt::format("{} {}", CategoryName(t.instance.category), t.index);
    const double font = 0.4 * tile / 256.0 + 0.1;
    cv::putText(roi, label, cv::Point(std::max(4, tile / 32), std::max(12, tile / 12)),
                cv::FONT_HERSHEY_SIMPLEX, font, cv::Scalar(60, 60, 60), 1, cv::LINE_AA);
    cv::rectangle(roi, cv::Rect(0, 0, tile, tile), cv::Scalar(225, 225, 225), 1);
  }
  dataset::WritePreviewPng(path, sheet);
#else
  static_cast<void>(path);
  static_cast<void>(tiles);
  static_cast<void>(tile);
  ThrowInputError("--preview needs the renderer and dataset modules (not in this build)");
#endif
}

// The options, checked and parsed.
struct ShapesPlan {
  std::vector<Category> categories;
  shapes::Family family = shapes::Family::kTrain;
  shapes::DeformMode mode = shapes::DeformMode::kNone;
  shapes::DeformationOptions deform;
  shapes::GeneratorOptions gen;
  // Contact sheet: the first sheet_count instances of each category; one
  // category is laid out as a grid of sheet_cols columns.
  bool one_category = false;
  int sheet_count = 0, sheet_cols = 0;
};

ShapesPlan PlanShapes(const ShapesOptions& o) {
  using namespace shapes;
  ShapesPlan plan;
  if (o.category == "all") {
    plan.categories.assign(kAllCategories.begin(), kAllCategories.end());
  } else {
    plan.categories.push_back(ParseCategory(o.category));
  }
  plan.family = ParseFamily(o.family);
  plan.mode = ParseDeformMode(o.deform);
  if (o.count < 0) ThrowInputError("--count must be >= 0, got {}", o.count);
  if (o.a1_ranges == "code") {
    plan.deform.a1_ranges = A1Ranges::kReleasedCode;
  } else if (o.a1_ranges != "paper") {
    ThrowInputError("--a1-ranges must be paper or code, got \"{}\"", o.a1_ranges);
  }
  plan.deform.Check();
  plan.gen.target_triangles = o.triangles;
  plan.gen.Check();
  if (o.preview_tile < 64 || o.preview_tile > 1024) {
    ThrowInputError("--preview-tile must be in [64, 1024] pixels, got {}", o.preview_tile);
  }
#ifndef RBPSIM_HAVE_SHAPES_PREVIEW
  if (o.preview)
    ThrowInputError("--preview needs the renderer and dataset modules (not in this build)");
#endif
  plan.one_category = plan.categories.size() == 1;
  plan.sheet_count = std::min(o.count, plan.one_category ? kMaxTiles : kMaxColumns);
  plan.sheet_cols =
      plan.one_category
          ? static_cast<int>(std::ceil(std::sqrt(static_cast<double>(plan.sheet_count))))
          : 0;
  return plan;
}

// Instance i of category c: Generate, then Deform when asked, each from its
// own stream of the seed (so a deformation leaves the shape's draws alone).
shapes::ShapeInstance MakeInstance(const ShapesOptions& o, const ShapesPlan& plan, Category c,
                                   int i) {
  using namespace shapes;
  const std::initializer_list<uint64_t> keys = {static_cast<uint64_t>(CategoryId(c)),
                                                static_cast<uint64_t>(plan.family),
                                                static_cast<uint64_t>(i)};
  Rng rng = Rng::Derive(o.seed, keys);
  ShapeInstance inst = Generate(c, plan.family, rng, plan.gen);
  if (plan.mode != DeformMode::kNone) {
    Rng drng = Rng::Derive(o.seed ^ 0x5a17ULL, keys);
    inst = Deform(inst, SampleDeformation(c, plan.mode, plan.deform, drng), plan.deform);
  }
  return inst;
}

// Writes category c's instances (row `row` of the contact sheet) into the
// staging folder, appends their manifest entries to `instances` and their
// sheet tiles to `tiles`, and prints the category's timing line.
void WriteCategory(const ShapesOptions& o, const ShapesPlan& plan, Category c, int row,
                   const fs::path& staging, nlohmann::json* instances,
                   std::vector<SheetTile>* tiles) {
  using namespace shapes;
  double generate_s = 0, export_s = 0;
  size_t triangles = 0;
  for (int i = 0; i < o.count; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    ShapeInstance inst = MakeInstance(o, plan, c, i);
    const auto t1 = std::chrono::steady_clock::now();
    const std::string file =
        fmt::format("{}_{}_{:04d}.glb", CategoryName(c), FamilyName(plan.family), i);
    WriteGlb(staging / file, inst);
    const auto t2 = std::chrono::steady_clock::now();
    generate_s += std::chrono::duration<double>(t1 - t0).count();
    export_s += std::chrono::duration<double>(t2 - t1).count();
    triangles += inst.mesh.NumFaces();
    nlohmann::json entry = InstanceMetadata(inst);
    entry["file"] = file;
    entry["index"] = i;
    instances->push_back(entry);
    if (o.preview && i < plan.sheet_count) {
      SheetTile t;
      t.index = i;
      t.row = plan.one_category ? i / plan.sheet_cols : row;
      t.col = plan.one_category ? i % plan.sheet_cols : i;
      t.instance = std::move(inst);
      tiles->push_back(std::move(t));
    }
  }
  if (o.count > 0) {
    fmt::print(
        "{:7s} {:3d} instances, {:6.0f} triangles each, {:6.2f} ms generate+deform, "
        "{:5.2f} ms export per instance\n",
        CategoryName(c), o.count, static_cast<double>(triangles) / o.count,
        1e3 * generate_s / o.count, 1e3 * export_s / o.count);
  }
}

void RunShapes(const ShapesOptions& o) {
  const ShapesPlan plan = PlanShapes(o);
  CheckReplaceableOutput(o.out, "manifest.json");
  StagingDir staging(o.out);
  nlohmann::json instances = nlohmann::json::array();
  std::vector<SheetTile> tiles;
  for (size_t row = 0; row < plan.categories.size(); ++row) {
    WriteCategory(o, plan, plan.categories[row], static_cast<int>(row), staging.staging(),
                  &instances, &tiles);
  }
  nlohmann::json manifest = {{"format", "rbpsim-shapes-manifest"},
                             {"version", 1},
                             {"family", o.family},
                             {"deform", o.deform},
                             {"a1_ranges", o.a1_ranges},
                             {"seed", o.seed},
                             {"target_triangles", o.triangles},
                             {"instances", instances}};
  WriteFileAtomic(staging.staging() / "manifest.json", manifest.dump(2) + "\n");
  if (o.preview && !tiles.empty()) {
    const auto t0 = std::chrono::steady_clock::now();
    WriteContactSheet(staging.staging() / "contact_sheet.png", tiles, o.preview_tile);
    fmt::print("contact_sheet.png: {} tiles in {:.2f} s\n", tiles.size(),
               std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }
  staging.Commit();
  fmt::print("wrote {} instances to {}\n", instances.size(), o.out);
}

}  // namespace

void AddShapesCommand(CLI::App& app) {
  auto options = std::make_shared<ShapesOptions>();
  CLI::App* cmd =
      app.add_subcommand("shapes", "Generate category instances as .glb files plus manifest.json");
  cmd->add_option("--category", options->category,
                  "bottle, bowl, camera, can, laptop, mug, 0-5 or all")
      ->capture_default_str();
  cmd->add_option("--family", options->family, "train or heldout")->capture_default_str();
  cmd->add_option("--count", options->count, "Instances per category")->capture_default_str();
  cmd->add_option(
         "--deform", options->deform,
         "none, linear (FS-Net box scaling) or nonlinear (A1; A2 lid rotation for laptops)")
      ->capture_default_str();
  cmd->add_option("--a1-ranges", options->a1_ranges, "A1 ranges: paper or code (released code)")
      ->capture_default_str();
  cmd->add_option("--seed", options->seed,
                  "Seed; instance i of category c uses Rng::Derive(seed, {c, family, i})")
      ->capture_default_str();
  cmd->add_option("--triangles", options->triangles, "Target triangles per instance")
      ->capture_default_str();
  cmd->add_option("--out", options->out, "Output folder (replaced atomically)")->required();
  cmd->add_flag("--preview", options->preview,
                "Also write contact_sheet.png: a row of rendered instances per category (the "
                "first 8), or a near-square grid of up to 64 for one category");
  cmd->add_option("--preview-tile", options->preview_tile, "Contact-sheet tile side in pixels")
      ->capture_default_str();
  cmd->callback([options] { RunShapes(*options); });
}

}  // namespace rbpsim::app
