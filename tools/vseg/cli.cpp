#include "cli.hpp"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cstdlib>

#include "core/error.hpp"

namespace vseg::cli {

const char* stage_title(Stage s) {
  switch (s) {
    case Stage::pipeline: return "whole pipeline";
    case Stage::data: return "data";
    case Stage::image: return "image stages";
    case Stage::delaunay: return "Delaunay";
    case Stage::baselines: return "baselines";
    case Stage::evaluation: return "evaluation";
  }
  return "?";
}

std::vector<std::string> Option::spellings() const {
  std::vector<std::string> out;
  std::string cur;
  for (char c : names + ",") {
    if (c == ',') {
      if (!cur.empty()) out.push_back(cur);
      cur.clear();
    } else if (c != ' ') {
      cur += c;
    }
  }
  return out;
}

Option option(std::string names, std::string arg, std::string def, std::string help) {
  return {std::move(names), std::move(arg), std::move(def), std::move(help), Option::Kind::value};
}
Option described(std::string names, std::string arg, std::string def_text, std::string help) {
  return {std::move(names), std::move(arg), std::move(def_text), std::move(help), Option::Kind::described};
}
Option required(std::string names, std::string arg, std::string help) {
  return {std::move(names), std::move(arg), "required", std::move(help), Option::Kind::required};
}
Option flag(std::string names, std::string help) {
  return {std::move(names), "", "off", std::move(help), Option::Kind::flag};
}

std::string num(double v) {
  char b[64];
  auto r = std::to_chars(b, b + sizeof b, v);
  return std::string(b, r.ptr);
}

const std::vector<Option>& global_options() {
  static const std::vector<Option> g = {
      flag("-q, --quiet", "no progress bars or stage times on stderr"),
      described("--max-memory", "SIZE", "80% of RAM",
                "a request for memory beyond SIZE (4G, 512M, bytes) ends the command with exit 2 and the figures"),
      {"-h, --help", "", "", "print this help and exit", Option::Kind::flag},
  };
  return g;
}

// ---- registry -------------------------------------------------------------------------

static std::vector<Command>& registry() {
  static std::vector<Command> r;
  return r;
}

// The thesis's own symbols keep the thesis spelling; every other long option is kebab-case.
static bool is_thesis_symbol(const std::string& s) {
  return s == "--K" || s == "--T_avg" || s == "--L_min" || s == "--alpha" || s == "--alpha_min";
}
static bool is_kebab_long(const std::string& s) {
  if (s.size() < 4 || s.compare(0, 2, "--") != 0) return false;  // at least two letters
  if (!std::islower((unsigned char)s[2])) return false;
  for (std::size_t i = 2; i < s.size(); ++i) {
    const char c = s[i];
    if (c == '-') {
      if (s[i - 1] == '-' || i + 1 == s.size()) return false;
    } else if (!std::islower((unsigned char)c) && !std::isdigit((unsigned char)c)) {
      return false;
    }
  }
  return true;
}
static bool is_short(const std::string& s) { return s.size() == 2 && s[0] == '-' && std::isalpha((unsigned char)s[1]); }

Registrar::Registrar(Command c) {
  auto bad = [&](const std::string& what) { throw TableError("vseg " + c.name + ": option table: " + what); };
  std::vector<std::string> seen;
  for (const Option& o : global_options())
    for (const std::string& s : o.spellings()) seen.push_back(s);
  for (const Option& o : c.options) {
    const std::vector<std::string> sp = o.spellings();
    if (sp.empty()) bad("an option without a name");
    for (const std::string& s : sp) {
      if (!is_short(s) && !is_kebab_long(s) && !is_thesis_symbol(s))
        bad(s + " is neither -x, a kebab-case --long-name nor a thesis symbol");
      if (std::find(seen.begin(), seen.end(), s) != seen.end()) bad(s + " declared twice");
      seen.push_back(s);
    }
    if (o.help.empty()) bad(o.names + " has no description");
    if (o.takes_value() == o.arg.empty()) bad(o.names + ": a value needs a placeholder, a flag has none");
    if (o.def.empty()) bad(o.names + " has no default text");
  }
  registry().push_back(std::move(c));
}

const std::vector<Command>& commands() {
  auto& r = registry();
  std::sort(r.begin(), r.end(), [](const Command& a, const Command& b) { return a.name < b.name; });
  return r;
}

std::vector<const Command*> in_help_order() {
  std::vector<const Command*> out;
  for (const Command& c : commands()) out.push_back(&c);
  std::stable_sort(out.begin(), out.end(), [](const Command* a, const Command* b) {
    return a->stage != b->stage ? a->stage < b->stage : a->rank < b->rank;
  });
  return out;
}

// ---- help -----------------------------------------------------------------------------

static std::string option_head(const Option& o) {
  std::string h = o.names;
  if (!o.arg.empty()) h += " " + o.arg;
  return h;
}

static std::string option_tail(const Option& o) {
  std::string t = o.help;
  if (o.repeatable) t += ", repeatable";
  if (o.kind == Option::Kind::required) t += " (required)";
  else if (!o.def.empty()) t += " (default " + o.def + ")";
  return t;
}

std::string help_text(const Command& c) {
  std::string s = "usage: vseg " + c.name;
  if (!c.usage.empty()) s += " " + c.usage;
  bool optional_ones = false;
  for (const Option& o : c.options) {
    if (o.kind == Option::Kind::required) s += " " + o.spellings()[0] + " " + o.arg;
    else optional_ones = true;
  }
  if (optional_ones) s += " [options]";
  s += "\n  " + c.summary + "\n";
  for (const std::string& d : c.details) s += "  " + d + "\n";
  std::size_t width = 0;
  for (const Option& o : c.options) width = std::max(width, option_head(o).size());
  for (const Option& o : global_options()) width = std::max(width, option_head(o).size());
  width = std::min<std::size_t>(width, 30);
  auto line = [&](const Option& o) {
    std::string h = "  " + option_head(o);
    h += std::string(h.size() < width + 2 ? width + 2 - h.size() : 0, ' ') + "  ";
    return h + option_tail(o) + "\n";
  };
  if (!c.options.empty()) {
    s += "\noptions:\n";
    for (const Option& o : c.options) s += line(o);
  }
  s += "\nglobal options:\n";
  for (const Option& o : global_options()) s += line(o);
  return s;
}

// ---- Args -----------------------------------------------------------------------------

static bool is_negative_number(const std::string& s) {
  return s.size() >= 2 && s[0] == '-' && (std::isdigit((unsigned char)s[1]) || s[1] == '.');
}

Args::Args(const Command& cmd, std::vector<std::string> argv) : command_(cmd.name), options_(cmd.options) {
  for (const Option& o : global_options()) options_.push_back(o);
  auto find = [&](const std::string& name) {
    for (std::size_t k = 0; k < options_.size(); ++k)
      for (const std::string& s : options_[k].spellings())
        if (s == name) return k;
    return options_.size();
  };
  bool only_positionals = false;
  for (std::size_t i = 0; i < argv.size(); ++i) {
    const std::string& a = argv[i];
    if (only_positionals || a.size() < 2 || a[0] != '-' || is_negative_number(a)) {
      positionals_.push_back(a);
      continue;
    }
    if (a == "--") {
      only_positionals = true;
      continue;
    }
    std::string name = a, value;
    bool inline_value = false;
    if (a.compare(0, 2, "--") == 0)
      if (std::size_t eq = a.find('='); eq != std::string::npos) {
        name = a.substr(0, eq);
        value = a.substr(eq + 1);
        inline_value = true;
      }
    const std::size_t k = find(name);
    if (k == options_.size()) throw Error("unknown option " + name + " (see vseg " + command_ + " --help)");
    const Option& o = options_[k];
    if (!o.takes_value() && inline_value) throw Error("option " + name + " takes no value");
    if (o.takes_value() && !inline_value) {
      if (i + 1 >= argv.size()) throw Error("option " + name + " needs a value " + o.arg);
      value = argv[++i];
    }
    if (!o.repeatable)
      for (const Given& g : given_)
        if (g.option == k) throw Error("option " + o.names + " given twice");
    given_.push_back({k, name, value});
  }
}

std::size_t Args::lookup(const std::string& name, const char* getter) const {
  for (std::size_t k = 0; k < options_.size(); ++k)
    for (const std::string& s : options_[k].spellings())
      if (s == name) return k;
  throw TableError(std::string(getter) + "(\"" + name + "\"): not in the option table");
}

std::optional<std::string> Args::next_value(std::size_t opt) {
  for (Given& g : given_)
    if (g.option == opt && !g.used) {
      g.used = true;
      return g.value;
    }
  return std::nullopt;
}

std::string Args::missing(const Option& o) const {
  std::string n;
  for (const std::string& s : o.spellings()) n += (n.empty() ? "" : "/") + s;
  return "missing " + n + " " + o.arg + " (see vseg " + command_ + " --help)";
}

static TableError wrong_getter(const Option& o, const char* getter, const char* why) {
  return TableError(std::string(getter) + " of " + o.names + ": " + why);
}

std::optional<std::string> Args::take(const std::string& name) {
  const std::size_t k = lookup(name, "take");
  const Option& o = options_[k];
  if (!o.takes_value()) throw wrong_getter(o, "take", "a flag (use take_flag)");
  if (o.kind == Option::Kind::value && !o.repeatable)
    throw wrong_getter(o, "take", "has a table default (use take_string/take_double/take_int)");
  auto v = next_value(k);
  if (!v && o.kind == Option::Kind::required) throw Error(missing(o));
  return v;
}

std::string Args::take_string(const std::string& name) {
  const std::size_t k = lookup(name, "take_string");
  const Option& o = options_[k];
  if (o.kind != Option::Kind::value && o.kind != Option::Kind::required)
    throw wrong_getter(o, "take_string", "no table default (use take or take_or)");
  if (auto v = next_value(k)) return *v;
  if (o.kind == Option::Kind::required) throw Error(missing(o));
  return o.def;
}

double Args::to_double(const std::string& name, const std::string& v) const {
  char* end = nullptr;
  const double d = std::strtod(v.c_str(), &end);
  if (v.empty() || end == v.c_str() || *end) throw Error("option " + name + " expects a number, got '" + v + "'");
  return d;
}

long long Args::to_int(const std::string& name, const std::string& v) const {
  char* end = nullptr;
  const long long d = std::strtoll(v.c_str(), &end, 10);
  if (v.empty() || end == v.c_str() || *end) throw Error("option " + name + " expects an integer, got '" + v + "'");
  return d;
}

double Args::take_double(const std::string& name) {
  const std::size_t k = lookup(name, "take_double");
  const Option& o = options_[k];
  if (o.kind != Option::Kind::value && o.kind != Option::Kind::required)
    throw wrong_getter(o, "take_double", "no table default (pass a fallback)");
  if (auto v = next_value(k)) return to_double(name, *v);
  if (o.kind == Option::Kind::required) throw Error(missing(o));
  try {
    return to_double(name, o.def);
  } catch (const Error&) {
    throw wrong_getter(o, "take_double", "the table default is not a number");
  }
}

long long Args::take_int(const std::string& name) {
  const std::size_t k = lookup(name, "take_int");
  const Option& o = options_[k];
  if (o.kind != Option::Kind::value && o.kind != Option::Kind::required)
    throw wrong_getter(o, "take_int", "no table default (pass a fallback)");
  if (auto v = next_value(k)) return to_int(name, *v);
  if (o.kind == Option::Kind::required) throw Error(missing(o));
  try {
    return to_int(name, o.def);
  } catch (const Error&) {
    throw wrong_getter(o, "take_int", "the table default is not an integer");
  }
}

std::string Args::take_or(const std::string& name, const std::string& fallback) {
  const std::size_t k = lookup(name, "take_or");
  const Option& o = options_[k];
  if (o.kind != Option::Kind::described)
    throw wrong_getter(o, "take_or", "a fallback only for described defaults (use take_string)");
  auto v = next_value(k);
  return v ? *v : fallback;
}

double Args::take_double(const std::string& name, double fallback) {
  const std::size_t k = lookup(name, "take_double");
  const Option& o = options_[k];
  if (o.kind != Option::Kind::described)
    throw wrong_getter(o, "take_double", "a fallback only for described defaults (drop it)");
  auto v = next_value(k);
  return v ? to_double(name, *v) : fallback;
}

long long Args::take_int(const std::string& name, long long fallback) {
  const std::size_t k = lookup(name, "take_int");
  const Option& o = options_[k];
  if (o.kind != Option::Kind::described)
    throw wrong_getter(o, "take_int", "a fallback only for described defaults (drop it)");
  auto v = next_value(k);
  return v ? to_int(name, *v) : fallback;
}

bool Args::take_flag(const std::string& name) {
  const std::size_t k = lookup(name, "take_flag");
  if (options_[k].takes_value()) throw wrong_getter(options_[k], "take_flag", "takes a value");
  bool found = false;
  while (next_value(k)) found = true;
  return found;
}

std::optional<std::string> Args::positional_opt() {
  if (next_positional_ >= positionals_.size()) return std::nullopt;
  return positionals_[next_positional_++];
}

std::string Args::positional(const std::string& what) {
  if (auto p = positional_opt()) return *p;
  throw Error("missing argument " + what + " (see vseg " + command_ + " --help)");
}

void Args::finish() {
  if (next_positional_ < positionals_.size())
    throw Error("unexpected argument '" + positionals_[next_positional_] + "' (see vseg " + command_ + " --help)");
  for (const Given& g : given_)
    if (!g.used) throw Error("option " + g.spelled + " does not apply here (see vseg " + command_ + " --help)");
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
