// No silent non-finite results (issue 16): values near the double range (samples, voxels
// or coordinates of 1e308, a spacing of 1e308) get one clear error line and exit 2, or a
// finite result; no command prints nan or inf, or writes a file of them, with exit 0.
#include <doctest/doctest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <unistd.h>
#include <vector>

#include "cli_runner.hpp"
#include "cluster/gmm_em.hpp"
#include "cluster/samples.hpp"
#include "error_of.hpp"
#include "io/volume_io.hpp"
#include "scratch_dir.hpp"

using namespace vseg;
using vseg::testing::Scratch;
using vseg::testing::error_of;
using vseg::testing::run_vseg;
using vseg::testing::shell_quote;
namespace fs = std::filesystem;

namespace {

void write_text(const std::string& path, const std::string& text) { std::ofstream(path, std::ios::binary) << text; }

bool has_nonfinite_word(const std::string& s) {
  for (const char* w : {"nan", "inf", "NAN", "INF"})
    if (s.find(w) != std::string::npos) return true;
  return false;
}

// An 8 x 8 x 8 double volume: voxel (i, j, k) is f(i, j, k).
template <class F>
Volume<double> volume_of(F f, Vec3 spacing = {1, 1, 1}) {
  Grid g;
  g.dims = {8, 8, 8};
  g.spacing = spacing;
  Volume<double> v(g);
  for (std::int64_t k = 0; k < 8; ++k)
    for (std::int64_t j = 0; j < 8; ++j)
      for (std::int64_t i = 0; i < 8; ++i) v(i, j, k) = f(i, j, k);
  return v;
}

// A two-level volume (a bright cube in a dark one) of contrast c.
Volume<double> cube(double c) {
  return volume_of([c](auto i, auto j, auto k) { return i >= 2 && i < 6 && j >= 2 && j < 6 && k >= 2 && k < 6 ? c : -c; });
}

std::string first_line(const std::string& s) { return s.substr(0, s.find('\n')); }

}  // namespace

TEST_CASE("samples near the double range: the clustering methods refuse them up front") {
  std::vector<double> x;
  for (int i = 0; i < 50; ++i) x.insert(x.end(), {i % 2 ? 1e308 : -1e308, double(i)});
  cluster::SampleView s{x.data(), nullptr, 50, 2};
  const std::string e = error_of([&] { cluster::validate_samples(s, "gmm"); });
  CHECK(e.find("gmm: feature value 1e+308") != std::string::npos);
  CHECK(e.find("overflows the squared distances") != std::string::npos);
  CHECK(error_of([&] { cluster::gmm_fit(s, 2); }).find("overflows") != std::string::npos);

  // Large but representable: 1e100 passes and the fit is finite (two clusters at +-1e100).
  for (int i = 0; i < 50; ++i) x[2 * std::size_t(i)] = (i % 2 ? 1e100 : -1e100) + double(i) * 1e98;
  CHECK(error_of([&] { cluster::validate_samples(s, "gmm"); }) == "<no error>");
  cluster::GmmResult r = cluster::gmm_fit(s, 2);
  CHECK(std::isfinite(r.avg_loglik));
  CHECK(std::isfinite(r.bic));
  for (double m : r.model.means) CHECK(std::isfinite(m));

  // Weights whose sum overflows.
  std::vector<double> w(50, 1e307), y(50, 1.0);
  cluster::SampleView sw{y.data(), w.data(), 50, 1};
  CHECK(error_of([&] { cluster::validate_samples(sw, "gmm"); }).find("add up to more than the double range") !=
        std::string::npos);
}

TEST_CASE("vseg gmm on samples of 1e308: exit 2 and one line, with --classes, BIC and --incremental") {
  Scratch tmp("vseg_finite");
  std::string rows;
  for (int i = 0; i < 50; ++i) rows += std::string(i % 2 ? "1e308" : "-1e308") + " " + std::to_string(i) + "\n";
  write_text(tmp("big.txt"), rows);
  for (const char* opt : {"", "--classes 2", "--incremental"}) {
    CAPTURE(opt);
    auto r = run_vseg("gmm " + shell_quote(tmp("big.txt")) + " " + opt);
    CHECK(r.code == 2);
    CHECK(r.out.find("overflows the squared distances") != std::string::npos);
    CHECK(r.out.find("nan") == std::string::npos);
  }
}

TEST_CASE("vseg info: voxels of +-1e308 give finite statistics; a spacing of 1e308 is refused") {
  Scratch tmp("vseg_finite");
  // 256 voxels of 1e308 and 256 of -1e308: mean 0, std 1e308, range -1e308 .. 1e308.
  write_volume(tmp("big.mha"), volume_of([](auto i, auto, auto) { return i < 4 ? 1e308 : -1e308; }));
  auto r = run_vseg("info " + shell_quote(tmp("big.mha")));
  CHECK(r.code == 0);
  CHECK_MESSAGE(!has_nonfinite_word(r.out), r.out);
  CHECK(r.out.find("range:       -1e+308 .. 1e+308") != std::string::npos);
  CHECK(r.out.find("mean:        0   std: 1e+308") != std::string::npos);
  // Ordinary values: the scaled sums give the unscaled figures (mean 3.5, std sqrt(5.25)).
  write_volume(tmp("ramp.mha"), volume_of([](auto i, auto, auto) { return double(i); }));
  r = run_vseg("info " + shell_quote(tmp("ramp.mha")));
  CHECK(r.out.find("mean:        3.5   std: 2.29129") != std::string::npos);
  CHECK(r.out.find("[         0,        0.7)         64") != std::string::npos);

  for (Vec3 sp : {Vec3{1e308, 1e308, 1e308}, Vec3{1e308, 1, 1}, Vec3{1, 1, 1e160}}) {
    write_volume(tmp("sp.mha"), volume_of([](auto i, auto, auto) { return double(i); }, sp));
    r = run_vseg("info " + shell_quote(tmp("sp.mha")));
    CHECK(r.code == 2);
    CHECK_MESSAGE(r.out.find("squared distances overflow") != std::string::npos, r.out);
  }
  // A spacing of 1e150 on 8 voxels (extent 8e150) still fits.
  write_volume(tmp("sp.mha"), volume_of([](auto i, auto, auto) { return double(i); }, {1e150, 1, 1}));
  r = run_vseg("info " + shell_quote(tmp("sp.mha")));
  CHECK(r.code == 0);
  CHECK(!has_nonfinite_word(r.out));
}

TEST_CASE("check_grid_range: the world box of the grid must keep squared distances finite") {
  Grid g;
  g.dims = {10, 10, 10};
  CHECK(error_of([&] { check_grid_range(g, "g"); }) == "<no error>");
  g.origin = {0, 0, -1e200};
  CHECK(error_of([&] { check_grid_range(g, "g"); }).find("g: the grid reaches world coordinate 1e+200 mm") == 0);
  g.origin = {0, 0, 0};
  g.spacing = {1e153, 1, 1};
  CHECK(error_of([&] { check_grid_range(g, "g"); }).find("squared distances overflow") != std::string::npos);
}

TEST_CASE("vseg info on a mesh whose area or volume overflows: exit 2, not an infinite area") {
  Scratch tmp("vseg_finite");
  write_text(tmp("big.off"), "OFF\n4 4 0\n0 0 0\n1e308 0 0\n0 1e308 0\n0 0 1e308\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n");
  auto r = run_vseg("info " + shell_quote(tmp("big.off")));
  CHECK(r.code == 2);
  CHECK(first_line(r.out).find("coordinates up to 1e+308 make the surface area overflow") != std::string::npos);
  // 1e100: the cross products (1e200) are finite, their squared lengths are not.
  write_text(tmp("e100.off"), "OFF\n4 4 0\n0 0 0\n1e100 0 0\n0 1e100 0\n0 0 1e100\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n");
  r = run_vseg("info " + shell_quote(tmp("e100.off")));
  CHECK(r.code == 2);
  CHECK(r.out.find("coordinates up to 1e+100 make the surface area overflow") != std::string::npos);
  // 1e50 fits both (volume 1e150 / 6).
  write_text(tmp("ok.off"), "OFF\n4 4 0\n0 0 0\n1e50 0 0\n0 1e50 0\n0 0 1e50\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n");
  r = run_vseg("info " + shell_quote(tmp("ok.off")));
  CHECK(r.code == 0);
  CHECK_MESSAGE(!has_nonfinite_word(r.out), r.out);
  CHECK(r.out.find("volume:      1.66667e+149 mm^3") != std::string::npos);

  // vseg eval surface looped forever on such a mesh, vseg decimate: refused the same way.
  for (const std::string& c : {"eval surface " + shell_quote(tmp("e100.off")) + " " + shell_quote(tmp("ok.off")) + " --samples 100",
                               "eval surface " + shell_quote(tmp("ok.off")) + " " + shell_quote(tmp("big.off")) + " --samples 100",
                               "decimate " + shell_quote(tmp("big.off")) + " --faces 2 -o " + shell_quote(tmp("d.off"))}) {
    CAPTURE(c);
    r = run_vseg(c + " -q");
    CHECK(r.code == 2);
    CHECK(r.out.find("make the surface area overflow") != std::string::npos);
  }
  CHECK(!fs::exists(tmp("d.off")));
  r = run_vseg("eval surface " + shell_quote(tmp("ok.off")) + " " + shell_quote(tmp("ok.off")) + " --samples 100 -q");
  CHECK(r.code == 0);
  CHECK_MESSAGE(!has_nonfinite_word(r.out), r.out);
}

TEST_CASE("image stages: voxels beyond float32 or NaN are refused by name; an overflowing result is not written") {
  Scratch tmp("vseg_finite");
  write_volume(tmp("big.mha"), cube(1e308));
  auto nanv = cube(1.0);
  nanv(3, 4, 5) = std::nan("");
  write_volume(tmp("nan.mha"), nanv);
  const std::string out = tmp("out.mha");
  const std::vector<std::string> cmds = {
      "filter diffuse IN -o OUT", "filter gauss IN -o OUT", "edges IN -o OUT", "corners IN -o OUT.xyz",
      "sizing IN -o OUT",         "surface mc IN --iso 0 -o OUT.stl",        "fcm IN -o OUT",
      "cut IN -o OUT --classes 2", "slice IN -o OUT.png"};
  for (const std::string& c : cmds) {
    for (const char* in : {"big.mha", "nan.mha"}) {
      std::string args = c;
      args.replace(args.find("IN"), 2, shell_quote(tmp(in)));
      const std::size_t o = args.find("OUT");
      const std::string target = out + args.substr(o + 3, args.find(' ', o) == std::string::npos ? std::string::npos
                                                                                                 : args.find(' ', o) - o - 3);
      args.replace(o, 3, out);
      CAPTURE(args);
      auto r = run_vseg(args + " -q");
      CHECK(r.code == 2);
      const std::string line = first_line(r.out);
      CHECK(line.find(in) != std::string::npos);
      CHECK(line.find(std::string(in) == "big.mha" ? "exceed the float32 range, the first -1e+308 at (0, 0, 0)"
                                                   : "are NaN or infinite, the first nan at (3, 4, 5)") != std::string::npos);
      CHECK(!fs::exists(target));
    }
  }
  // Within float32 but large enough that differences overflow: diffusion's result is checked.
  write_volume(tmp("f38.mha"), cube(3e38));
  auto r = run_vseg("filter diffuse " + shell_quote(tmp("f38.mha")) + " -o " + shell_quote(out) + " -q");
  if (r.code == 0) {
    // a finite result is fine too: read it back
    auto v = convert_volume<float>(read_volume(out));
    for (float x : v.data) REQUIRE(std::isfinite(x));
  } else {
    CHECK(r.code == 2);
    CHECK(r.out.find("diffusion overflowed") != std::string::npos);
    CHECK(!fs::exists(out));
  }
}

TEST_CASE("vseg maxflow: a flow beyond the double range is refused; int64 sums that could overflow run in double") {
  Scratch tmp("vseg_finite");
  write_text(tmp("one.max"), "p max 2 1\nn 1 s\nn 2 t\na 1 2 1e308\n");
  auto r = run_vseg("maxflow " + shell_quote(tmp("one.max")));
  CHECK(r.code == 0);
  CHECK(r.out.find("flow:              1e+308") != std::string::npos);
  write_text(tmp("two.max"), "p max 3 3\nn 1 s\nn 3 t\na 1 2 1e308\na 2 3 1e308\na 1 3 1e308\n");
  r = run_vseg("maxflow " + shell_quote(tmp("two.max")));
  CHECK(r.code == 2);
  CHECK(r.out.find("add up to more than the double range") != std::string::npos);
  CHECK(r.out.find("inf") == std::string::npos);
  // 1100 arcs s -> t of 2^52 each: integral, but their sum passes 2^62 (int64 would overflow).
  std::string g = "p max 2 1100\nn 1 s\nn 2 t\n";
  for (int e = 0; e < 1100; ++e) g += "a 1 2 4503599627370496\n";
  write_text(tmp("wide.max"), g);
  r = run_vseg("maxflow " + shell_quote(tmp("wide.max")));
  CHECK(r.code == 0);
  CHECK_MESSAGE(r.out.find("flow:              4.9539595901075456e+18") != std::string::npos, r.out);
}

TEST_CASE("vseg phantom with a spacing of 1e308: exit 2") {
  Scratch tmp("vseg_finite");
  auto r = run_vseg("phantom sphere --size 8 --spacing 1e308 -o " + shell_quote(tmp("p.mha")) + " -q");
  CHECK(r.code == 2);
  CHECK(r.out.find("squared distances overflow") != std::string::npos);
  CHECK(!fs::exists(tmp("p.mha")));
}
