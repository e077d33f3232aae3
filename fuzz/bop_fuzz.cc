// A BOP dataset folder (dataset/bop_reader.h): camera.json, models/models_info.json,
// test/<scene>/scene_gt.json, scene_camera.json, scene_gt_info.json,
// scene_gt_rbpsim.json, depth/ and mask_visib/ PNGs, as an "@@ path" archive
// (fuzz_files.h). Every image is read and turned into samples, as `eval --data` does.
#include "core/error.h"
#include "dataset/bop_reader.h"
#include "fuzz_files.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace rbpsim;
  const fuzz::fs::path root = fuzz::FreshScratch();
  fuzz::WriteArchive(root, fuzz::AsView(data, size));
  try {
    dataset::BopReaderOptions options;
    options.categories = {{1, Category::kBottle}, {2, Category::kMug}};
    const dataset::BopReader reader(root, options);
    for (const auto& [scene, im_id] : reader.Images()) {
      try {
        const dataset::DatasetFrame frame = reader.Read(scene, im_id);
        dataset::ToObjectSamples(frame, false, 1);
        dataset::ToObjectSamples(frame, true, 1);
      } catch (const InputError&) {
      }
    }
  } catch (const InputError&) {
  }
  return 0;
}
