// NumPy .npy point clouds and arrays (pose/point_io.h).
#include "core/error.h"
#include "fuzz_files.h"
#include "pose/point_io.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace rbpsim;
  const fuzz::fs::path path =
      fuzz::WriteScratchFile(fuzz::FreshScratch(), "points.npy", fuzz::AsView(data, size));
  try {
    pose::LoadNpyArray(path.string());
  } catch (const InputError&) {
  }
  try {
    pose::LoadPointCloud(path.string());
  } catch (const InputError&) {
  }
  return 0;
}
