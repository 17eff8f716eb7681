// A scratch folder for tests that write files: <system temp>/<prefix>_<pid>, created at
// construction and removed with its contents at the end of the scope.
//   vseg::testing::Scratch tmp("vseg_limits");   tmp.dir / "a.nii", or tmp("a.nii") as a string
#pragma once
#include <unistd.h>

#include <filesystem>
#include <string>
#include <system_error>

namespace vseg::testing {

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
