// The zip archive of a weights file (pose/torch_archive.h), checked before
// LibTorch reads it: a hostile archive is an InputError, never a crash, hang
// or unbounded allocation. The torch-free half of fuzz_checkpoint, so that
// libFuzzer and the sanitizers cover it.
#include "core/error.h"
#include "fuzz_files.h"
#include "pose/torch_archive.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  try {
    rbpsim::pose::CheckTorchArchive(rbpsim::fuzz::AsView(data, size), "fuzz.pth");
  } catch (const rbpsim::InputError&) {
  }
  return 0;
}
