// Tests of the `vseg delaunay` command (tools/vseg/cmd_delaunay.cpp), run as a process
// (tests/cli_runner.hpp). They compare counts and whole output files, never vertex numbers.
#include <doctest/doctest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include "cli_runner.hpp"
#include "delaunay_test_util.hpp"
#include "scratch_dir.hpp"

using namespace vseg;
using namespace vseg::testing;

namespace {

namespace fs = std::filesystem;

void write_xyz(const fs::path& path, const Points& p) {
  std::ofstream f(path);
  char line[128];
  for (std::size_t i = 0; i < p.size(); ++i) {
    std::snprintf(line, sizeof line, "%.17g %.17g %.17g\n", p.x[i], p.y[i], p.z[i]);
    f << line;
  }
}

std::string read_text(const fs::path& path) {
  std::ifstream f(path);
  return std::string((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
}

}  // namespace

TEST_CASE("vseg delaunay: writes TetGen files and --check passes") {
  const fs::path dir = vseg::testing::temp_path("vseg_test_delaunay");
  fs::create_directories(dir);
  const Points p = random_points(500, 59);
  write_xyz(dir / "pts.xyz", p);
  const CliRun run =
      run_vseg("delaunay " + (dir / "pts.xyz").string() + " -o " + (dir / "out.node").string() + " --check --brute");
  INFO(run.out);
  REQUIRE(run.code == 0);
  CHECK(fs::exists(dir / "out.node"));
  CHECK(fs::exists(dir / "out.ele"));
  CHECK(run.out.find("check       ok") != std::string::npos);
  std::ifstream ele(dir / "out.ele");
  std::size_t count = 0;
  ele >> count;
  CHECK(count == Triangulation(p).num_tets());
  CHECK(run_vseg("delaunay " + (dir / "missing.xyz").string()).code != 0);
  fs::remove_all(dir);
}

TEST_CASE("vseg delaunay: --threads 1 and --threads 2 write the same file") {
  const fs::path dir = vseg::testing::temp_path("vseg_test_delaunay_threads");
  fs::create_directories(dir);
  const Points p = random_points(40000, 61);  // the last round (20k points) runs in parallel
  write_xyz(dir / "pts.xyz", p);
  std::string text[2], out;
  for (int t = 1; t <= 2; ++t) {
    const fs::path ele = dir / ("t" + std::to_string(t) + ".ele");
    const CliRun run =
        run_vseg("delaunay " + (dir / "pts.xyz").string() + " -o " + ele.string() + " --threads " + std::to_string(t));
    INFO(run.out);
    REQUIRE(run.code == 0);
    text[t - 1] = read_text(ele);
    out = run.out;
  }
  CHECK(text[0].size() > 100000);
  CHECK(text[0] == text[1]);
  CHECK(out.find("2 threads") != std::string::npos);
  fs::remove_all(dir);
}
