// The vseg command-line: a registry of subcommands, each with a table of its options, and a
// small argument parser that reads the same table, so the help and the parsing cannot drift.
//
// Each tools/vseg/cmd_<name>.cpp registers its subcommands with a static Registrar:
//
//   int run_sizing(cli::Args& a) { ... p.L_min = a.take_double("--L_min"); ... return 0; }
//   cli::Registrar reg{{.name = "sizing", .stage = cli::Stage::image, .rank = 5, .usage = "IN",
//                       .summary = "sizing field from image edges",
//                       .options = {cli::option("--L_min", "MM", cli::num(SizingParams{}.L_min),
//                                               "minimal edge length, eq. 5.1")},
//                       .run = run_sizing}};
// `vseg sizing --help` then shows "  --L_min MM  minimal edge length, eq. 5.1 (default 1.5)".
//
// Option convention: long options are kebab-case (--bone-iso), except the thesis's own
// symbols, which keep its spelling (--K, --T_avg, --L_min, --alpha, --alpha_min); no
// single-letter long options; one name per concept across commands (--classes,
// --iterations, --threads, --seed, -o/--output). Registrar enforces the spelling rules.
//
// Args: positional arguments in order, options "--name value" / "--name=value" / "-o value",
// flags "--name". The table says which options take a value, so "--shift -5" works. An option
// the table does not declare is a usage error; a take_*() of a name the table does not declare
// (or of the wrong kind) is a programming error (TableError, a std::logic_error). A command
// takes what it knows, then calls finish(), which rejects anything left over.
//
// Defaults are single-sourced: an option declared with cli::option(..., DEFAULT, ...) has its
// default in the table only, and the typed getters without a fallback return it (a getter
// with a fallback on such an option is a TableError). cli::described() options show a text
// ("all threads") in the help and the command passes the actual fallback.
#pragma once
#include <functional>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include "core/error.hpp"

namespace vseg::cli {

// A programming error in an option table or in a take_*() call (not the user's fault).
struct TableError : std::logic_error {
  using std::logic_error::logic_error;
};

// f(); a vseg::Error from it whose message does not name `input` is thrown again with
// "input: " in front, so that the one line a failed command prints names the file it was
// given (issue 16: an error deep in the method, "delaunay: the points are coplanar", does not).
template <class F>
decltype(auto) naming_input(const std::string& input, F&& f) {
  try {
    return f();
  } catch (const Error& e) {
    // Named already: the input, or a file of the same name but its extensions (the JSON
    // sidecar of a .raw, the header of a detached pair).
    const std::size_t slash = input.find_last_of('/'), dot = input.find('.', slash == std::string::npos ? 0 : slash + 1);
    if (std::string_view(e.what()).find(input.substr(0, dot)) != std::string_view::npos) throw;
    throw Error(input + ": " + e.what());
  }
}

// Pipeline stage a command belongs to: the groups of `vseg --help`, in this order.
enum class Stage { pipeline, data, image, delaunay, baselines, evaluation };
const char* stage_title(Stage s);  // "whole pipeline", "data", "image stages", ...

struct Option {
  enum class Kind {
    value,      // def is the default value itself
    described,  // def describes the default ("all threads"); the command passes the fallback
    required,   // must be given
    flag,       // no value; default off
  };
  std::string names;  // spellings, comma-separated: "-o, --output" or "--L_min"
  std::string arg;    // value placeholder: "FILE", "MM", "N"; empty for a flag
  std::string def;    // the default as text (see Kind)
  std::string help;   // one line: what it means, with the thesis equation/section if any
  Kind kind = Kind::value;
  bool repeatable = false;  // may be given several times (take() it in a loop)

  std::vector<std::string> spellings() const;  // {"-o", "--output"}
  bool takes_value() const { return kind != Kind::flag; }
  Option repeated() const {
    Option o = *this;
    o.repeatable = true;
    return o;
  }
};

// Table entries. `def` of option() is the value used when the option is absent.
Option option(std::string names, std::string arg, std::string def, std::string help);
Option described(std::string names, std::string arg, std::string def_text, std::string help);
Option required(std::string names, std::string arg, std::string help);
Option flag(std::string names, std::string help);

// Default-value text of a number: the shortest text that reads back as the same value, so
// cli::option("--K", "K", num(SizingParams{}.K), ...) keeps the library's default.
std::string num(double v);
template <class T>
  requires std::is_integral_v<T>
std::string num(T v) {
  return std::to_string(v);
}

// Options every command accepts (-q/--quiet, -h/--help).
const std::vector<Option>& global_options();

class Args;

// Every member has a default initializer, so designated initializers may leave any out.
struct Command {
  std::string name{};
  Stage stage = Stage::data;
  int rank = 0;                        // position within its stage in `vseg --help`
  std::string usage{};                 // positional arguments after the name: "IN", "mc IN"
  std::string summary{};               // one line
  std::vector<Option> options{};       // every option the command accepts (globals excluded)
  std::function<int(Args&)> run{};
  std::vector<std::string> details{};  // optional lines printed after the summary in --help
};

class Args {
 public:
  // Parses argv against cmd.options plus the global options; throws vseg::Error for an
  // unknown option, a missing value, a value given to a flag, or a non-repeatable option
  // given twice.
  Args(const Command& cmd, std::vector<std::string> argv);
  const std::string& command() const { return command_; }

  // Option value ("--size 128" or "--size=128"); nullopt when absent. For described and
  // required options (a required one throws when absent) and repeatable ones: each call
  // returns the next occurrence.
  std::optional<std::string> take(const std::string& name);
  // The value, else the table default (Kind::value) or a usage error (Kind::required).
  std::string take_string(const std::string& name);
  double take_double(const std::string& name);
  long long take_int(const std::string& name);
  // The value, else `fallback`: only for described options.
  std::string take_or(const std::string& name, const std::string& fallback);
  double take_double(const std::string& name, double fallback);
  long long take_int(const std::string& name, long long fallback);
  bool take_flag(const std::string& name);
  // Next positional argument; throws a usage error naming `what` when missing.
  std::string positional(const std::string& what);
  std::optional<std::string> positional_opt();
  // Throws on options not taken or surplus positionals.
  void finish();

 private:
  struct Given {
    std::size_t option;   // index into options_
    std::string spelled;  // as written, for messages
    std::string value;
    bool used = false;
  };
  std::size_t lookup(const std::string& name, const char* getter) const;
  std::optional<std::string> next_value(std::size_t opt);
  std::string missing(const Option& o) const;
  double to_double(const std::string& name, const std::string& v) const;
  long long to_int(const std::string& name, const std::string& v) const;

  std::string command_;
  std::vector<Option> options_;
  std::vector<Given> given_;
  std::vector<std::string> positionals_;
  std::size_t next_positional_ = 0;
};

struct Registrar {
  // Throws TableError for an option table that breaks the convention above.
  explicit Registrar(Command c);
};

// All commands by name; in_help_order() by stage, then rank.
const std::vector<Command>& commands();
std::vector<const Command*> in_help_order();

// `vseg CMD --help`: usage line, summary, details, one line per option, global options.
std::string help_text(const Command& c);

// Parses "a,b,c" / "AxBxC" triples, e.g. "0.5,0.5,1.25" or "128x128x64".
std::vector<double> parse_numbers(const std::string& s, const std::string& what);

}  // namespace vseg::cli
