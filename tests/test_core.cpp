// Tests of src/core: geometry helpers, atomic output, file extensions, stage log.
#include <doctest/doctest.h>

#include <cstdio>
#include <filesystem>

#include "core/error.hpp"
#include "core/file_util.hpp"
#include "core/report.hpp"
#include "core/vec3.hpp"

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
  fs::path dir = fs::temp_directory_path() / "vseg_test_core";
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
