#pragma once
// Two error channels (style.md §6):
//  * InputError: bad user input (files, YAML, CLI, checkpoints, meshes). Thrown
//    with where and what ("scenes/x.yaml:14:3: unknown key \"radus\""), caught
//    once in main, exit code 2.
//  * RBPSIM_CHECK*: broken invariants (programming errors). They print both
//    operands and abort, so a bug is never mistaken for bad input.

#include <fmt/format.h>
#include <fmt/ostream.h>

#include <stdexcept>
#include <string>

namespace rbpsim {

/// Bad user input. The message names the file (and line/column or key) and
/// what is wrong with it.
class InputError : public std::runtime_error {
 public:
  explicit InputError(const std::string& what) : std::runtime_error(what) {}
};

/// Throws InputError with a fmt-formatted message.
template <typename... Args>
[[noreturn]] void ThrowInputError(fmt::format_string<Args...> format, Args&&... args) {
  throw InputError(fmt::format(format, std::forward<Args>(args)...));
}

namespace internal {
[[noreturn]] void CheckFailed(const char* file, int line, const std::string& message);
}  // namespace internal

}  // namespace rbpsim

#define RBPSIM_CHECK(cond)                                                                       \
  do {                                                                                           \
    if (!(cond)) ::rbpsim::internal::CheckFailed(__FILE__, __LINE__, "CHECK(" #cond ") failed"); \
  } while (0)

#define RBPSIM_CHECK_OP_IMPL(a, b, op)                                                         \
  do {                                                                                         \
    const auto& rbpsim_a_ = (a);                                                               \
    const auto& rbpsim_b_ = (b);                                                               \
    if (!(rbpsim_a_ op rbpsim_b_))                                                             \
      ::rbpsim::internal::CheckFailed(                                                         \
          __FILE__, __LINE__,                                                                  \
          fmt::format("CHECK({} " #op " {}) failed: {} vs {}", #a, #b, rbpsim_a_, rbpsim_b_)); \
  } while (0)

#define RBPSIM_CHECK_EQ(a, b) RBPSIM_CHECK_OP_IMPL(a, b, ==)
#define RBPSIM_CHECK_NE(a, b) RBPSIM_CHECK_OP_IMPL(a, b, !=)
#define RBPSIM_CHECK_LT(a, b) RBPSIM_CHECK_OP_IMPL(a, b, <)
#define RBPSIM_CHECK_LE(a, b) RBPSIM_CHECK_OP_IMPL(a, b, <=)
#define RBPSIM_CHECK_GT(a, b) RBPSIM_CHECK_OP_IMPL(a, b, >)
#define RBPSIM_CHECK_GE(a, b) RBPSIM_CHECK_OP_IMPL(a, b, >=)
