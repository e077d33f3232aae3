#pragma once
// Tests whose estimators are Python programs (exec: children, torchscript:
// models) run them with Debian's /usr/bin/python3 and skip without it (or
// without the module they import: numpy from python3-numpy, torch from
// python3-torch).

#include <cstdlib>
#include <string>

namespace rbpsim::testing {

/// Whether /usr/bin/python3 can import `module` ("json": whether it runs at all).
inline bool PythonHas(const std::string& module) {
  return std::system(("/usr/bin/python3 -c 'import " + module + "' >/dev/null 2>&1").c_str()) == 0;
}

}  // namespace rbpsim::testing
