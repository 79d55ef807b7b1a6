#pragma once
// Errors at I/O and parse boundaries are exceptions of type prolit::Error, caught in main(), where
// they end as one message naming the input and the problem plus a non-zero exit.
// Invariants inside the libraries use PROLIT_CHECK, which aborts with file, line and message.
#include <fmt/format.h>

#include <cstdio>
#include <cstdlib>
#include <stdexcept>
#include <string>

namespace prolit {

/// A user-facing error: `what()` is "<where>: <problem>", where `where` names the file (and line
/// or JSON key where known).
class Error : public std::runtime_error {
 public:
  Error(const std::string& where, const std::string& problem)
      : std::runtime_error(where.empty() ? problem : where + ": " + problem) {}
};

template <typename... Args>
[[noreturn]] void fail(const std::string& where, fmt::format_string<Args...> f, Args&&... args) {
  throw Error(where, fmt::format(f, std::forward<Args>(args)...));
}

[[noreturn]] inline void checkFailed(const char* file, int line, const char* expr, const std::string& msg) {
  std::fprintf(stderr, "prolit: internal check failed at %s:%d: %s %s\n", file, line, expr, msg.c_str());
  std::abort();
}

}  // namespace prolit

#define PROLIT_CHECK(expr, ...)                                                                 \
  do {                                                                                          \
    if (!(expr)) ::prolit::checkFailed(__FILE__, __LINE__, #expr, ::fmt::format("" __VA_ARGS__)); \
  } while (0)

// Hot-loop invariants (normalised directions, medium stack bounds): checked in Debug builds and
// where PROLIT_DEBUG_CHECKS is defined (the renderer in the sanitizer build CI runs), compiled out
// of optimised builds, where they would cost in every ray.
#if !defined(NDEBUG) || defined(PROLIT_DEBUG_CHECKS)
#define PROLIT_DEBUG_CHECK(expr, ...) PROLIT_CHECK(expr, __VA_ARGS__)
#else
#define PROLIT_DEBUG_CHECK(expr, ...) \
  do {                                \
  } while (0)
#endif
