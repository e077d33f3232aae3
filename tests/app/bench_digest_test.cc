// Golden regression test of `rbpsim bench`'s renderer section: the frame it
// times (the six category generators' instances on a table, 640x480; see
// src/app/bench_renderer.cc) must keep its committed digests (FrameDigest,
// FNV-1a over every output) for depth only and all outputs, and its amodal
// box area, on the host's default ray-casting path and on forced ones. The
// procedural frames of renderer/golden_digest_test do not go through the
// shape generators; this one does, so a change to a generator, to the
// renderer or to the bench's scene shows here. Measured on an AMD EPYC with
// AVX-512 (Embree 3.13). If a change alters the frame on purpose, take the
// new values from `rbpsim --threads 1 bench --only renderer --repeats 1` and
// say so in the commit.

#include <gtest/gtest.h>

#include <regex>
#include <string>

#include "testing/run_rbpsim.h"

namespace {

using ::rbpsim::testing::RunRbpsim;
using ::rbpsim::testing::RunResult;

constexpr const char* kDepthOnlyDigest = "97fee694673df7e5";
constexpr const char* kAllOutputsDigest = "956a7955f8462675";
constexpr const char* kAmodalBoxPixels = "184888";

// The note of the table row `figure` (ms/frame row): what follows the unit.
std::string RowNote(const std::string& output, const std::string& figure) {
  const std::regex row("renderer +" + figure + " +1 +[0-9.]+ ms/frame +([^\n]*)");
  std::smatch m;
  return std::regex_search(output, m, row) ? m[1].str() : std::string();
}

std::string Capture(const std::string& text, const std::string& pattern) {
  std::smatch m;
  return std::regex_search(text, m, std::regex(pattern)) ? m[1].str() : std::string();
}

void ExpectGoldenFrame(const std::string& raycaster) {
  SCOPED_TRACE(raycaster.empty() ? "default path" : raycaster);
  const std::string forced = raycaster.empty() ? "" : " --raycaster " + raycaster;
  const RunResult r = RunRbpsim("--threads 1 bench --only renderer --repeats 1" + forced);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string depth = RowNote(r.output, "depth only");
  const std::string all = RowNote(r.output, "all outputs");
  ASSERT_FALSE(depth.empty()) << r.output;
  ASSERT_FALSE(all.empty()) << r.output;
  EXPECT_EQ(Capture(depth, "frame digest ([0-9a-f]{16})"), kDepthOnlyDigest) << depth;
  EXPECT_EQ(Capture(all, "frame digest ([0-9a-f]{16})"), kAllOutputsDigest) << all;
  EXPECT_EQ(Capture(all, "amodal boxes ([0-9]+) px"), kAmodalBoxPixels) << all;
}

TEST(BenchDigest, CategoryFrameMatchesTheCommittedDigests) { ExpectGoldenFrame(""); }

TEST(BenchDigest, CategoryFrameIsTheSameOnTheForcedPaths) {
  ExpectGoldenFrame("packet_width=8");         // AVX2 shading where the CPU has AVX2
  ExpectGoldenFrame("packet_width=8,avx2=0");  // portable 8-wide shading
  ExpectGoldenFrame("packet_width=1");
}

}  // namespace
