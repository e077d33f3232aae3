// A NOCS-layout folder (dataset/nocs_reader.h): test/<folder>/NNNN_meta.txt,
// _depth.png, _mask.png, _coord.png, _pred_<i>.png and _gt.json, as an
// "@@ path" archive (fuzz_files.h). Every frame is read, with the NOCS map.
#include "core/error.h"
#include "dataset/nocs_reader.h"
#include "fuzz_files.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace rbpsim;
  const fuzz::fs::path root = fuzz::FreshScratch();
  fuzz::WriteArchive(root, fuzz::AsView(data, size));
  try {
    dataset::NocsReaderOptions options;
    options.load_coord = true;
    // Frames without _gt.json: the seeds' 24 x 18 camera (fuzz/corpus/nocs).
    options.camera.fx = options.camera.fy = 22;
    options.camera.cx = 12;
    options.camera.cy = 9;
    options.camera.width = 24;
    options.camera.height = 18;
    const dataset::NocsReader reader(root, options);
    for (const auto& [folder, im_id] : reader.Images()) {
      try {
        const dataset::NocsFrame frame = reader.Read(folder, im_id);
        dataset::ToObjectSamples(frame.frame, false, 1);
        dataset::ToObjectSamples(frame.frame, true, 1);
      } catch (const InputError&) {
      }
    }
  } catch (const InputError&) {
  }
  return 0;
}
