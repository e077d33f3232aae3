// Scene-suite YAML (scene/suite.h: yaml-cpp, then rbpsim's schema checks).
#include <string>

#include "core/error.h"
#include "fuzz_files.h"
#include "scene/suite.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  try {
    rbpsim::scene::ParseSuite(std::string(rbpsim::fuzz::AsView(data, size)), "fuzz.yaml");
  } catch (const rbpsim::InputError&) {
  }
  return 0;
}
