#include "report/html_report.h"

#include <fmt/format.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cctype>
#include <cmath>
#include <set>

#include "core/error.h"
#include "report/metrics_json.h"
#include "report/records_io.h"
#include "report/svg_plot.h"

namespace rbpsim::report {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;
using json = nlohmann::json;

constexpr const char* kEvilSuite = "<script>alert('x')</script>&co";

// An `each` sweep with two axes in suite order: noise_level 0, 2, 10 (frames
// 0-5) and occlusion none, 0.7:0.9, 0.3:0.5 (frames 6-11), two objects a frame.
// Errors grow with the factor, so the APs differ from cell to cell.
std::vector<eval::Record> SweepRecords() {
  struct Value {
    const char* axis;
    const char* value;
    double rot_deg, shift_m;
  };
  const Value values[] = {{"noise_level", "0", 1, 0.002},    {"noise_level", "2", 7, 0.01},
                          {"noise_level", "10", 20, 0.04},   {"occlusion", "none", 2, 0.003},
                          {"occlusion", "0.7:0.9", 8, 0.03}, {"occlusion", "0.3:0.5", 30, 0.08}};
  std::vector<eval::Record> records;
  int frame = 0;
  for (const Value& v : values) {
    for (int f = 0; f < 2; ++f, ++frame) {
      for (int k = 0; k < 2; ++k) {
        eval::Record r;
        r.suite = kEvilSuite;
        r.frame = frame;
        r.instance = k + 1;
        r.category = k == 0 ? Category::kCamera : Category::kMug;
        r.score = 0.5 + 0.1 * f;
        r.factors = {{"axis", v.axis}, {v.axis, v.value}, {"visib_fract", "0.9"}};
        r.gt.camera_from_object = {Mat3d::Identity(), Vec3d(0.3 * k - 0.1, 0.0, 0.8)};
        r.gt.size = Vec3d(0.1, 0.08, 0.12);
        if (frame == 11 && k == 1) {
          r.failure = "<b>too few points</b>";
        } else {
          r.has_prediction = true;
          r.pred = r.gt;
          r.pred.camera_from_object.R = AxisAngle(Vec3d(0, 0, 1), (v.rot_deg + f) * M_PI / 180.0);
          r.pred.camera_from_object.t += Vec3d(v.shift_m, 0, 0);
          r.errors = eval::ComputeErrors(r.pred, r.gt, r.category, r.handle_visible);
        }
        records.push_back(r);
      }
    }
  }
  return records;
}

json SweepMetrics(const std::vector<eval::Record>& records) {
  RunInfo run{kEvilSuite, 7, "oracle", "abc123", 12, {{"estimate_s", 0.25}, {"objects_per_s", 96}}};
  return BuildMetricsJson(records, run);
}

int Count(const std::string& text, const std::string& needle) {
  int n = 0;
  for (size_t pos = text.find(needle); pos != std::string::npos;
       pos = text.find(needle, pos + needle.size()))
    ++n;
  return n;
}

// A small tag-balance checker: every element opened is closed in order, except
// void elements and self-closing tags; every '<' in the page starts a tag.
std::string CheckBalanced(const std::string& html) {
  std::vector<std::string> stack;
  const std::set<std::string> void_elements = {"meta", "br", "hr", "img", "link", "input"};
  size_t pos = 0;
  while ((pos = html.find('<', pos)) != std::string::npos) {
    const size_t end = html.find('>', pos);
    if (end == std::string::npos) return "unterminated tag at " + std::to_string(pos);
    const std::string tag = html.substr(pos + 1, end - pos - 1);
    pos = end + 1;
    if (tag.rfind("!DOCTYPE", 0) == 0) continue;
    const bool closing = !tag.empty() && tag[0] == '/';
    size_t i = closing ? 1 : 0, j = i;
    while (j < tag.size() && (std::isalnum(static_cast<unsigned char>(tag[j])) || tag[j] == '-'))
      ++j;
    const std::string name = tag.substr(i, j - i);
    if (name.empty()) return "stray '<' before \"" + tag.substr(0, 20) + "\"";
    if (closing) {
      if (stack.empty() || stack.back() != name)
        return "</" + name + "> closes <" + (stack.empty() ? "nothing" : stack.back()) + ">";
      stack.pop_back();
    } else if (tag.back() != '/' && !void_elements.count(name)) {
      stack.push_back(name);
    }
  }
  return stack.empty() ? "" : "<" + stack.back() + "> never closed";
}

// The text of <tbody> of the n-th table of class `cls` (0-based).
std::string Table(const std::string& html, const std::string& cls, int n = 0) {
  size_t pos = 0;
  for (int i = 0; i <= n; ++i) {
    pos = html.find("<table class=\"" + cls + "\">", pos);
    if (pos == std::string::npos) return "";
    if (i < n) ++pos;
  }
  return html.substr(pos, html.find("</table>", pos) - pos);
}

// A table figure: the value, then its interval (a <span>) or the cell's end.
std::string Cell(double value) { return fmt::format(">{:.1f}<", value); }

TEST(HtmlReport, TableHoldsTheMetricsValues) {
  const auto records = SweepRecords();
  const json metrics = SweepMetrics(records);
  const std::string html = BuildHtmlReport(metrics, "metrics.json", &records);
  const std::string table = Table(html, "metrics");
  ASSERT_FALSE(table.empty());
  for (const char* key : {"IoU25", "IoU50", "IoU75", "IoU50_true", "5deg2cm", "5deg5cm", "10deg2cm",
                          "10deg5cm", "10deg10cm"}) {
    SCOPED_TRACE(key);
    EXPECT_THAT(table, HasSubstr(Cell(metrics["overall"]["percent"][key].get<double>())));
    EXPECT_THAT(table, HasSubstr(Cell(metrics["per_class"]["mug"]["percent"][key].get<double>())));
    EXPECT_THAT(table,
                HasSubstr(Cell(metrics["per_class"]["camera"]["percent"][key].get<double>())));
  }
  // Not all equal (else the checks above would prove little).
  EXPECT_NE(metrics["overall"]["percent"]["5deg5cm"], metrics["overall"]["percent"]["10deg10cm"]);
  // 24 objects, one failure (a mug).
  // Wilson 95 % of 1/24: [0.74 %, 20.2 %]; of 1/12: [1.5 %, 35.4 %].
  EXPECT_THAT(
      table,
      HasSubstr(">24</td><td class=\"num\">1 (4.2%)<span class=\"ci\">0.7–20.2</span></td>"));
  EXPECT_THAT(
      table,
      HasSubstr(">12</td><td class=\"num\">1 (8.3%)<span class=\"ci\">1.5–35.4</span></td>"));
  const std::string errors = Table(html, "errors");
  const double median = metrics["overall"]["errors"]["rotation_deg"]["median"].get<double>();
  EXPECT_THAT(errors, HasSubstr(fmt::format(">{:.2f}</td>", median)));
  EXPECT_THAT(html, HasSubstr("abc123"));
  EXPECT_THAT(html, HasSubstr("oracle"));
}

// Every AP of the accuracy table carries an interval that contains it.
TEST(HtmlReport, EveryApCarriesABootstrapIntervalAroundIt) {
  const auto records = SweepRecords();
  const json metrics = SweepMetrics(records);
  const std::string table = Table(BuildHtmlReport(metrics, "metrics.json", &records), "metrics");
  int cells = 0;
  for (size_t pos = table.find("rgba(37,99,235"); pos != std::string::npos;
       pos = table.find("rgba(37,99,235", pos + 1)) {
    const size_t open = table.find('>', pos) + 1, close = table.find("</td>", open);
    const std::string cell = table.substr(open, close - open);
    double value = 0, low = 0, high = 0;
    ASSERT_EQ(
        std::sscanf(cell.c_str(), "%lf<span class=\"ci\">%lf–%lf</span>", &value, &low, &high), 3)
        << cell;
    EXPECT_LE(low, value + 0.05) << cell;
    EXPECT_GE(high, value - 0.05) << cell;
    ++cells;
  }
  EXPECT_EQ(cells, 3 * 11);  // mean, camera, mug x 11 APs
  // Without records: no AP intervals, the failure rate keeps its Wilson interval.
  const std::string bare = Table(BuildHtmlReport(metrics, "metrics.json", nullptr), "metrics");
  EXPECT_THAT(bare, HasSubstr("1 (4.2%)<span class=\"ci\">0.7–20.2</span>"));
  EXPECT_EQ(Count(bare, "class=\"ci\""), 3);
}

TEST(HtmlReport, SweepPlotsDrawIntervalBandsAndBars) {
  const auto records = SweepRecords();
  const std::string html = BuildHtmlReport(SweepMetrics(records), "metrics.json", &records);
  const size_t axis = html.find("id=\"axis-noise_level\"");
  const size_t svg = html.find("<svg ", axis);
  const std::string figure = html.substr(svg, html.find("</svg>", svg) - svg);
  // Per panel one band (the mean's 3 points) and bars for camera and mug (3 each).
  EXPECT_EQ(Count(figure, "class=\"ci-band\""), 3);
  EXPECT_EQ(Count(figure, "class=\"ci-bar\""), 3 * 2 * 3);
  // The rows of the sweep table carry intervals too.
  EXPECT_GE(Count(Table(html, "axis", 0), "class=\"ci\""), 3 * 4);
}

TEST(HtmlReport, ExampleFramesAreShownAndLinkedFromTheWorstObjectsTable) {
  const auto records = SweepRecords();
  const std::vector<ExampleRef> examples = ParseExamplesJson(R"({"schema": "rbpsim.examples",
    "schema_version": 1, "examples": [
    {"file": "examples/frame_0000.png", "frame": 0, "instance": -1, "why": "fixed",
     "category": null, "rotation_deg": null, "translation_cm": null},
    {"file": "examples/frame_0011_obj_1.png", "frame": 11, "instance": 1, "why": "worst rotation",
     "category": "camera", "rotation_deg": 31.0, "translation_cm": 8.0}]})",
                                                             "examples.json");
  const std::string html =
      BuildHtmlReport(SweepMetrics(records), "metrics.json", &records, {}, &examples);
  EXPECT_THAT(html, HasSubstr("<figure id=\"example-0\"><a href=\"examples/frame_0000.png\">"));
  EXPECT_THAT(html, HasSubstr("<figure id=\"example-11-1\">"));
  const std::string worst = Table(html, "worst");
  EXPECT_THAT(worst, HasSubstr("<a href=\"#example-11-1\">view</a>"));
  EXPECT_THAT(worst, HasSubstr(">31</td>"));
  EXPECT_THAT(html, HasSubstr("<a href=\"#worst-objects\">"));
  EXPECT_EQ(CheckBalanced(html), "");
}

TEST(ExamplesDoc, RejectsAnythingButTheSchema) {
  auto doc = [](const std::string& example) {
    return R"({"schema": "rbpsim.examples", "schema_version": 1, "examples": [)" + example + "]}";
  };
  const std::string ok = R"({"file": "examples/a_1.png", "frame": 2, "instance": 3, "why": "fixed",
    "category": "mug", "rotation_deg": 1.5, "translation_cm": null})";
  const auto parsed = ParseExamplesJson(doc(ok), "x.json");
  ASSERT_EQ(parsed.size(), 1u);
  EXPECT_EQ(parsed[0].frame, 2);
  EXPECT_EQ(*parsed[0].rotation_deg, 1.5);
  EXPECT_FALSE(parsed[0].translation_cm.has_value());
  auto error = [&](const std::string& text) {
    try {
      ParseExamplesJson(text, "x.json");
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  auto with = [&](const std::string& from, const std::string& to) {
    std::string t = ok;
    t.replace(t.find(from), from.size(), to);
    return doc(t);
  };
  EXPECT_THAT(error("{"), HasSubstr("x.json: malformed JSON"));
  EXPECT_THAT(error(R"({"schema": "other"})"), HasSubstr("not an rbpsim.examples"));
  // A number beyond double is nlohmann's out_of_range, not a parse_error.
  EXPECT_THAT(error(with("1.5", "1e309")), HasSubstr("x.json: malformed JSON"));
  EXPECT_THAT(error(with("examples/a_1.png", "../../etc/passwd.png")),
              HasSubstr("examples[0]: \"file\""));
  EXPECT_THAT(error(with("examples/a_1.png", "examples/a b.png")), HasSubstr("\"file\""));
  EXPECT_THAT(error(with("examples/a_1.png", "examples/x.svg")), HasSubstr("\"file\""));
  EXPECT_THAT(error(with("\"frame\": 2", "\"frame\": -1")), HasSubstr("\"frame\" must be >= 0"));
  EXPECT_THAT(error(with("\"frame\": 2", "\"frame\": 2.5")),
              HasSubstr("\"frame\" must be an integer"));
  EXPECT_THAT(error(with("\"fixed\"", "\"best\"")), HasSubstr("\"why\""));
  EXPECT_THAT(error(with("1.5", "\"big\"")), HasSubstr("\"rotation_deg\""));
  EXPECT_THAT(error(with(", \"translation_cm\": null", "")),
              HasSubstr("missing \"translation_cm\""));
}

TEST(HtmlReport, OneSvgPerSweepAxisInSuiteOrder) {
  const auto records = SweepRecords();
  const json metrics = SweepMetrics(records);
  const std::string html = BuildHtmlReport(metrics, "metrics.json", &records);
  // Two axes, then the AP-curve figure and the error CDFs.
  EXPECT_EQ(Count(html, "<svg "), 4);
  EXPECT_EQ(Count(html, "</svg>"), 4);
  EXPECT_EQ(Count(html, "class=\"axis-block\""), 2);
  const size_t noise = html.find("id=\"axis-noise_level\"");
  const size_t occlusion = html.find("id=\"axis-occlusion\"");
  ASSERT_NE(noise, std::string::npos);
  ASSERT_NE(occlusion, std::string::npos);
  EXPECT_LT(noise, occlusion);  // suite order (noise_level's frames come first)
  for (size_t axis : {noise, occlusion}) {
    const size_t svg = html.find("<svg ", axis);
    const std::string figure = html.substr(svg, html.find("</svg>", svg) - svg);
    EXPECT_EQ(Count(figure, "class=\"panel\""), 3);  // IoU50, 5deg5cm, 10deg10cm
    // Per panel: camera, mug and the mean, each a line (3 points -> one polyline).
    EXPECT_EQ(Count(figure, "<polyline"), 9);
    EXPECT_THAT(figure, HasSubstr(">mean over classes</text>"));
  }
  // Factor values in the suite's order, not sorted as text or by value.
  const std::string noise_table = Table(html, "axis", 0);
  EXPECT_LT(noise_table.find(">2</td>"), noise_table.find(">10</td>"));
  const std::string occ_table = Table(html, "axis", 1);
  const size_t none = occ_table.find(">none</td>");
  const size_t high = occ_table.find(">0.7–0.9</td>");
  const size_t low = occ_table.find(">0.3–0.5</td>");
  ASSERT_NE(low, std::string::npos);
  EXPECT_LT(none, high);
  EXPECT_LT(high, low);
  // The 5deg5cm of the noise_level=10 cell is in its row.
  const double ap =
      metrics["per_cell"]["axis=noise_level,noise_level=10"]["overall"]["percent"]["5deg5cm"]
          .get<double>();
  const size_t row = noise_table.find(">10</td>");
  EXPECT_THAT(noise_table.substr(row, noise_table.find("</tr>", row) - row), HasSubstr(Cell(ap)));
}

TEST(HtmlReport, WithoutRecordsOrdersByValueAndSkipsDistributions) {
  const json metrics = SweepMetrics(SweepRecords());
  const std::string html = BuildHtmlReport(metrics, "metrics.json", nullptr);
  EXPECT_EQ(Count(html, "<svg "), 3);
  EXPECT_THAT(html, Not(HasSubstr("id=\"distributions\"")));
  EXPECT_THAT(html, HasSubstr("records.jsonl absent or empty"));
  const std::string occ_table = Table(html, "axis", 1);
  EXPECT_LT(occ_table.find(">none</td>"), occ_table.find(">0.3–0.5</td>"));
  EXPECT_LT(occ_table.find(">0.3–0.5</td>"), occ_table.find(">0.7–0.9</td>"));
  EXPECT_EQ(CheckBalanced(html), "");
}

TEST(HtmlReport, EscapesEveryTextFromTheFiles) {
  auto records = SweepRecords();
  json metrics = SweepMetrics(records);
  metrics["run"]["estimator"] = "icp\" onload=\"x";
  const std::string html = BuildHtmlReport(metrics, "metrics.json", &records);
  EXPECT_THAT(html, Not(HasSubstr("<script")));
  EXPECT_THAT(html, Not(HasSubstr("<b>")));
  EXPECT_THAT(html, Not(HasSubstr("\" onload=\"")));
  EXPECT_THAT(html, HasSubstr("&lt;script&gt;alert(&#39;x&#39;)&lt;/script&gt;&amp;co"));
  EXPECT_THAT(html, HasSubstr("&lt;b&gt;too few points&lt;/b&gt;"));  // failure reason
  EXPECT_THAT(html, HasSubstr("icp&quot; onload=&quot;x"));
}

TEST(HtmlReport, WellFormedTagsAndNoScriptsOrNetwork) {
  const auto records = SweepRecords();
  const std::string html = BuildHtmlReport(SweepMetrics(records), "metrics.json", &records);
  EXPECT_EQ(CheckBalanced(html), "");
  EXPECT_EQ(Count(html, "<table"), Count(html, "</table>"));
  EXPECT_THAT(html, Not(HasSubstr("<script")));
  EXPECT_THAT(html, Not(HasSubstr("http://www.example")));
  EXPECT_EQ(Count(html, "http"), 4);  // only the SVG namespace URI, once per <svg>
  // The checker itself catches a misnested page.
  EXPECT_NE(CheckBalanced("<table><tr><td></tr></table>"), "");
  EXPECT_NE(CheckBalanced("<svg><g></svg>"), "");
}

TEST(HtmlReport, GridSweepAveragesTheCellsOfEachValue) {
  // A 2 x 2 grid (no "axis" factor): noise_level {0, 2} x family {train, heldout}.
  auto records = SweepRecords();
  for (auto& r : records) {
    const int cell = r.frame / 3;  // 4 cells of 3 frames
    r.factors = {{"noise_level", cell < 2 ? "0" : "2"}, {"family", cell % 2 ? "heldout" : "train"}};
  }
  const json metrics = SweepMetrics(records);
  ASSERT_EQ(metrics["per_cell"].size(), 4u);
  const std::string html = BuildHtmlReport(metrics, "metrics.json", &records);
  EXPECT_EQ(Count(html, "class=\"axis-block\""), 2);
  EXPECT_THAT(html, HasSubstr("unweighted mean over the 2 sweep cells"));
  // noise_level = 2: the mean of its two cells' 10deg10cm.
  const auto& cells = metrics["per_cell"];
  const double mean =
      0.5 *
      (cells["family=train,noise_level=2"]["overall"]["percent"]["10deg10cm"].get<double>() +
       cells["family=heldout,noise_level=2"]["overall"]["percent"]["10deg10cm"].get<double>());
  std::string noise_table;
  for (int i = 0; i < 2; ++i)
    if (Table(html, "axis", i).find(">noise_level</th>") != std::string::npos)
      noise_table = Table(html, "axis", i);
  const size_t row = noise_table.find(">2</td>");
  ASSERT_NE(row, std::string::npos);
  EXPECT_THAT(noise_table.substr(row, noise_table.find("</tr>", row) - row), HasSubstr(Cell(mean)));
  // Objects are summed over the cells: 3 frames x 2 objects x 2 cells.
  EXPECT_THAT(noise_table.substr(row), HasSubstr(">2</td><td class=\"num\">12</td>"));
  EXPECT_EQ(CheckBalanced(html), "");
}

TEST(HtmlReport, NoSweepNoCurves) {
  auto records = SweepRecords();
  for (auto& r : records) r.factors.clear();
  json metrics = SweepMetrics(records);
  metrics["overall"].erase("curves");
  const std::string html = BuildHtmlReport(metrics, "metrics.json", &records);
  EXPECT_EQ(Count(html, "<svg "), 1);  // the error CDFs only
  EXPECT_THAT(html, HasSubstr("no sweep axes"));
  EXPECT_EQ(CheckBalanced(html), "");
}

TEST(HtmlReport, MalformedMetricsNameTheFieldAndFile) {
  const auto records = SweepRecords();
  const json good = SweepMetrics(records);
  auto message = [&](json doc) {
    try {
      BuildHtmlReport(doc, "run/metrics.json", &records);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  json doc = good;
  doc["overall"]["percent"].erase("IoU50");
  EXPECT_EQ(message(doc), "run/metrics.json: overall.percent.IoU50: missing");
  doc = good;
  doc["per_class"]["mug"]["counts"]["objects"] = "many";
  EXPECT_EQ(message(doc), "run/metrics.json: per_class.mug.counts.objects: must be a number");
  // Counts are whole numbers, failures at most objects: the report's Wilson
  // intervals took failures > objects for a broken invariant and aborted
  // (found by fuzz_eval_folder).
  doc = good;
  doc["overall"]["counts"]["failures"] = doc["overall"]["counts"]["objects"].get<double>() + 1;
  EXPECT_EQ(message(doc),
            "run/metrics.json: overall.counts: predictions and failures must not exceed objects");
  for (const json& bad : {json(-1), json(2.5), json(1e300)}) {
    doc = good;
    doc["overall"]["counts"]["failures"] = bad;
    EXPECT_EQ(message(doc),
              "run/metrics.json: overall.counts.failures: must be a whole number >= 0")
        << bad.dump();
  }
  doc = good;
  doc["run"].erase("suite");
  EXPECT_EQ(message(doc), "run/metrics.json: run.suite: missing");
  doc = good;
  doc["overall"]["curves"]["ap_degree"].erase(0);
  EXPECT_THAT(message(doc), HasSubstr("overall.curves.ap_degree: has 61 values but grids.degree"));
  doc = good;
  doc["per_cell"]["axis=occlusion,occlusion=none"]["factors"]["occlusion"] = 3;
  EXPECT_THAT(message(doc), HasSubstr("per_cell.axis=occlusion,occlusion=none.factors.occlusion"));
  EXPECT_THAT(message(json::array()), HasSubstr("(top level): must be an object"));
}

TEST(HtmlReport, OptionsCheck) {
  HtmlReportOptions o;
  o.sweep_metrics = {"IoU50", "7deg"};
  EXPECT_THROW(o.Check(), InputError);
  o.sweep_metrics = {};
  EXPECT_THROW(o.Check(), InputError);
  o.sweep_metrics = {"IoU75_true"};
  o.rotation_cdf_max_deg = -1;
  EXPECT_THROW(o.Check(), InputError);
  o.rotation_cdf_max_deg = 20;
  EXPECT_NO_THROW(o.Check());
}

fs::path FreshDir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("rbpsim_html_report_test_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

std::string WriteError(const fs::path& dir) {
  try {
    WriteHtmlReport(dir, dir / "index.html");
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

TEST(HtmlReport, WritesIndexFromRunFolder) {
  const fs::path dir = FreshDir("ok");
  const auto records = SweepRecords();
  WriteRecordsJsonl(dir / "records.jsonl", records);
  WriteFileAtomic(dir / "metrics.json", SweepMetrics(records).dump());
  WriteHtmlReport(dir, dir / "index.html");
  const std::string html = ReadFile(dir / "index.html");
  EXPECT_EQ(html,
            BuildHtmlReport(SweepMetrics(records), (dir / "metrics.json").string(), &records));
  EXPECT_EQ(Count(html, "<svg "), 4);
  // Without records.jsonl the page is still written, without distributions.
  fs::remove(dir / "records.jsonl");
  WriteHtmlReport(dir, dir / "index.html");
  EXPECT_EQ(Count(ReadFile(dir / "index.html"), "<svg "), 3);
  fs::remove_all(dir);
}

TEST(HtmlReport, BadRunFoldersNameTheFileAndWriteNothing) {
  const auto records = SweepRecords();
  {
    const fs::path dir = FreshDir("missing");
    EXPECT_THAT(WriteError(dir), HasSubstr((dir / "metrics.json").string() + ": missing"));
    EXPECT_FALSE(fs::exists(dir / "index.html"));
  }
  {
    const fs::path dir = FreshDir("malformed");
    WriteFileAtomic(dir / "metrics.json", "{\"schema\": \"rbpsim.metrics\", ");
    EXPECT_THAT(WriteError(dir), HasSubstr((dir / "metrics.json").string() + ": malformed JSON"));
    EXPECT_FALSE(fs::exists(dir / "index.html"));
  }
  {
    const fs::path dir = FreshDir("fields");
    json doc = SweepMetrics(records);
    doc["overall"].erase("errors");
    WriteFileAtomic(dir / "metrics.json", doc.dump());
    EXPECT_EQ(WriteError(dir), (dir / "metrics.json").string() + ": overall.errors: missing");
    EXPECT_FALSE(fs::exists(dir / "index.html"));
  }
  {
    const fs::path dir = FreshDir("records");
    WriteFileAtomic(dir / "metrics.json", SweepMetrics(records).dump());
    WriteFileAtomic(dir / "records.jsonl", RecordToJson(records[0]).dump() + "\n{\"frame\": 1}\n");
    EXPECT_THAT(WriteError(dir), HasSubstr((dir / "records.jsonl").string() + ":2"));
    EXPECT_FALSE(fs::exists(dir / "index.html"));
  }
}

TEST(SvgPlot, HelpersEscapeFormatAndTick) {
  EXPECT_EQ(EscapeXml("a<b>&\"c'"), "a&lt;b&gt;&amp;&quot;c&#39;");
  EXPECT_EQ(FormatValue(2.0), "2");
  EXPECT_EQ(FormatValue(0.5), "0.5");
  EXPECT_EQ(FormatValue(12.345, 2), "12.35");
  EXPECT_EQ(FormatValue(-0.0001, 2), "0");
  EXPECT_EQ(NiceTicks(0, 100), (std::vector<double>{0, 20, 40, 60, 80, 100}));
  EXPECT_EQ(NiceTicks(0, 4.2), (std::vector<double>{0, 1, 2, 3, 4, 5}));
  const std::vector<double> t = NiceTicks(0.13, 0.87, 4);
  EXPECT_LE(t.front(), 0.13);
  EXPECT_GE(t.back(), 0.87);
  EXPECT_NEAR(t[1] - t[0], 0.2, 1e-12);  // 0.74 / 4 = 0.185 -> step 0.2
}

TEST(SvgPlot, PointsMapToThePlotRectangle) {
  PlotPanel panel;
  panel.title = "t";
  panel.x.min = 0;
  panel.x.max = 10;
  panel.y.min = 0;
  panel.y.max = 100;
  PlotSeries s;
  s.x = {0, 10};
  s.y = {0, 100};
  s.markers = false;
  panel.series = {s};
  PlotLayout layout;
  layout.panel_width = 400;
  layout.panel_height = 270;
  const std::string svg = PlotSvg({panel}, "label", layout);
  // Margins left 54, right 16, top 30, bottom 46: (0, 0) is the lower left corner.
  EXPECT_THAT(svg, HasSubstr("points=\"54.0,224.0 384.0,30.0\""));
  EXPECT_EQ(CheckBalanced(svg), "");
}

}  // namespace
}  // namespace rbpsim::report
