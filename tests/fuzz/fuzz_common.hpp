// Shared pieces of the libFuzzer harnesses (tests/fuzz/fuzz_*.cpp, built with -DVSEG_FUZZ=ON).
//
// The contract every reader must keep, whatever the bytes: return normally or throw
// vseg::Error. So a harness runs its reader inside guarded(): a vseg::Error is the expected
// outcome of most inputs and is swallowed; any other exception (std::bad_alloc from a size a
// header merely claimed, std::length_error, std::out_of_range, ...) aborts, which libFuzzer
// reports as a crash with the input that caused it. Memory errors, undefined behaviour,
// leaks, timeouts and huge allocations are caught by ASan / UBSan / libFuzzer themselves.
//
// Most readers take a path, not bytes, so the input goes to a file in a per-process scratch
// folder (under $TMPDIR, else /dev/shm, else /tmp; named after the pid) that is removed when
// the process exits.
#pragma once
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>
#include <typeinfo>

#include "core/error.hpp"
#include "core/report.hpp"

namespace vseg::fuzz {

namespace fs = std::filesystem;

// The scratch folder of this process, created on first use and removed at exit. libFuzzer
// leaves the process through exit() both on success and after reporting a crash, so the
// atexit hook runs in both cases.
inline const fs::path& scratch_dir() {
  static const fs::path dir = [] {
    // In memory where there is a tmpfs: rewriting a file on ext4 sixty thousand times a
    // minute waits for the disk at every close (measured: 2 ms a run in /tmp, 0.2 ms in
    // /dev/shm), and the fuzzer would spend its time idle.
    const char* t = std::getenv("TMPDIR");
    std::error_code ec;
    const char* base = t && *t ? t : fs::is_directory("/dev/shm", ec) ? "/dev/shm" : "/tmp";
    fs::path d = fs::path(base) / ("vseg_fuzz_" + std::to_string(::getpid()));
    fs::create_directories(d);
    std::atexit([] {
      std::error_code ec;
      fs::remove_all(scratch_dir(), ec);
    });
    // Readers print warnings on stderr (non-uniform DICOM spacing, ...); keep the fuzzer's
    // output readable.
    set_quiet(true);
    return d;
  }();
  return dir;
}

// Writes bytes to scratch_dir()/name (subfolders created) and returns the path.
inline std::string put_file(const std::string& name, const std::uint8_t* data, std::size_t size) {
  fs::path p = scratch_dir() / name;
  fs::create_directories(p.parent_path());
  std::ofstream f(p, std::ios::binary | std::ios::trunc);
  f.write(reinterpret_cast<const char*>(data), std::streamsize(size));
  if (!f) {
    std::fprintf(stderr, "fuzz harness: cannot write %s\n", p.c_str());
    std::abort();
  }
  return p.string();
}

inline std::string_view as_text(const std::uint8_t* data, std::size_t size) {
  return {reinterpret_cast<const char*>(data), size};
}

inline bool starts_with_gzip_magic(const std::uint8_t* data, std::size_t size) {
  return size >= 2 && data[0] == 0x1f && data[1] == 0x8b;
}

// Runs f; vseg::Error is a clean refusal, anything else escaping is a finding.
template <class F>
void guarded(F&& f) {
  try {
    f();
  } catch (const vseg::Error&) {
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fuzz harness: reader escaped with %s: %s\n", typeid(e).name(), e.what());
    std::abort();
  } catch (...) {
    std::fprintf(stderr, "fuzz harness: reader escaped with a non-standard exception\n");
    std::abort();
  }
}

}  // namespace vseg::fuzz
