#include "report/records_io.h"

#include <fmt/format.h>

#include <cmath>
#include <set>
#include <sstream>

#include "core/error.h"

namespace rbpsim::report {
namespace {

using json = nlohmann::json;

json BoxToJson(const Box9D& box) {
  json r = json::array();
  for (int i = 0; i < 3; ++i)
    for (int k = 0; k < 3; ++k) r.push_back(box.camera_from_object.R(i, k));
  const Vec3d& t = box.camera_from_object.t;
  return {
      {"R", r}, {"t", {t.x(), t.y(), t.z()}}, {"s", {box.size.x(), box.size.y(), box.size.z()}}};
}

const json& Field(const json& j, const char* key, const std::string& where) {
  if (!j.is_object() || !j.contains(key)) ThrowInputError("{}: missing field \"{}\"", where, key);
  return j.at(key);
}

template <typename T>
T Get(const json& j, const char* key, const std::string& where) {
  const json& v = Field(j, key, where);
  try {
    return v.get<T>();
  } catch (const json::exception&) {
    ThrowInputError("{}: field \"{}\" has the wrong type ({})", where, key, v.type_name());
  }
}

std::vector<double> Numbers(const json& j, const char* key, size_t count,
                            const std::string& where) {
  const json& v = Field(j, key, where);
  if (!v.is_array() || v.size() != count)
    ThrowInputError("{}: field \"{}\" must be an array of {} numbers", where, key, count);
  std::vector<double> out;
  for (const json& x : v) {
    if (!x.is_number()) ThrowInputError("{}: field \"{}\" must hold numbers", where, key);
    out.push_back(x.get<double>());
  }
  return out;
}

Box9D BoxFromJson(const json& j, const std::string& where) {
  const auto R = Numbers(j, "R", 9, where), t = Numbers(j, "t", 3, where),
             s = Numbers(j, "s", 3, where);
  Box9D box;
  for (int i = 0; i < 9; ++i) box.camera_from_object.R(i / 3, i % 3) = R[i];
  box.camera_from_object.t = Vec3d(t[0], t[1], t[2]);
  box.size = Vec3d(s[0], s[1], s[2]);
  if (!box.camera_from_object.IsFinite() || !box.size.allFinite() || (box.size.array() <= 0).any())
    ThrowInputError("{}: box must be finite with positive size", where);
  // A rotation, as every writer stores it (to ~1e-15): the IoU's polyhedron
  // clipping assumes a box, and a sheared one overflowed its face buffers
  // (fuzz_shard, CHECK in box_iou.cc's Clip).
  const Mat3d& rot = box.camera_from_object.R;
  if ((rot.transpose() * rot - Mat3d::Identity()).cwiseAbs().maxCoeff() > 1e-6 ||
      rot.determinant() <= 0)
    ThrowInputError("{}: R must be a rotation matrix (orthonormal, determinant +1)", where);
  return box;
}

std::string CsvField(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

std::string Num(double x) { return fmt::format("{}", x); }

}  // namespace

json RecordToJson(const eval::Record& r) {
  json j = {{"suite", r.suite},       {"frame", r.frame},
            {"instance", r.instance}, {"category", std::string(CategoryName(r.category))},
            {"score", r.score},       {"handle_visible", r.handle_visible},
            {"factors", r.factors},   {"gt", BoxToJson(r.gt)}};
  j["latency_ms"] = std::isfinite(r.latency_ms) ? json(r.latency_ms) : json(nullptr);
  if (r.has_prediction) {
    const eval::ObjectErrors& e = r.errors;
    j["pred"] = BoxToJson(r.pred);
    j["failure"] = nullptr;
    j["errors"] = {{"rotation_deg", e.rotation_deg},
                   {"translation_cm", e.translation_cm},
                   {"size_rel", {e.size_rel.x(), e.size_rel.y(), e.size_rel.z()}},
                   {"iou_legacy", e.iou_legacy},
                   {"iou_true", e.iou_true}};
  } else {
    j["pred"] = nullptr;
    j["failure"] = r.failure;
    j["errors"] = nullptr;
  }
  return j;
}

eval::Record RecordFromJson(const json& j, const std::string& where) {
  if (!j.is_object()) ThrowInputError("{}: a record must be a JSON object", where);
  eval::Record r;
  r.suite = Get<std::string>(j, "suite", where);
  r.frame = Get<int>(j, "frame", where);
  r.instance = Get<int>(j, "instance", where);
  try {
    r.category = ParseCategory(Get<std::string>(j, "category", where));
  } catch (const InputError& e) {
    ThrowInputError("{}: {}", where, e.what());
  }
  r.score = Get<double>(j, "score", where);
  r.handle_visible = Get<bool>(j, "handle_visible", where);
  if (j.contains("factors"))
    r.factors = Get<std::map<std::string, std::string>>(j, "factors", where);
  r.gt = BoxFromJson(Field(j, "gt", where), where + ": gt");
  // Optional (files before the field have none); null = not measured.
  if (j.contains("latency_ms") && !j.at("latency_ms").is_null()) {
    r.latency_ms = Get<double>(j, "latency_ms", where);
    if (!std::isfinite(r.latency_ms) || r.latency_ms < 0)
      ThrowInputError("{}: field \"latency_ms\" must be a non-negative number or null", where);
  }
  const json& pred = Field(j, "pred", where);
  if (pred.is_null()) {
    const json& failure = Field(j, "failure", where);
    r.failure = failure.is_string() ? failure.get<std::string>() : "no estimate";
  } else {
    r.has_prediction = true;
    r.pred = BoxFromJson(pred, where + ": pred");
    r.errors = eval::ComputeErrors(r.pred, r.gt, r.category, r.handle_visible);
  }
  return r;
}

void WriteRecordsJsonl(const fs::path& path, const std::vector<eval::Record>& records) {
  std::string text;
  for (const eval::Record& r : records) text += RecordToJson(r).dump() + "\n";
  WriteFileAtomic(path, text);
}

std::vector<eval::Record> ReadRecordsJsonl(const fs::path& path) {
  std::istringstream in(ReadFile(path));
  std::vector<eval::Record> records;
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    const std::string where = fmt::format("{}:{}", path.string(), number);
    json j;
    try {
      j = json::parse(line);
    } catch (const json::exception& e) {  // parse_error, or out_of_range: "1e309"
      ThrowInputError("{}: malformed JSON ({})", where, e.what());
    }
    records.push_back(RecordFromJson(j, where));
  }
  return records;
}

std::string RecordsCsv(const std::vector<eval::Record>& records) {
  std::set<std::string> factor_names;
  for (const eval::Record& r : records)
    for (const auto& [name, value] : r.factors) factor_names.insert(name);
  std::string out = "suite,frame,instance,category,score,handle_visible,has_prediction,failure";
  for (const char* box : {"gt", "pred"}) {
    for (int i = 0; i < 9; ++i) out += fmt::format(",{}_R{}{}", box, i / 3, i % 3);
    out += fmt::format(",{0}_tx,{0}_ty,{0}_tz,{0}_sx,{0}_sy,{0}_sz", box);
  }
  out +=
      ",rotation_deg,translation_cm,size_rel_x,size_rel_y,size_rel_z,size_rel_mean,iou_legacy,"
      "iou_true";
  for (const std::string& name : factor_names) out += "," + CsvField("factor." + name);
  out += ",latency_ms\n";  // last: the one measured column (it differs between runs)
  auto box_fields = [](const Box9D& b, bool present) {
    std::string s;
    for (int i = 0; i < 9; ++i)
      s += "," + (present ? Num(b.camera_from_object.R(i / 3, i % 3)) : "");
    for (int i = 0; i < 3; ++i) s += "," + (present ? Num(b.camera_from_object.t[i]) : "");
    for (int i = 0; i < 3; ++i) s += "," + (present ? Num(b.size[i]) : "");
    return s;
  };
  for (const eval::Record& r : records) {
    out += fmt::format("{},{},{},{},{},{},{},{}", CsvField(r.suite), r.frame, r.instance,
                       CategoryName(r.category), Num(r.score), r.handle_visible ? 1 : 0,
                       r.has_prediction ? 1 : 0, CsvField(r.failure));
    out += box_fields(r.gt, true) + box_fields(r.pred, r.has_prediction);
    const eval::ObjectErrors& e = r.errors;
    if (r.has_prediction) {
      out += fmt::format(",{},{},{},{},{},{},{},{}", Num(e.rotation_deg), Num(e.translation_cm),
                         Num(e.size_rel.x()), Num(e.size_rel.y()), Num(e.size_rel.z()),
                         Num(e.SizeRelMean()), Num(e.iou_legacy), Num(e.iou_true));
    } else {
      out += ",,,,,,,,";
    }
    for (const std::string& name : factor_names) {
      const auto it = r.factors.find(name);
      out += "," + (it == r.factors.end() ? std::string() : CsvField(it->second));
    }
    out += "," + (std::isfinite(r.latency_ms) ? Num(r.latency_ms) : std::string()) + "\n";
  }
  return out;
}

void WriteRecordsCsv(const fs::path& path, const std::vector<eval::Record>& records) {
  WriteFileAtomic(path, RecordsCsv(records));
}

}  // namespace rbpsim::report
