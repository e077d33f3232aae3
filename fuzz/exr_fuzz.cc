// OpenEXR depth and NOCS images (dataset/image_io.h).
#include "core/error.h"
#include "dataset/image_io.h"
#include "fuzz_files.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace rbpsim;
  const fuzz::fs::path path =
      fuzz::WriteScratchFile(fuzz::FreshScratch(), "image.exr", fuzz::AsView(data, size));
  try {
    dataset::ReadDepthExr(path);
  } catch (const InputError&) {
  }
  try {
    dataset::ReadNocsExr(path);
  } catch (const InputError&) {
  }
  return 0;
}
