#pragma once
// What the binary was built from, fixed at build time (build_info.cmake writes
// build_info.cc on every build and rewrites it only when the answer changes).

#include <string>

namespace rbpsim::harness {

/// `git describe --always --dirty --abbrev=12` of the source tree the binary was
/// built from, e.g. "d58e6c5a1b2c" or "d58e6c5a1b2c-dirty" (uncommitted changes
/// to tracked files); "unknown" when the tree is not a git checkout.
std::string BuildCommit();

}  // namespace rbpsim::harness
