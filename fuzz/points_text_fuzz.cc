// Text point clouds ("x y z" lines, comments, commas; pose/point_io.h).
#include "core/error.h"
#include "fuzz_files.h"
#include "pose/point_io.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace rbpsim;
  const fuzz::fs::path path =
      fuzz::WriteScratchFile(fuzz::FreshScratch(), "points.txt", fuzz::AsView(data, size));
  try {
    pose::LoadPointCloud(path.string());
  } catch (const InputError&) {
  }
  return 0;
}
