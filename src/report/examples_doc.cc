#include "report/examples_doc.h"

#include <fmt/format.h>

#include <cctype>
#include <cmath>
#include <nlohmann/json.hpp>

#include "core/error.h"

namespace rbpsim::report {
namespace {

using json = nlohmann::json;

const json& Field(const json& j, const char* key, const std::string& where) {
  if (!j.is_object() || !j.contains(key)) ThrowInputError("{}: missing \"{}\"", where, key);
  return j.at(key);
}

bool SafeName(const std::string& file) {
  const std::string prefix = "examples/", suffix = ".png";
  if (file.size() <= prefix.size() + suffix.size() || file.rfind(prefix, 0) != 0 ||
      file.compare(file.size() - suffix.size(), suffix.size(), suffix) != 0)
    return false;
  for (size_t i = prefix.size(); i < file.size() - suffix.size(); ++i) {
    const char c = file[i];
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-')) return false;
  }
  return true;
}

std::optional<double> OptionalNumber(const json& j, const char* key, const std::string& where) {
  const json& v = Field(j, key, where);
  if (v.is_null()) return std::nullopt;
  if (!v.is_number() || !std::isfinite(v.get<double>()))
    ThrowInputError("{}: \"{}\" must be a finite number or null", where, key);
  return v.get<double>();
}

}  // namespace

std::vector<ExampleRef> ParseExamplesJson(const std::string& text, const std::string& source) {
  json doc;
  try {
    doc = json::parse(text);
  } catch (const json::exception& e) {  // parse_error, or out_of_range: "1e309"
    ThrowInputError("{}: malformed JSON ({})", source, e.what());
  }
  if (!doc.is_object() || !doc.contains("schema") || doc["schema"] != "rbpsim.examples")
    ThrowInputError("{}: not an rbpsim.examples document", source);
  if (!doc.contains("schema_version") || doc["schema_version"] != 1)
    ThrowInputError("{}: schema_version must be 1", source);
  const json& list = Field(doc, "examples", source);
  if (!list.is_array()) ThrowInputError("{}: \"examples\" must be a list", source);
  std::vector<ExampleRef> out;
  for (size_t i = 0; i < list.size(); ++i) {
    const std::string where = fmt::format("{}: examples[{}]", source, i);
    const json& j = list[i];
    ExampleRef e;
    const json& file = Field(j, "file", where);
    if (!file.is_string() || !SafeName(file.get<std::string>()))
      ThrowInputError("{}: \"file\" must be examples/<name>.png (letters, digits, _ or -)", where);
    e.file = file.get<std::string>();
    for (auto [key, value] : {std::pair{"frame", &e.frame}, std::pair{"instance", &e.instance}}) {
      const json& v = Field(j, key, where);
      if (!v.is_number_integer() || v.get<int64_t>() < -1 || v.get<int64_t>() > (1 << 30))
        ThrowInputError("{}: \"{}\" must be an integer >= -1", where, key);
      *value = v.get<int>();
    }
    if (e.frame < 0) ThrowInputError("{}: \"frame\" must be >= 0", where);
    const json& why = Field(j, "why", where);
    if (!why.is_string() ||
        (why != "fixed" && why != "worst rotation" && why != "worst translation"))
      ThrowInputError("{}: \"why\" must be fixed, worst rotation or worst translation", where);
    e.why = why.get<std::string>();
    const json& category = Field(j, "category", where);
    if (!category.is_null() && !category.is_string())
      ThrowInputError("{}: \"category\" must be a string or null", where);
    if (category.is_string()) e.category = category.get<std::string>();
    e.rotation_deg = OptionalNumber(j, "rotation_deg", where);
    e.translation_cm = OptionalNumber(j, "translation_cm", where);
    out.push_back(std::move(e));
  }
  return out;
}

std::vector<ExampleRef> ReadExamples(const fs::path& dir) {
  const fs::path path = dir / "examples.json";
  std::error_code ec;
  if (!fs::exists(path, ec)) return {};
  return ParseExamplesJson(ReadFile(path), path.string());
}

}  // namespace rbpsim::report
