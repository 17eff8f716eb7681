// vseg: the command-line front end. Subcommands live in tools/vseg/cmd_*.cpp.
//
// Errors: main prints every error once as "vseg CMD: message" (the messages themselves do
// not name the command) and exits with 2; a programming error in an option table or getter
// (cli::TableError) exits with 3.
#include <cstdio>
#include <cstring>
#include <exception>
#include <new>
#include <optional>

#include "cli.hpp"
#include "core/error.hpp"
#include "core/memory.hpp"
#include "core/report.hpp"

#ifndef VSEG_VERSION
#define VSEG_VERSION "0.0.0"
#endif

using namespace vseg;

static void print_help() {
  std::printf(
      "vseg %s: Delaunay-based vector segmentation of CT/MRI volumes\n\n"
      "usage: vseg COMMAND [ARGS] [--quiet]\n"
      "       vseg COMMAND --help\n",
      VSEG_VERSION);
  bool first = true;
  cli::Stage stage{};
  for (const cli::Command* c : cli::in_help_order()) {
    if (first || c->stage != stage) std::printf("\n%s:\n", cli::stage_title(c->stage));
    first = false;
    stage = c->stage;
    std::printf("  %-10s %s\n", c->name.c_str(), c->summary.c_str());
  }
  std::printf("\nErrors print one line naming the file and the problem and exit with code 2.\n");
}

int main(int argc, char** argv) {
  if (argc < 2 || !std::strcmp(argv[1], "--help") || !std::strcmp(argv[1], "-h") || !std::strcmp(argv[1], "help")) {
    print_help();
    return argc < 2 ? 2 : 0;
  }
  if (!std::strcmp(argv[1], "--version")) {
    std::printf("vseg %s\n", VSEG_VERSION);
    return 0;
  }
  const cli::Command* cmd = nullptr;
  for (const auto& c : cli::commands())
    if (c.name == argv[1]) cmd = &c;
  if (!cmd) {
    std::fprintf(stderr, "vseg: unknown command '%s' (see vseg --help)\n", argv[1]);
    return 2;
  }
  std::vector<std::string> rest(argv + 2, argv + argc);
  for (const auto& a : rest)
    if (a == "--help" || a == "-h") {
      std::fputs(cli::help_text(*cmd).c_str(), stdout);
      return 0;
    }
  try {
    cli::Args args(*cmd, rest);
    set_quiet(args.take_flag("--quiet"));
    if (const std::optional<std::string> m = args.take("--max-memory")) set_memory_ceiling(parse_memory_size(*m));
    return cmd->run(args);
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr, "vseg %s: out of memory (%s in use in big arrays; ceiling %s, --max-memory)\n",
                 cmd->name.c_str(), format_bytes(memory_in_use()).c_str(), format_bytes(memory_ceiling()).c_str());
  } catch (const cli::TableError& e) {
    std::fprintf(stderr, "vseg %s: internal error: %s\n", cmd->name.c_str(), e.what());
    return 3;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "vseg %s: %s\n", cmd->name.c_str(), e.what());
  }
  return 2;
}
