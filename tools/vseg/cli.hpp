// The vseg command-line: a registry of subcommands and a small argument parser.
//
// Each tools/vseg/cmd_<name>.cpp registers its subcommands with a static Registrar:
//
//   static int run_info(Args& a) { ... return 0; }
//   static Registrar reg_info{{"info", "FILE", "print geometry and value summary", run_info}};
//
// Args: positional arguments in order, options "--name value" / "-o value", flags "--name".
// A command takes what it knows (take_*), then calls finish(), which rejects anything left.
#pragma once
#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace vseg::cli {

class Args {
 public:
  Args(std::string command, std::vector<std::string> argv);
  const std::string& command() const { return command_; }
  // Option value ("--size 128" or "--size=128"); nullopt when absent.
  std::optional<std::string> take(const std::string& name);
  std::string take_or(const std::string& name, const std::string& fallback);
  double take_double(const std::string& name, double fallback);
  long long take_int(const std::string& name, long long fallback);
  bool take_flag(const std::string& name);
  // Next positional argument; throws a usage error naming `what` when missing.
  std::string positional(const std::string& what);
  std::optional<std::string> positional_opt();
  // Throws on unknown options or surplus positionals.
  void finish();

 private:
  std::string command_;
  std::vector<std::string> argv_;
  std::vector<bool> used_;
};

struct Command {
  std::string name;     // "info", or "filter diffuse" style two-word names are not used
  std::string usage;    // arguments after the name
  std::string summary;  // one line
  std::function<int(Args&)> run;
};

struct Registrar {
  explicit Registrar(Command c);
};

const std::vector<Command>& commands();

// Parses "a,b,c" / "AxBxC" triples, e.g. "0.5,0.5,1.25" or "128x128x64".
std::vector<double> parse_numbers(const std::string& s, const std::string& what);

}  // namespace vseg::cli
