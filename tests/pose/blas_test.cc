// LibTorch's matrix products must run on OpenBLAS: the reference BLAS is about
// 50x slower on this project's machines and would make every timing meaningless.

#include <ATen/Version.h>
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <filesystem>
#include <fstream>
#include <string>

namespace {

// The libraries this process actually mapped (LibTorch links libblas.so.3,
// which Debian's alternatives point at one implementation).
std::string MappedLibraries() {
  std::ifstream maps("/proc/self/maps");
  return std::string(std::istreambuf_iterator<char>(maps), {});
}

TEST(Blas, LibblasResolvesToOpenblas) {
  const std::filesystem::path blas = "/usr/lib/x86_64-linux-gnu/libblas.so.3";
  ASSERT_TRUE(std::filesystem::exists(blas)) << "libblas.so.3 missing";
  const std::string target = std::filesystem::canonical(blas).string();
  EXPECT_NE(target.find("openblas"), std::string::npos)
      << "libblas.so.3 -> " << target
      << "; install libopenblas0-pthread and `update-alternatives --set "
         "libblas.so.3-x86_64-linux-gnu "
         "/usr/lib/x86_64-linux-gnu/openblas-pthread/libblas.so.3`";
}

TEST(Blas, TorchMatmulRunsOnOpenblas) {
  // Run a product large enough to go through BLAS sgemm, then look at what is mapped.
  const auto a = torch::randn({256, 256});
  const auto c = torch::matmul(a, a);
  EXPECT_EQ(c.size(0), 256);
  const std::string maps = MappedLibraries();
  EXPECT_NE(maps.find("openblas"), std::string::npos) << "no OpenBLAS library mapped";
  EXPECT_EQ(maps.find("/blas/libblas.so"), std::string::npos) << "reference BLAS mapped";
  const std::string config = at::show_config();
  EXPECT_NE(config.find("BLAS"), std::string::npos) << config;
}

}  // namespace
