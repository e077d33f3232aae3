#include "scene/yaml_reader.h"

#include <fmt/format.h>

#include <cmath>
#include <limits>

#include "core/error.h"

namespace rbpsim::scene {
namespace {

const char* TypeName(const YAML::Node& node) {
  switch (node.Type()) {
    case YAML::NodeType::Null:
      return "null";
    case YAML::NodeType::Scalar:
      return "a scalar";
    case YAML::NodeType::Sequence:
      return "a list";
    case YAML::NodeType::Map:
      return "a map";
    default:
      return "nothing";
  }
}

}  // namespace

std::string YamlWhere(const std::string& file, const YAML::Node& node) {
  if (!node.IsDefined()) return file;
  const YAML::Mark mark = node.Mark();
  if (mark.is_null()) return file;
  return fmt::format("{}:{}:{}", file, mark.line + 1, mark.column + 1);
}

void YamlFail(const std::string& file, const YAML::Node& node, const std::string& key,
              const std::string& what) {
  throw InputError(fmt::format("{}: {}: {}", YamlWhere(file, node), key, what));
}

double YamlDouble(const std::string& file, const YAML::Node& node, const std::string& key) {
  if (!node.IsScalar())
    YamlFail(file, node, key, fmt::format("expected a number, got {}", TypeName(node)));
  double value;
  try {
    value = node.as<double>();
  } catch (const YAML::Exception&) {
    YamlFail(file, node, key, fmt::format("expected a number, got \"{}\"", node.Scalar()));
  }
  if (!std::isfinite(value)) YamlFail(file, node, key, "expected a finite number");
  return value;
}

std::string YamlString(const std::string& file, const YAML::Node& node, const std::string& key) {
  if (!node.IsScalar())
    YamlFail(file, node, key, fmt::format("expected a string, got {}", TypeName(node)));
  return node.Scalar();
}

Range YamlRange(const std::string& file, const YAML::Node& node, const std::string& key, double min,
                double max) {
  Range r;
  if (node.IsScalar()) {
    r.lo = r.hi = YamlDouble(file, node, key);
  } else if (node.IsSequence() && node.size() == 2) {
    r.lo = YamlDouble(file, node[0], key);
    r.hi = YamlDouble(file, node[1], key);
  } else {
    YamlFail(file, node, key, fmt::format("expected [lo, hi] or a number, got {}", TypeName(node)));
  }
  if (r.lo > r.hi)
    YamlFail(file, node, key, fmt::format("range is reversed ([{}, {}]: lo > hi)", r.lo, r.hi));
  if (r.lo < min || r.hi > max)
    YamlFail(file, node, key,
             fmt::format("range [{}, {}] must lie within [{}, {}]", r.lo, r.hi, min, max));
  return r;
}

YamlMap::YamlMap(const YAML::Node& node, std::string file, std::string section)
    : node_(node), file_(std::move(file)), section_(std::move(section)) {
  if (node_.IsDefined() && !node_.IsNull() && !node_.IsMap()) {
    YamlFail(file_, node_, section_.empty() ? "document" : section_,
             fmt::format("expected a map, got {}", TypeName(node_)));
  }
}

std::string YamlMap::Key(const std::string& key) const {
  return section_.empty() ? key : section_ + "." + key;
}

void YamlMap::Fail(const std::string& key, const std::string& what) const {
  const YAML::Node& map = node_;
  const YAML::Node at = Has(key) ? map[key] : map;
  YamlFail(file_, at, Key(key), what);
}

bool YamlMap::Has(const std::string& key) const {
  const YAML::Node& map = node_;
  if (!map.IsDefined() || !map.IsMap()) return false;
  const YAML::Node value = map[key];
  return value.IsDefined() && !value.IsNull();
}

YAML::Node YamlMap::Get(const std::string& key) {
  read_.insert(key);
  // Missing keys give an invalid ("zombie") node that throws on most calls;
  // hand out a valid undefined node instead.
  if (!Has(key)) return YAML::Node(YAML::NodeType::Undefined);
  const YAML::Node& map = node_;  // const access never inserts the key
  return map[key];
}

YamlMap YamlMap::Map(const std::string& key) { return YamlMap(Get(key), file_, Key(key)); }

double YamlMap::Double(const std::string& key, double fallback, double lo, double hi) {
  if (!Has(key)) {
    read_.insert(key);
    return fallback;
  }
  const YAML::Node n = Get(key);
  const double value = YamlDouble(file_, n, Key(key));
  if (value < lo || value > hi)
    YamlFail(file_, n, Key(key), fmt::format("{} is out of range [{}, {}]", value, lo, hi));
  return value;
}

int YamlMap::Int(const std::string& key, int fallback, int lo, int hi) {
  if (!Has(key)) {
    read_.insert(key);
    return fallback;
  }
  const YAML::Node n = Get(key);
  if (!n.IsScalar())
    YamlFail(file_, n, Key(key), fmt::format("expected an integer, got {}", TypeName(n)));
  long long value;
  try {
    value = n.as<long long>();
  } catch (const YAML::Exception&) {
    YamlFail(file_, n, Key(key), fmt::format("expected an integer, got \"{}\"", n.Scalar()));
  }
  if (value < lo || value > hi)
    YamlFail(file_, n, Key(key), fmt::format("{} is out of range [{}, {}]", value, lo, hi));
  return static_cast<int>(value);
}

uint64_t YamlMap::U64(const std::string& key, uint64_t fallback) {
  if (!Has(key)) {
    read_.insert(key);
    return fallback;
  }
  const YAML::Node n = Get(key);
  try {
    if (n.IsScalar() && !n.Scalar().empty() && n.Scalar()[0] != '-') return n.as<uint64_t>();
  } catch (const YAML::Exception&) {
  }
  YamlFail(file_, n, Key(key), "expected a non-negative integer");
}

bool YamlMap::Bool(const std::string& key, bool fallback) {
  if (!Has(key)) {
    read_.insert(key);
    return fallback;
  }
  const YAML::Node n = Get(key);
  try {
    if (n.IsScalar()) return n.as<bool>();
  } catch (const YAML::Exception&) {
  }
  YamlFail(file_, n, Key(key), "expected true or false");
}

std::string YamlMap::String(const std::string& key, const std::string& fallback,
                            const std::vector<std::string>& allowed) {
  if (!Has(key)) {
    read_.insert(key);
    return fallback;
  }
  const YAML::Node n = Get(key);
  const std::string value = YamlString(file_, n, Key(key));
  if (!allowed.empty()) {
    bool ok = false;
    for (const auto& a : allowed) ok |= a == value;
    if (!ok)
      YamlFail(file_, n, Key(key),
               fmt::format("unknown value \"{}\" (expected one of: {})", value,
                           fmt::join(allowed, ", ")));
  }
  return value;
}

Range YamlMap::RangeOf(const std::string& key, Range fallback, double min, double max) {
  if (!Has(key)) {
    read_.insert(key);
    return fallback;
  }
  return YamlRange(file_, Get(key), Key(key), min, max);
}

IntRange YamlMap::IntRangeOf(const std::string& key, IntRange fallback, int min, int max) {
  if (!Has(key)) {
    read_.insert(key);
    return fallback;
  }
  const YAML::Node n = Get(key);
  const Range r = YamlRange(file_, n, Key(key), min, max);
  if (r.lo != std::floor(r.lo) || r.hi != std::floor(r.hi))
    YamlFail(file_, n, Key(key), "expected integers");
  return {static_cast<int>(r.lo), static_cast<int>(r.hi)};
}

std::vector<double> YamlMap::Doubles(const std::string& key, size_t min_count, size_t max_count) {
  const YAML::Node n = Get(key);
  if (!n.IsSequence() || n.size() < min_count || n.size() > max_count)
    YamlFail(file_, n.IsDefined() ? n : node_, Key(key),
             fmt::format("expected a list of {} to {} numbers", min_count, max_count));
  std::vector<double> out;
  for (const auto& item : n) out.push_back(YamlDouble(file_, item, Key(key)));
  return out;
}

void YamlMap::Finish() const {
  if (!node_.IsDefined() || !node_.IsMap()) return;
  std::vector<std::string> known(read_.begin(), read_.end());
  for (const auto& item : node_) {
    const std::string key = item.first.Scalar();
    if (read_.count(key)) continue;
    YamlFail(file_, item.first, Key(key),
             fmt::format("unknown key \"{}\" (known here: {})", key, fmt::join(known, ", ")));
  }
}

}  // namespace rbpsim::scene
