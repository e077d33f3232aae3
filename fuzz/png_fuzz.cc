// PNG masks, depth and label images (dataset/bop_png.h, dataset/image_io.h).
#include <string>

#include "core/error.h"
#include "dataset/bop_png.h"
#include "dataset/image_io.h"
#include "fuzz_files.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace rbpsim;
  const std::string bytes(fuzz::AsView(data, size));
  try {
    const Image<uint16_t> depth = dataset::DecodePng16(bytes, "fuzz.png");
    if (depth.channels == 1) dataset::U16ToDepth(depth, 0.1);
  } catch (const InputError&) {
  }
  try {
    dataset::DecodePng8(bytes, "fuzz.png");
  } catch (const InputError&) {
  }
  try {
    dataset::ReadLabelPng16(fuzz::WriteScratchFile(fuzz::FreshScratch(), "ids.png", bytes));
  } catch (const InputError&) {
  }
  return 0;
}
