// Running the built vseg CLI from a test: its exit code and everything it printed
// (stdout and stderr together). VSEG_CLI is defined by CMake for every test program.
#pragma once
#include <doctest/doctest.h>
#include <sys/wait.h>

#include <cstdio>
#include <string>

namespace vseg::testing {

struct CliRun {
  int code;
  std::string out;
};

inline CliRun run_vseg(const std::string& args) {
  std::string cmd = std::string(VSEG_CLI) + " " + args + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  REQUIRE(p);
  std::string out;
  char buf[4096];
  std::size_t k;
  while ((k = fread(buf, 1, sizeof buf, p)) > 0) out.append(buf, k);
  int st = pclose(p);
  return {WEXITSTATUS(st), out};
}

}  // namespace vseg::testing
