#pragma once
// A scene suite: what scenes/*.yaml describe (schema: scenes/README.md). A
// suite is a camera, a tabletop scene distribution (objects, shapes, camera
// poses, occluders), sensor and segmentation models, a seed, and optional
// sweep axes. The sweep expands into cells; each cell renders `frames` frames,
// and every object of a cell carries the cell's factor values.
//
// Frame k of a suite (0-based over all cells, cell-major) belongs to cell
// k / frames and draws all its randomness from Rng::Derive(seed, {k, ...}),
// so it is the same whatever the shard, thread count or order of work.

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "core/camera.h"
#include "core/category.h"
#include "scene/segmentation.h"
#include "scene/sensor.h"

namespace rbpsim::scene {

/// Closed interval [lo, hi], lo <= hi (a parse error otherwise).
struct Range {
  double lo = 0.0;
  double hi = 0.0;
  bool Contains(double x) const { return x >= lo && x <= hi; }
  double Mid() const { return 0.5 * (lo + hi); }
};

struct IntRange {
  int lo = 0;
  int hi = 0;
};

/// Camera on a sphere cap around a look-at point on the table (REAL275-like):
/// distance from the look-at point, elevation above the table plane, azimuth
/// about the table normal and roll about the optical axis.
struct CameraPoseSpec {
  Range distance_m{0.55, 0.95};
  Range elevation_deg{25, 65};
  Range azimuth_deg{0, 360};
  Range roll_deg{-5, 5};
  double look_at_jitter_m = 0.03;  ///< uniform jitter of the look-at point in the table plane
};

/// The table (a rectangle in the plane y = 0 of the world; world y is the table
/// normal pointing up, i.e. against gravity).
struct TableSpec {
  double size_x_m = 1.4;
  double size_z_m = 1.0;
  double spread_m = 0.25;   ///< object centres lie within this radius of the table centre
  double min_gap_m = 0.01;  ///< clearance between object footprints
  bool background = true;   ///< a far wall behind the table, so depth has no holes past it
};

enum class DeformMode { kNone, kLinear, kNonLinear };
const char* DeformModeName(DeformMode mode);

/// Shape variation. strength scales the deviation from 1 of the A1 ranges
/// (shapes' defaults: gamma_max U(1, 1.3), gamma_min U(0.7, 1), gamma U(0.8, 1.2)):
/// 1 is the training range, 2 goes twice as far beyond it.
struct DeformationSpec {
  DeformMode mode = DeformMode::kNone;
  double strength = 1.0;
  bool has_lid_angle = false;  ///< override the laptop opening angle
  Range lid_angle_deg{60, 120};
};

/// A user mesh standing in for a category (imported with assimp by shapes).
struct MeshSource {
  Category category = Category::kBottle;
  std::string path;  ///< absolute, or resolved against the suite file's folder
};

struct ObjectSpec {
  IntRange count{3, 6};
  std::vector<Category> categories{kAllCategories.begin(), kAllCategories.end()};
  std::string family = "train";  ///< "train" or "heldout" (shapes families)
  DeformationSpec deformation;
  int triangles = 6000;            ///< target triangle count per generated instance
  std::vector<MeshSource> meshes;  ///< when non-empty, objects come from these files
};

/// An occluder (box or cylinder, not an object) placed between the camera and
/// one target object; its placement is searched so that the target's
/// visib_fract falls in `visib_fract`.
struct OccluderSpec {
  double probability = 0.0;  ///< chance that a frame gets an occluder
  Range visib_fract{0.3, 0.7};
  std::string shape = "box";  ///< "box" or "cylinder"
  int max_tries = 24;         ///< renders per frame spent on the search
};

struct SensorSpec {
  double level = 1.0;
  SensorModel model;  ///< empty = ideal depth
};

struct SegmentationSpec {
  double level = 1.0;
  MaskErrorOptions options;  ///< identity = the exact rendered masks
};

/// Everything that differs between sweep cells, resolved for one cell.
struct CellSpec {
  int index = 0;
  /// Factor name -> value, attached to every object of the cell's frames:
  /// "noise_level", "occlusion", "family", "deform_strength", "lid_angle_deg",
  /// "mask_error" (only the swept ones), plus "axis" in `each` mode.
  std::map<std::string, std::string> factors;
  double noise_level = 1.0;
  double mask_level = 1.0;
  OccluderSpec occluders;
  std::string family = "train";
  DeformationSpec deformation;
};

enum class SweepMode { kGrid, kEach };

/// One sweep axis: its name and values as written (numbers, names or ranges).
struct SweepAxis {
  std::string name;
  std::vector<std::string> labels;  ///< factor value strings, one per value
  std::vector<double> numbers;      ///< numeric axes
  std::vector<Range> ranges;        ///< occlusion, lid_angle_deg ("none" = empty range at [1,1])
  std::vector<std::string> names;   ///< family
  size_t size() const { return labels.size(); }
};

struct Suite {
  std::string name;
  std::string path;  ///< the YAML file, for messages
  uint64_t seed = 0;
  int frames = 10;  ///< per cell
  Camera camera = Camera::Real275();
  ObjectSpec objects;
  TableSpec table;
  CameraPoseSpec camera_pose;
  OccluderSpec occluders;
  SensorSpec sensor;
  SegmentationSpec segmentation;
  SweepMode sweep_mode = SweepMode::kGrid;
  std::vector<SweepAxis> axes;

  /// The most frames (frames per cell x cells) a suite may have; ParseSuite
  /// rejects more, so NumCells() and NumFrames() fit an int.
  static constexpr int64_t kMaxFrames = 100000000;

  /// The sweep cells in order (one cell, the suite itself, without axes).
  std::vector<CellSpec> Cells() const;
  /// The number of cells, saturated at kMaxFrames + 1: the product of a grid's
  /// axis sizes never overflows.
  int64_t CountCells() const;
  /// CountCells() and frames x CountCells(); both check that they are at most kMaxFrames.
  int NumCells() const;
  int NumFrames() const;
  /// Cell `index` (0 <= index < NumCells()), built alone (not the whole list).
  CellSpec Cell(int index) const;
  /// The cell of global frame k (0 <= k < NumFrames()).
  CellSpec CellOfFrame(int frame) const;
};

/// Parses a suite file. Unknown keys, wrong types, out-of-range values,
/// reversed ranges and missing mesh files throw InputError as
/// "path:line:column: key: what is wrong".
Suite LoadSuite(const std::string& path);
/// The same from YAML text; `path` names it in messages and anchors relative mesh paths.
Suite ParseSuite(const std::string& yaml_text, const std::string& path);

}  // namespace rbpsim::scene
