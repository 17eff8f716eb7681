// Tests of src/core: geometry helpers, atomic output, file extensions, stage log, the
// big-array allocators.
#include <doctest/doctest.h>
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <memory>
#include <new>

#include "core/error.hpp"
#include "core/file_util.hpp"
#include "core/report.hpp"
#include "core/uninit_vector.hpp"
#include "core/vec3.hpp"
#include "scratch_dir.hpp"

using namespace vseg;

TEST_CASE("Mat3: inverse times matrix is the identity for an oblique rotation") {
  Mat3 r;
  double c = std::cos(0.3), s = std::sin(0.3);
  r.m = {c, -s, 0, s, c, 0, 0, 0, 1};
  Mat3 a = r * Mat3{{2, 0, 0, 0, 3, 0, 0, 0, 0.5}};
  Mat3 p = inverse(a) * a;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) CHECK(p(i, j) == doctest::Approx(i == j ? 1.0 : 0.0));
  CHECK(determinant(a) == doctest::Approx(3.0));
}

TEST_CASE("file_extension: compound gzip extensions and case") {
  CHECK(file_extension("a/b/head.NII.GZ") == ".nii.gz");
  CHECK(file_extension("x.mha") == ".mha");
  CHECK(file_extension("dir.d/noext") == "");
  CHECK(file_extension("v.inr.gz") == ".inr.gz");
  CHECK(file_extension("plain.gz") == ".gz");
}

TEST_CASE("AtomicFile: nothing at the final path until commit, temp removed on failure") {
  namespace fs = std::filesystem;
  fs::path dir = vseg::testing::temp_path("vseg_test_core");
  fs::create_directories(dir);
  std::string p = (dir / "out.bin").string();
  fs::remove(p);
  {
    AtomicFile f(p);
    f.write("hello");
    CHECK_FALSE(fs::exists(p));
    // no commit: destructor must drop the temporary
  }
  CHECK_FALSE(fs::exists(p));
  for (auto& e : fs::directory_iterator(dir)) CHECK(e.path().filename().string().find(".tmp.") == std::string::npos);
  write_file_atomic(p, "abc");
  CHECK(read_file_text(p) == "abc");
  CHECK_THROWS_AS(read_file_bytes((dir / "missing").string()), Error);
  CHECK_THROWS_AS(AtomicFile((dir / "no/such/dir/x").string()), Error);
  fs::remove_all(dir);
}

TEST_CASE("StageTimer: a stopped stage is logged once with its name") {
  set_quiet(true);
  clear_stage_log();
  {
    StageTimer t("unit-stage");
    t.stop();
  }
  auto log = stage_log();
  REQUIRE(log.size() == 1);
  CHECK(log[0].name == "unit-stage");
  CHECK(log[0].seconds >= 0);
}

TEST_CASE("StageTimer: a stage ended by an exception is not logged") {
  set_quiet(true);
  clear_stage_log();
  try {
    StageTimer t("failing-stage");
    throw Error("boom");
  } catch (const Error&) {
  }
  CHECK(stage_log().empty());
}

// ---- core/uninit_vector.hpp ----------------------------------------------------------

namespace {

// Resident set size of this process in bytes (/proc/self/statm, second field).
std::size_t resident_bytes() {
  FILE* f = std::fopen("/proc/self/statm", "r");
  REQUIRE(f);
  unsigned long size = 0, resident = 0;
  REQUIRE(std::fscanf(f, "%lu %lu", &size, &resident) == 2);
  std::fclose(f);
  return std::size_t(resident) * std::size_t(sysconf(_SC_PAGESIZE));
}

}  // namespace

TEST_CASE("PageAllocator: big blocks are 2 MiB aligned, small ones usable, sizes beyond memory refused") {
  PageAllocator<double> a;
  constexpr std::size_t kBig = (std::size_t(6) << 20) / sizeof(double);  // 6 MiB: the mapped path
  double* big = a.allocate(kBig);
  CHECK(reinterpret_cast<std::uintptr_t>(big) % (std::size_t(2) << 20) == 0);
  for (std::size_t i = 0; i < kBig; ++i) big[i] = double(i);  // every byte of the block is ours
  CHECK(big[kBig - 1] == double(kBig - 1));
  a.deallocate(big, kBig);
  double* small = a.allocate(100);  // operator new path
  small[99] = 1.5;
  CHECK(small[99] == 1.5);
  a.deallocate(small, 100);
  CHECK_THROWS_AS(a.allocate(std::size_t(-1) / 4), std::bad_array_new_length);
  CHECK(a == PageAllocator<int>());
}

TEST_CASE("PageAllocator: a freed big block leaves the resident set (mapped, not kept in the heap)") {
  // malloc serves a block again from its heap after the first free of that size (its mmap
  // threshold adapts), so a heap-backed allocator stays resident on the second round.
  constexpr std::size_t kBytes = std::size_t(24) << 20;
  const std::size_t before = resident_bytes();
  for (int round = 0; round < 2; ++round) {
    PagedVector<std::uint8_t> v(kBytes, std::uint8_t(round + 1));  // written: resident
    CHECK(resident_bytes() >= before + kBytes / 2);
    CHECK(v[kBytes / 2] == std::uint8_t(round + 1));
  }
  CHECK(resident_bytes() < before + (std::size_t(4) << 20));
}

TEST_CASE("UninitVector: resize(n) leaves trivial elements unwritten; values, copies and growth are kept") {
  // Value-less construction through the allocator must not write: memory holding a
  // pattern keeps it (std::allocator would value-initialise to 0).
  DefaultInitAllocator<std::uint32_t> a;
  std::uint32_t* p = a.allocate(16);
  std::memset(p, 0x5a, 16 * sizeof(std::uint32_t));
  for (int i = 0; i < 16; ++i) std::allocator_traits<decltype(a)>::construct(a, p + i);
  CHECK(p[0] == 0x5a5a5a5au);
  CHECK(p[15] == 0x5a5a5a5au);
  std::allocator_traits<decltype(a)>::construct(a, p + 3, 7u);  // with a value: written
  CHECK(p[3] == 7u);
  a.deallocate(p, 16);

  UninitVector<std::uint32_t> v(5, 9u);  // resize(n, value) and (n, value) still write
  v.resize(8, 4u);
  CHECK(v[4] == 9u);
  CHECK(v[7] == 4u);
  for (std::uint32_t i = 0; i < 3'000'000; ++i) v.push_back(i);  // grows across the 4 MiB threshold
  CHECK(v.size() == 3'000'008);
  CHECK(v[8] == 0u);
  CHECK(v.back() == 2'999'999u);
  UninitVector<std::uint32_t> w = v;
  CHECK(w == v);
}
