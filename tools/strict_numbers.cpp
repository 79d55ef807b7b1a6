// The number checks CLI11 leaves out, added to every option of every command (commands.h).
#include "commands.h"

#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <functional>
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

// An integer option takes decimal digits only (an optional sign first, no leading zero): CLI11
// 2.1 reads integers with base 0, so "010" would be octal 8 and "0x10" 16, and it reports "6.5" or
// "1e12" as out of range rather than as no integer.
std::string plainInteger(std::string& s) {
  size_t i = s.find_first_not_of(" \t");
  if (i == std::string::npos) return "";
  if (s[i] == '+' || s[i] == '-') ++i;
  const size_t digits = s.find_first_not_of("0123456789", i);
  if (digits == i || (digits != std::string::npos && s.find_first_not_of(" \t", digits) != std::string::npos))
    return "not an integer: " + s;
  if (s[i] == '0' && i + 1 < s.size() && std::isdigit(static_cast<unsigned char>(s[i + 1])))
    return "not a decimal integer (no leading zeros: CLI11 would read it as octal): " + s;
  return "";
}

// Puts `first` before every validator `opt` already has (CLI11 runs them in the order added, and a
// range check would otherwise answer "not in range" for "1e999" or "6.5"), or adds it as the only
// one to an option that has none.
void checkFirst(CLI::Option* opt, const std::function<std::string(std::string&)>& first, const char* name) {
  int i = 0;
  for (;; ++i) {
    CLI::Validator* v = nullptr;
    try {
      v = opt->get_validator(i);
    } catch (const CLI::OptionNotFound&) {
      break;
    }
    const CLI::Validator theirs = *v;
    v->operation([first, theirs](std::string& value) {
      std::string why = first(value);
      return why.empty() ? theirs(value) : why;
    });
  }
  if (i == 0) opt->check(CLI::Validator(first, "", name));
}

std::string unsignedInteger(std::string& s) {
  std::string why = notNegative(s);
  return why.empty() ? plainInteger(s) : why;
}

}  // namespace

void checkNumbersStrictly(CLI::App& app) {
  for (CLI::Option* opt : app.get_options()) {
    // The type name CLI11 shows: the bound variable's type, then ":" and each validator's description.
    const std::string type = opt->get_type_name();
    auto is = [&type](const std::string& t) { return type.rfind(t, 0) == 0 && (type.size() == t.size() || type[t.size()] == ':'); };
    if (is("FLOAT"))
      checkFirst(opt, finiteOrWhy, "finite");
    else if (is("UINT"))
      checkFirst(opt, unsignedInteger, "unsigned");
    else if (is("INT"))
      checkFirst(opt, plainInteger, "integer");
  }
  for (CLI::App* sub : app.get_subcommands([](CLI::App*) { return true; })) checkNumbersStrictly(*sub);
}

}  // namespace prolit::cli
