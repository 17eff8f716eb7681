// vseg: the command-line front end. Subcommands live in tools/vseg/cmd_*.cpp.
#include <cstdio>
#include <cstring>
#include <exception>
#include <new>

#include "cli.hpp"
#include "core/error.hpp"
#include "core/report.hpp"

#ifndef VSEG_VERSION
#define VSEG_VERSION "0.0.0"
#endif

using namespace vseg;

static void print_help() {
  std::printf(
      "vseg %s: Delaunay-based vector segmentation of CT/MRI volumes\n\n"
      "usage: vseg COMMAND [ARGS] [--quiet]\n"
      "       vseg COMMAND --help\n\ncommands:\n",
      VSEG_VERSION);
  for (const auto& c : cli::commands()) std::printf("  %-12s %s\n", c.name.c_str(), c.summary.c_str());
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
      std::printf("usage: vseg %s %s\n  %s\n", cmd->name.c_str(), cmd->usage.c_str(), cmd->summary.c_str());
      return 0;
    }
  try {
    cli::Args args(cmd->name, rest);
    set_quiet(args.take_flag("--quiet") || args.take_flag("-q"));
    return cmd->run(args);
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr, "vseg %s: out of memory\n", cmd->name.c_str());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "vseg %s: %s\n", cmd->name.c_str(), e.what());
  }
  return 2;
}
