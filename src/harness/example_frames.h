#pragma once
// Example frames of an eval run, for the report: the sensor depth image
// (colour-mapped, near = yellow, far = blue, no measurement = dark grey) with
// every object's ground-truth box (green) and predicted box (red) projected
// onto it, the object of interest drawn thicker. Chosen: the first `fixed`
// frames, and the frames of the `worst` objects by rotation error and by
// translation error (each object once). Frames are synthesized again (the suite
// is deterministic), so the loop keeps no images.
//
// In an eval folder: examples/<name>.png and examples.json, schema
// "rbpsim.examples" v1:
//   {"schema": "rbpsim.examples", "schema_version": 1, "examples": [
//     {"file": "examples/frame_0003_obj_2.png", "frame": 3, "instance": 2 | -1,
//      "why": "fixed" | "worst rotation" | "worst translation",
//      "category": "mug" | null, "rotation_deg": .. | null, "translation_cm": .. | null}]}

#include <string>
#include <vector>

#include "core/fs.h"
#include "eval/record.h"
#include "scene/synthesis.h"

namespace rbpsim::harness {

struct ExampleFrame {
  std::string file;  ///< relative to the eval folder, "examples/....png"
  int frame = -1;
  int instance = -1;  ///< the object of interest; -1 = the whole frame
  std::string why;    ///< "fixed", "worst rotation", "worst translation"
  std::string png;    ///< the encoded image
};

struct ExampleOptions {
  int fixed = 3;    ///< the first frames
  int worst = 3;    ///< objects per error kind
  int threads = 1;  ///< frames synthesized in parallel
};

/// The examples of a suite run (empty when the binary has no PNG writer).
std::vector<ExampleFrame> RenderExampleFrames(const scene::FrameSynthesizer& synthesizer,
                                              const std::vector<eval::Record>& records,
                                              const ExampleOptions& options);

/// Writes dir/examples/*.png and dir/examples.json (nothing when `examples` is empty).
void WriteExampleFrames(const fs::path& dir, const std::vector<ExampleFrame>& examples,
                        const std::vector<eval::Record>& records);

}  // namespace rbpsim::harness
