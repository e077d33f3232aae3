// `exec:COMMAND` and `torchscript:PATH` end to end, as a user runs them:
// `rbpsim eval` on scenes/smoke.yaml with children written in Python. A child
// that answers a known pose gives exactly those records (with each object's
// latency); the README's PCA example runs; a child that dies, hangs or answers
// garbage gives exit 2, an error naming the object, and no eval folder.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "core/fs.h"
#include "testing/python.h"
#include "testing/run_rbpsim.h"
#include "testing/temp_dir.h"

namespace rbpsim {
namespace {

using ::rbpsim::testing::RunRbpsim;
using ::rbpsim::testing::RunResult;
using Json = nlohmann::json;

const fs::path& Dir() { return ::rbpsim::testing::ScratchDir("rbpsim_exec_estimator_test"); }

using ::rbpsim::testing::PythonHas;
#define REQUIRE_PYTHON(module) \
  if (!PythonHas(module)) GTEST_SKIP() << "/usr/bin/python3 cannot import " module

fs::path WriteScript(const std::string& name, const std::string& text) {
  const fs::path path = Dir() / name;
  WriteFileAtomic(path, text);
  return path;
}

RunResult Eval(const std::string& estimator, const fs::path& out, const std::string& extra = "") {
  return RunRbpsim("--threads 2 eval --suite scenes/smoke.yaml --estimator '" + estimator +
                   "' --out " + out.string() + " " + extra);
}

std::vector<Json> Records(const fs::path& out) {
  std::istringstream in(ReadFile(out / "records.jsonl"));
  std::vector<Json> records;
  for (std::string line; std::getline(in, line);)
    if (!line.empty()) records.push_back(Json::parse(line));
  return records;
}

// Answers R = a quarter turn about z, t = the centroid, s = (0.1, 0.2, 0.3),
// score 0.25; cans get a failure instead.
constexpr const char* kFixed = R"(import json, sys
for line in sys.stdin:
    req = json.loads(line)
    if req["category"] == "can":
        print(json.dumps({"id": req["id"], "failure": "cans are not my job"}), flush=True)
        continue
    n = len(req["points"])
    t = [sum(p[k] for p in req["points"]) / n for k in range(3)]
    print(json.dumps({"id": req["id"], "R": [[0, -1, 0], [1, 0, 0], [0, 0, 1]], "t": t,
                      "s": [0.1, 0.2, 0.3], "score": 0.25, "extra": "ignored"}), flush=True)
)";

TEST(ExecEstimator, RecordsHoldExactlyWhatTheChildAnswersAndItsLatency) {
  REQUIRE_PYTHON("json");
  const fs::path script = WriteScript("fixed.py", kFixed);
  const fs::path out = Dir() / "fixed";
  const RunResult r = Eval("exec:/usr/bin/python3 " + script.string(), out);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::vector<Json> records = Records(out);
  ASSERT_GT(records.size(), 5u);
  int predicted = 0, cans = 0;
  for (const Json& j : records) {
    const std::string where = "frame " + j["frame"].dump() + " instance " + j["instance"].dump();
    if (j["failure"] == "not detected (no mask or no valid depth)") {
      EXPECT_TRUE(j["latency_ms"].is_null()) << where;
      continue;
    }
    ASSERT_TRUE(j["latency_ms"].is_number()) << where;
    EXPECT_GT(j["latency_ms"].get<double>(), 0.0) << where;
    if (j["category"] == "can") {
      EXPECT_EQ(j["failure"], "cans are not my job") << where;
      EXPECT_TRUE(j["pred"].is_null()) << where;
      ++cans;
      continue;
    }
    ASSERT_FALSE(j["pred"].is_null()) << where << ": " << j["failure"];
    EXPECT_EQ(j["pred"]["R"], Json::parse("[0, -1, 0, 1, 0, 0, 0, 0, 1]")) << where;
    EXPECT_EQ(j["pred"]["s"], Json::parse("[0.1, 0.2, 0.3]")) << where;
    EXPECT_EQ(j["score"], 0.25) << where;
    // The centroid of the visible surface lies within the object's box of the truth.
    double d = 0;
    for (int k = 0; k < 3; ++k)
      d += std::pow(j["pred"]["t"][k].get<double>() - j["gt"]["t"][k].get<double>(), 2);
    EXPECT_LT(std::sqrt(d), 0.25) << where;
    ++predicted;
  }
  EXPECT_GT(predicted, 3);
  EXPECT_GT(cans, 0) << "scenes/smoke.yaml should hold a detected can";
  EXPECT_EQ(r.output.find("error"), std::string::npos) << r.output;
}

TEST(ExecEstimator, TheReadmeExampleRunsAndIsTheFileTheReadmeShows) {
  const std::string example = ReadFile("tools/exec_pca_estimator.py");
  EXPECT_NE(ReadFile("README.md").find(example), std::string::npos)
      << "README.md must show tools/exec_pca_estimator.py verbatim";
  REQUIRE_PYTHON("numpy");
  const fs::path out = Dir() / "pca";
  const RunResult r = Eval("exec:/usr/bin/python3 tools/exec_pca_estimator.py", out);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  std::vector<double> translation_cm;
  for (const Json& j : Records(out))
    if (!j["pred"].is_null()) {
      EXPECT_GT(j["latency_ms"].get<double>(), 0.0);
      translation_cm.push_back(j["errors"]["translation_cm"].get<double>());
    }
  ASSERT_GT(translation_cm.size(), 3u);
  // A PCA box sits on the visible surface, so its centre is near the object (its
  // axes are not NOCS axes, and depth-edge outliers stretch some boxes: the
  // median, not every object); a broken one is tens of centimetres off.
  std::sort(translation_cm.begin(), translation_cm.end());
  EXPECT_LT(translation_cm[translation_cm.size() / 2], 20.0);

  // The closed form, through the protocol itself: the points of a 7x3x5 grid
  // filling a box of extents 0.3 x 0.1 x 0.2 m (camera x, y, z) centred at
  // (0.1, -0.05, 0.8). PCA orders the axes by variance, so the example's box
  // has object y (the longest) along camera x, object x (the middle) along
  // camera z, object z along camera y; s = (0.2, 0.3, 0.1); t = the centre.
  Json points = Json::array();
  for (int i = 0; i < 7; ++i)
    for (int j = 0; j < 3; ++j)
      for (int k = 0; k < 5; ++k)
        points.push_back({0.1 + 0.3 * (i / 6.0 - 0.5), -0.05 + 0.1 * (j / 2.0 - 0.5),
                          0.8 + 0.2 * (k / 4.0 - 0.5)});
  const Json request = {{"id", 4},           {"frame", 0},       {"instance", 1},
                        {"category", "mug"}, {"category_id", 5}, {"points", points}};
  WriteFileAtomic(Dir() / "grid_request.jsonl", request.dump() + "\n");
  ASSERT_EQ(std::system(("/usr/bin/python3 tools/exec_pca_estimator.py < " +
                         (Dir() / "grid_request.jsonl").string() + " > " +
                         (Dir() / "grid_answer.jsonl").string())
                            .c_str()),
            0);
  const Json answer = Json::parse(ReadFile(Dir() / "grid_answer.jsonl"));
  EXPECT_EQ(answer["id"], 4);
  const double s[] = {0.2, 0.3, 0.1}, t[] = {0.1, -0.05, 0.8};
  const int axis_of[] = {2, 0, 1};  // object axis c lies along camera axis axis_of[c]
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(answer["s"][k].get<double>(), s[k], 1e-9) << k;
    EXPECT_NEAR(answer["t"][k].get<double>(), t[k], 1e-9) << k;
    for (int c = 0; c < 3; ++c)
      EXPECT_NEAR(std::abs(answer["R"][k][c].get<double>()), axis_of[c] == k ? 1.0 : 0.0, 1e-9)
          << k << "," << c;
  }
  const auto R = [&](int r, int c) { return answer["R"][r][c].get<double>(); };
  const double det = R(0, 0) * (R(1, 1) * R(2, 2) - R(1, 2) * R(2, 1)) -
                     R(0, 1) * (R(1, 0) * R(2, 2) - R(1, 2) * R(2, 0)) +
                     R(0, 2) * (R(1, 0) * R(2, 1) - R(1, 1) * R(2, 0));
  EXPECT_NEAR(det, 1.0, 1e-9) << "a rotation, not a reflection";
}

// A broken child: exit 2, the error names the command's object, no folder written
// and an existing eval folder at --out left as it was.
void ExpectBroken(const std::string& name, const std::string& child, const std::string& what,
                  const std::string& extra = "") {
  const fs::path out = Dir() / ("broken_" + name);
  const RunResult r = Eval(child, out, extra);
  EXPECT_EQ(r.exit_code, 2) << name << ": " << r.output;
  EXPECT_NE(r.output.find(what), std::string::npos) << name << ": " << r.output;
  EXPECT_NE(r.output.find(": frame "), std::string::npos) << name << ": " << r.output;
  EXPECT_FALSE(fs::exists(out)) << name;
}

TEST(ExecEstimator, ADeadHungOrGarbledChildStopsTheRunNamingTheObject) {
  REQUIRE_PYTHON("json");
  const std::string py = "exec:/usr/bin/python3 ";
  ExpectBroken(
      "dies",
      py + WriteScript("dies.py", "import sys\nsys.stdin.readline()\nsys.exit(3)\n").string(),
      "the estimator exited with status 3 before answering");
  ExpectBroken("not_found", "exec:/nonexistent/estimator", "exited with status 127");
  ExpectBroken(
      "hangs",
      py + WriteScript("hangs.py", "import sys, time\nsys.stdin.readline()\ntime.sleep(60)\n")
               .string(),
      "no answer within 1 s (--exec-timeout); the estimator was killed", "--exec-timeout 1");
  ExpectBroken(
      "garbage",
      py + WriteScript("garbage.py", "import sys\nfor l in sys.stdin: print('hello', flush=True)\n")
               .string(),
      "the answer is not JSON: \"hello\"");
  // A number beyond double (nlohmann's out_of_range, not a parse_error).
  ExpectBroken("overflow",
               py + WriteScript("overflow.py",
                                "import sys\nfor l in sys.stdin: print('{\"id\": 0, \"score\": "
                                "1e309}', flush=True)\n")
                        .string(),
               "the answer is not JSON");
  ExpectBroken("wrong_id",
               py + WriteScript("wrong_id.py",
                                "import json, sys\nfor l in sys.stdin: print(json.dumps({'id': 99, "
                                "'failure': 'x'}), flush=True)\n")
                        .string(),
               "the answer must carry \"id\": 0");
  ExpectBroken(
      "no_rotation",
      py + WriteScript(
               "no_rotation.py",
               "import json, sys\nfor l in sys.stdin: print(json.dumps({'id': json.loads(l)['id'], "
               "'R': [[2,0,0],[0,1,0],[0,0,1]], 't': [0,0,1], 's': [1,1,1]}), flush=True)\n")
               .string(),
      "\"R\" is not a rotation");
  ExpectBroken(
      "short_t",
      py + WriteScript(
               "short_t.py",
               "import json, sys\nfor l in sys.stdin: print(json.dumps({'id': json.loads(l)['id'], "
               "'R': [[1,0,0],[0,1,0],[0,0,1]], 't': [0,0], 's': [1,1,1]}), flush=True)\n")
               .string(),
      "\"t\" must be a list of 3 numbers");
  // An eval folder already at --out survives a failed run untouched.
  const fs::path kept = Dir() / "kept";
  ASSERT_EQ(Eval("oracle", kept, "--frames 1").exit_code, 0);
  const std::string before = ReadFile(kept / "records.jsonl");
  const RunResult r = Eval(py + (Dir() / "dies.py").string(), kept);
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_EQ(ReadFile(kept / "records.jsonl"), before);
}

TEST(TorchscriptEstimator, APythonScriptedModuleRunsInEval) {
  if (!RBPSIM_BINARY_HAS_TORCH)
    GTEST_SKIP() << "rbpsim built without LibTorch (RBPSIM_WITH_TORCH=OFF)";
  REQUIRE_PYTHON("torch");
  const fs::path model = Dir() / "model.pt";
  const fs::path maker = WriteScript("make_model.py", R"(import sys, torch
class Estimator(torch.nn.Module):
    def forward(self, points, category, prior):
        R = torch.tensor([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])
        s = torch.full([3], 0.1) * (category + 1).to(torch.float32)
        return R, points.mean(0), s, torch.tensor(0.75) + 0 * prior.sum()
torch.jit.save(torch.jit.script(Estimator()), sys.argv[1])
)");
  ASSERT_EQ(std::system(("/usr/bin/python3 " + maker.string() + " " + model.string()).c_str()), 0);
  const fs::path out = Dir() / "torchscript";
  const RunResult r = Eval("torchscript:" + model.string(), out);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const char* names[] = {"bottle", "bowl", "camera", "can", "laptop", "mug"};
  int predicted = 0;
  for (const Json& j : Records(out)) {
    if (j["pred"].is_null()) continue;
    int id = 0;
    while (names[id] != j["category"].get<std::string>()) ++id;
    const double s = static_cast<double>(0.1f * static_cast<float>(id + 1));
    EXPECT_EQ(j["pred"]["s"], Json::array({s, s, s}));
    EXPECT_EQ(j["pred"]["R"], Json::parse("[0, 0, 1, 0, 1, 0, -1, 0, 0]"));
    EXPECT_EQ(j["score"], 0.75);
    EXPECT_TRUE(j["latency_ms"].is_number());
    ++predicted;
  }
  EXPECT_GT(predicted, 3);
  // A file that is not a TorchScript archive: exit 2 naming it, nothing written.
  const RunResult bad = Eval("torchscript:" + maker.string(), Dir() / "bad_model");
  EXPECT_EQ(bad.exit_code, 2) << bad.output;
  EXPECT_NE(bad.output.find(maker.string() + ": not a TorchScript archive"), std::string::npos)
      << bad.output;
  EXPECT_FALSE(fs::exists(Dir() / "bad_model"));
}

}  // namespace
}  // namespace rbpsim
