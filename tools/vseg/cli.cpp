#include "cli.hpp"

#include <algorithm>
#include <cstdlib>

#include "core/error.hpp"

namespace vseg::cli {

static std::vector<Command>& registry() {
  static std::vector<Command> r;
  return r;
}
Registrar::Registrar(Command c) { registry().push_back(std::move(c)); }
const std::vector<Command>& commands() {
  auto& r = registry();
  std::sort(r.begin(), r.end(), [](const Command& a, const Command& b) { return a.name < b.name; });
  return r;
}

Args::Args(std::string command, std::vector<std::string> argv)
    : command_(std::move(command)), argv_(std::move(argv)), used_(argv_.size(), false) {}

static bool is_option(const std::string& s) {
  if (s.size() < 2 || s[0] != '-') return false;
  // "-5" or "-0.3" are numbers, not options
  return !(std::isdigit((unsigned char)s[1]) || s[1] == '.');
}

std::optional<std::string> Args::take(const std::string& name) {
  for (std::size_t i = 0; i < argv_.size(); ++i) {
    if (used_[i]) continue;
    const std::string& a = argv_[i];
    if (a == name) {
      if (i + 1 >= argv_.size() || used_[i + 1])
        throw Error(command_ + ": option " + name + " needs a value");
      used_[i] = used_[i + 1] = true;
      return argv_[i + 1];
    }
    if (a.size() > name.size() && a.compare(0, name.size(), name) == 0 && a[name.size()] == '=') {
      used_[i] = true;
      return a.substr(name.size() + 1);
    }
  }
  return std::nullopt;
}

std::string Args::take_or(const std::string& name, const std::string& fallback) {
  auto v = take(name);
  return v ? *v : fallback;
}

double Args::take_double(const std::string& name, double fallback) {
  auto v = take(name);
  if (!v) return fallback;
  char* end = nullptr;
  double d = std::strtod(v->c_str(), &end);
  if (end == v->c_str() || *end) throw Error(command_ + ": option " + name + " expects a number, got '" + *v + "'");
  return d;
}

long long Args::take_int(const std::string& name, long long fallback) {
  auto v = take(name);
  if (!v) return fallback;
  char* end = nullptr;
  long long d = std::strtoll(v->c_str(), &end, 10);
  if (end == v->c_str() || *end) throw Error(command_ + ": option " + name + " expects an integer, got '" + *v + "'");
  return d;
}

bool Args::take_flag(const std::string& name) {
  bool found = false;
  for (std::size_t i = 0; i < argv_.size(); ++i)
    if (!used_[i] && argv_[i] == name) used_[i] = found = true;
  return found;
}

std::optional<std::string> Args::positional_opt() {
  for (std::size_t i = 0; i < argv_.size(); ++i) {
    if (used_[i]) continue;
    if (is_option(argv_[i])) return std::nullopt;  // options not yet taken come after positionals
    used_[i] = true;
    return argv_[i];
  }
  return std::nullopt;
}

std::string Args::positional(const std::string& what) {
  for (std::size_t i = 0; i < argv_.size(); ++i) {
    if (used_[i] || is_option(argv_[i])) continue;
    used_[i] = true;
    return argv_[i];
  }
  throw Error(command_ + ": missing argument " + what + " (see vseg " + command_ + " --help)");
}

void Args::finish() {
  for (std::size_t i = 0; i < argv_.size(); ++i)
    if (!used_[i])
      throw Error(command_ + ": unexpected argument '" + argv_[i] + "' (see vseg " + command_ + " --help)");
}

std::vector<double> parse_numbers(const std::string& s, const std::string& what) {
  std::vector<double> out;
  const char* p = s.c_str();
  while (*p) {
    char* end = nullptr;
    double d = std::strtod(p, &end);
    if (end == p) throw Error(what + ": cannot parse '" + s + "' as numbers");
    out.push_back(d);
    p = end;
    if (*p == ',' || *p == 'x' || *p == 'X' || *p == ':') ++p;
    else if (*p) throw Error(what + ": cannot parse '" + s + "' as numbers");
  }
  return out;
}

}  // namespace vseg::cli
