// Errors: library code throws vseg::Error with a message that names the input and the
// problem ("head.nii: truncated file (expected 1048576 bytes of voxel data, found 1000)").
// Each tool's main catches it once, prints one line and exits with code 2.
#pragma once
#include <stdexcept>
#include <string>

namespace vseg {

struct Error : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Error about a named file: "<path>: <what>".
[[noreturn]] inline void fail(const std::string& path, const std::string& what) {
  throw Error(path + ": " + what);
}

}  // namespace vseg
