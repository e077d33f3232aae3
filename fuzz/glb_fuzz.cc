// .glb shape instances (shapes/gltf_io.h, tinygltf + the rbpsim extras).
#include <string>

#include "core/error.h"
#include "fuzz_files.h"
#include "shapes/gltf_io.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  try {
    rbpsim::shapes::DecodeGlb(std::string(rbpsim::fuzz::AsView(data, size)), "fuzz.glb");
  } catch (const rbpsim::InputError&) {
  }
  return 0;
}
