#pragma once
// Strict reading of YAML maps for scene suites (internal to src/scene).
// Every access names the key; every failure throws InputError as
// "file:line:column: section.key: what is wrong" (yaml-cpp marks are
// 0-based, messages are 1-based like compilers). Finish() rejects keys that
// nobody read, so a typo ("radus") never passes silently.

#include <yaml-cpp/yaml.h>

#include <set>
#include <string>
#include <vector>

#include "scene/suite.h"

namespace rbpsim::scene {

/// "file:line:col" of a node (or just "file" when the node has no mark).
std::string YamlWhere(const std::string& file, const YAML::Node& node);

/// Throws InputError "file:line:col: key: what".
[[noreturn]] void YamlFail(const std::string& file, const YAML::Node& node, const std::string& key,
                           const std::string& what);

class YamlMap {
 public:
  /// `node` must be a map (or null/undefined: an empty map); `section` prefixes keys
  /// in messages ("camera_pose" -> "camera_pose.distance").
  YamlMap(const YAML::Node& node, std::string file, std::string section);

  bool Has(const std::string& key) const;
  /// The raw node (marks the key as read); undefined when absent.
  YAML::Node Get(const std::string& key);
  /// A nested map.
  YamlMap Map(const std::string& key);

  double Double(const std::string& key, double fallback, double lo, double hi);
  int Int(const std::string& key, int fallback, int lo, int hi);
  uint64_t U64(const std::string& key, uint64_t fallback);
  bool Bool(const std::string& key, bool fallback);
  std::string String(const std::string& key, const std::string& fallback,
                     const std::vector<std::string>& allowed = {});
  /// [lo, hi] (or one number x meaning [x, x]) inside [min, max], lo <= hi.
  Range RangeOf(const std::string& key, Range fallback, double min, double max);
  IntRange IntRangeOf(const std::string& key, IntRange fallback, int min, int max);
  std::vector<double> Doubles(const std::string& key, size_t min_count, size_t max_count);

  /// Throws for every key that was never read.
  void Finish() const;

  const std::string& file() const { return file_; }
  const YAML::Node& node() const { return node_; }
  std::string Key(const std::string& key) const;  ///< "section.key"
  [[noreturn]] void Fail(const std::string& key, const std::string& what) const;

 private:
  YAML::Node node_;
  std::string file_;
  std::string section_;
  std::set<std::string> read_;
};

/// Scalar conversions with located errors.
double YamlDouble(const std::string& file, const YAML::Node& node, const std::string& key);
std::string YamlString(const std::string& file, const YAML::Node& node, const std::string& key);
/// Parses a [lo, hi] pair or a single number into a checked Range.
Range YamlRange(const std::string& file, const YAML::Node& node, const std::string& key, double min,
                double max);

}  // namespace rbpsim::scene
