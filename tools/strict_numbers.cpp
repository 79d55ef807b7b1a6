// The number checks CLI11 leaves out, added to every option of every command (commands.h).
#include "commands.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <string>

namespace prolit::cli {

namespace {

// "" when `s` is not a non-finite number; CLI11's own conversion reports text that is no number.
std::string finiteOrWhy(std::string& s) {
  const char* begin = s.c_str();
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(begin, &end);
  if (end == begin) return "";
  if (!std::isfinite(v)) return "not a finite number: " + s;
  return "";
}

std::string notNegative(std::string& s) {
  const size_t first = s.find_first_not_of(" \t");
  if (first != std::string::npos && s[first] == '-') return "must not be negative: " + s;
  return "";
}

// CLI11 reads "6.5" or "1e12" into an integer by way of a double, and then reports a range error:
// an integer option takes digits only (an optional sign first).
std::string plainInteger(std::string& s) {
  size_t i = s.find_first_not_of(" \t");
  if (i == std::string::npos) return "";
  if (s[i] == '+' || s[i] == '-') ++i;
  const size_t digits = s.find_first_not_of("0123456789", i);
  if (digits == i || (digits != std::string::npos && s.find_first_not_of(" \t", digits) != std::string::npos))
    return "not an integer: " + s;
  return "";
}

}  // namespace

void checkNumbersStrictly(CLI::App& app) {
  for (CLI::Option* opt : app.get_options()) {
    // The type name CLI11 shows: the bound variable's type, then ":" and each validator's description.
    const std::string type = opt->get_type_name();
    auto is = [&type](const std::string& t) { return type.rfind(t, 0) == 0 && (type.size() == t.size() || type[t.size()] == ':'); };
    if (is("FLOAT"))
      opt->check(CLI::Validator(finiteOrWhy, "", "finite"));
    else if (is("UINT")) {
      opt->check(CLI::Validator(notNegative, "", "unsigned"));
      opt->check(CLI::Validator(plainInteger, "", "integer"));
    } else if (is("INT")) {
      opt->check(CLI::Validator(plainInteger, "", "integer"));
    }
  }
  for (CLI::App* sub : app.get_subcommands([](CLI::App*) { return true; })) checkNumbersStrictly(*sub);
}

}  // namespace prolit::cli
