// A scratch folder for tests that write files: <system temp>/<prefix>_<pid>, created at
// construction and removed with its contents at the end of the scope (a namespace-scope one:
// at exit).
//   vseg::testing::Scratch tmp("vseg_limits");   tmp.dir / "a.nii", or tmp("a.nii") as a string
#pragma once
#include <unistd.h>

#include <filesystem>
#include <string>
#include <system_error>

namespace vseg::testing {

// <system temp>/<name> made this process's own: "<stem>_<pid><extension>", so that suites run
// at once (two checkouts' tests on one machine) do not write into each other's files.
inline std::filesystem::path temp_path(const std::string& name) {
  const std::filesystem::path p(name);
  return std::filesystem::temp_directory_path() /
         (p.stem().string() + "_" + std::to_string(::getpid()) + p.extension().string());
}

struct Scratch {
  std::filesystem::path dir;
  explicit Scratch(const std::string& prefix)
      : dir(std::filesystem::temp_directory_path() / (prefix + "_" + std::to_string(::getpid()))) {
    std::filesystem::create_directories(dir);
  }
  ~Scratch() {
    std::error_code ec;
    std::filesystem::remove_all(dir, ec);
  }
  Scratch(const Scratch&) = delete;
  Scratch& operator=(const Scratch&) = delete;
  std::string operator()(const std::string& name) const { return (dir / name).string(); }
};

}  // namespace vseg::testing
