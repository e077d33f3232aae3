// The shipped RBP-Pose model (assets/models/rbp_cpu) must keep what its model
// card records: `rbpsim eval` of the first frames of scenes/ci.yaml with it is
// compared object by object with the committed records of the same run
// (assets/models/rbp_cpu/expected_ci.jsonl, written by
// scripts/record_model_expectations.sh). A change to preprocessing, the network
// or the checkpoint loader that silently breaks the model moves every object and
// fails here; float noise between hosts (BLAS kernels) moves them by far less
// than the tolerances below.

#include <gtest/gtest.h>
#include <unistd.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>

#include "testing/run_rbpsim.h"

namespace {

namespace fs = std::filesystem;
using ::rbpsim::testing::RunRbpsim;
using Json = nlohmann::json;
using Key = std::pair<int, int>;  // (frame, instance)

const fs::path kModelDir = fs::path(RBPSIM_SOURCE_DIR) / "assets/models/rbp_cpu";

std::map<Key, Json> ReadRecords(const fs::path& path) {
  std::map<Key, Json> records;
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    Json j = Json::parse(line);
    // The key first: in `m[key(j)] = std::move(j)` C++17 evaluates the move first.
    const Key key{j.at("frame").get<int>(), j.at("instance").get<int>()};
    records[key] = std::move(j);
  }
  return records;
}

Eigen::Matrix3d Rot(const Json& r) {
  Eigen::Matrix3d m;
  for (int i = 0; i < 9; ++i) m(i / 3, i % 3) = r.at(i).get<double>();
  return m;
}

double Dist(const Json& a, const Json& b) {
  double s = 0;
  for (int i = 0; i < 3; ++i) s += std::pow(a.at(i).get<double>() - b.at(i).get<double>(), 2);
  return std::sqrt(s);
}

TEST(ShippedModel, ReproducesItsRecordedPredictionsOnCiFrames) {
  const fs::path expected_path = kModelDir / "expected_ci.jsonl";
  ASSERT_TRUE(fs::exists(kModelDir / "model.ckpt")) << "no shipped model in " << kModelDir;
  ASSERT_TRUE(fs::exists(expected_path)) << expected_path;
  std::ifstream frames_file(kModelDir / "expected_ci.frames");
  int frames = 0;
  frames_file >> frames;
  ASSERT_GT(frames, 0) << "expected_ci.frames holds the frame count of the recorded run";

  const fs::path out =
      fs::temp_directory_path() / ("rbpsim_shipped_model_" + std::to_string(::getpid()));
  fs::remove_all(out);
  const auto r =
      RunRbpsim("--threads 2 eval --suite " RBPSIM_SOURCE_DIR "/scenes/ci.yaml --frames " +
                std::to_string(frames) + " --estimator rbp:" + (kModelDir / "model.ckpt").string() +
                " --out " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;

  const std::map<Key, Json> expected = ReadRecords(expected_path);
  const std::map<Key, Json> got = ReadRecords(out / "records.jsonl");
  ASSERT_EQ(got.size(), expected.size()) << "the ci frames hold other objects than when recorded";
  int compared = 0, close = 0;
  for (const auto& [key, e] : expected) {
    const auto it = got.find(key);
    ASSERT_NE(it, got.end()) << "frame " << key.first << " instance " << key.second << " missing";
    const Json& g = it->second;
    ASSERT_EQ(g.at("category"), e.at("category"));
    ASSERT_EQ(g.at("pred").is_null(), e.at("pred").is_null())
        << "frame " << key.first << " instance " << key.second << ": failure " << g.at("failure");
    if (e.at("pred").is_null()) continue;
    ++compared;
    const Json &gp = g.at("pred"), &ep = e.at("pred");
    const Eigen::Matrix3d dR = Rot(gp.at("R")).transpose() * Rot(ep.at("R"));
    const double angle_deg =
        std::acos(std::clamp((dR.trace() - 1.0) / 2.0, -1.0, 1.0)) * 180.0 / M_PI;
    const double dt = Dist(gp.at("t"), ep.at("t")), ds = Dist(gp.at("s"), ep.at("s"));
    // Loose per-object bound: a broken pipeline moves objects by tens of degrees.
    EXPECT_LT(angle_deg, 10.0) << "frame " << key.first << " instance " << key.second;
    EXPECT_LT(dt, 0.02) << "frame " << key.first << " instance " << key.second;
    EXPECT_LT(ds, 0.02) << "frame " << key.first << " instance " << key.second;
    if (angle_deg < 0.5 && dt < 0.002 && ds < 0.002) ++close;
  }
  ASSERT_GT(compared, 10);
  // Tight bound for nearly all objects (the rest may sit where a depth pixel's
  // rounding flips a sensor or mask threshold on another host).
  EXPECT_GE(close, compared * 9 / 10)
      << close << " of " << compared << " objects within 0.5 deg / 2 mm";
  fs::remove_all(out);
}

}  // namespace
