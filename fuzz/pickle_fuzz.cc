// The state_dict pickle of a .pth (pose/pickle_reader.h): a hostile pickle is
// an InputError, never a crash, hang or unbounded allocation.
#include "core/error.h"
#include "fuzz_files.h"
#include "pose/pickle_reader.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  try {
    rbpsim::pose::ParseStateDictPickle(rbpsim::fuzz::AsView(data, size), "fuzz.pth");
  } catch (const rbpsim::InputError&) {
  }
  return 0;
}
