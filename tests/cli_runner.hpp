// Running the built vseg CLI from a test. VSEG_CLI is defined by CMake for every test program.
//   run_vseg(args)        exit code and everything vseg printed, stdout and stderr together;
//   run_vseg_split(args)  exit code, stdout and stderr apart (for tests that look at stderr
//                         alone, e.g. count its lines).
// `args` is a shell fragment appended to the quoted binary path: quote file names with
// shell_quote(), which is safe for spaces and quotes. The code is the exit status, or -1 when
// vseg did not exit normally (killed by a signal), so a crash never passes for success.
#pragma once
#include <doctest/doctest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

namespace vseg::testing {

struct CliRun {
  int code;
  std::string out;  // stdout and stderr, merged
};

struct CliRunSplit {
  int code;
  std::string out;  // stdout alone
  std::string err;  // stderr alone
};

// s as one shell word: in single quotes, each ' written as '\''.
inline std::string shell_quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) {
    if (c == '\'')
      q += "'\\''";
    else
      q += c;
  }
  return q + "'";
}

namespace detail {

inline int exit_code(int status) { return status != -1 && WIFEXITED(status) ? WEXITSTATUS(status) : -1; }

inline std::string read_all(const std::filesystem::path& p) {
  std::ifstream f(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
}

}  // namespace detail

inline CliRun run_vseg(const std::string& args) {
  const std::string cmd = shell_quote(VSEG_CLI) + " " + args + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  REQUIRE(p);
  std::string out;
  char buf[4096];
  std::size_t k;
  while ((k = fread(buf, 1, sizeof buf, p)) > 0) out.append(buf, k);
  return {detail::exit_code(pclose(p)), out};
}

// stdout and stderr go to two files in a per-process folder under the system temp folder
// (removed again after the call), then are read back.
inline CliRunSplit run_vseg_split(const std::string& args) {
  namespace fs = std::filesystem;
  static int calls = 0;
  const fs::path dir = fs::temp_directory_path() / ("vseg_cli_runner_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const std::string n = std::to_string(calls++);
  const fs::path o = dir / ("stdout_" + n + ".txt"), e = dir / ("stderr_" + n + ".txt");
  const std::string cmd =
      shell_quote(VSEG_CLI) + " " + args + " >" + shell_quote(o.string()) + " 2>" + shell_quote(e.string());
  const int status = std::system(cmd.c_str());
  CliRunSplit r{detail::exit_code(status), detail::read_all(o), detail::read_all(e)};
  std::error_code ec;
  fs::remove(o, ec);
  fs::remove(e, ec);
  fs::remove(dir, ec);  // only when empty
  return r;
}

}  // namespace vseg::testing
