// A main() for the fuzz targets when they are built without libFuzzer (any
// compiler, e.g. the GCC or sanitizer builds of CI): runs LLVMFuzzerTestOneInput
// once on every file named on the command line, or in a folder named there.
// This is how the committed seed and regression corpora run as CTest tests.
// -rss_limit_mb=N, as in libFuzzer: a peak resident size above N MB after an
// input is a failure naming that input (an unbounded allocation that
// succeeded), checked between inputs.

#include <sys/resource.h>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size);

namespace fs = std::filesystem;

namespace {

long PeakRssMb() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return usage.ru_maxrss / 1024;  // kB on Linux
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<fs::path> files;
  long rss_limit_mb = 0;
  for (int i = 1; i < argc; ++i) {
    const fs::path arg = argv[i];
    if (arg.string().rfind("-rss_limit_mb=", 0) == 0) {
      rss_limit_mb = std::stol(arg.string().substr(14));
      continue;
    }
    if (arg.string().rfind("-", 0) == 0) continue;  // other libFuzzer flags: ignored here
    if (fs::is_directory(arg)) {
      for (const auto& entry : fs::directory_iterator(arg))
        if (entry.is_regular_file()) files.push_back(entry.path());
    } else if (fs::is_regular_file(arg)) {
      files.push_back(arg);
    } else {
      std::fprintf(stderr, "%s: no such file or folder\n", argv[i]);
      return 2;
    }
  }
  std::sort(files.begin(), files.end());
  for (const fs::path& f : files) {
    std::ifstream in(f, std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    std::fprintf(stderr, "running %s (%zu bytes)\n", f.c_str(), bytes.size());
    LLVMFuzzerTestOneInput(reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size());
    if (rss_limit_mb > 0 && PeakRssMb() > rss_limit_mb) {
      std::fprintf(stderr, "%s: peak resident size %ld MB exceeds -rss_limit_mb=%ld\n", f.c_str(),
                   PeakRssMb(), rss_limit_mb);
      return 1;
    }
  }
  std::fprintf(stderr, "%zu inputs ran\n", files.size());
  return files.empty() ? 1 : 0;
}
