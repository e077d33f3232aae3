#pragma once
// examples.json of an eval folder (schema in harness/example_frames.h): the
// example frames the report shows. Read strictly: the file names must be
// examples/<letters, digits, _ or ->.png, so a page never links outside its folder.

#include <optional>
#include <string>
#include <vector>

#include "core/fs.h"

namespace rbpsim::report {

struct ExampleRef {
  std::string file;  ///< relative to the eval folder
  int frame = -1;
  int instance = -1;                   ///< -1 = the whole frame
  std::string why;                     ///< "fixed", "worst rotation", "worst translation"
  std::string category;                ///< empty when instance = -1
  std::optional<double> rotation_deg;  ///< of the object, when it has a prediction
  std::optional<double> translation_cm;
};

/// Parses examples.json text; throws InputError "source: what" when it is not
/// the schema (wrong types, unknown "why", a file name outside examples/).
std::vector<ExampleRef> ParseExamplesJson(const std::string& text, const std::string& source);

/// Reads dir/examples.json; an absent file gives no examples.
std::vector<ExampleRef> ReadExamples(const fs::path& dir);

}  // namespace rbpsim::report
