// Tests of the cluster CLI commands (vseg maxflow / gmm / cut) and grid_segmentation.
#include <doctest/doctest.h>

#include "cli_runner.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>
#include <unistd.h>

#include "cluster/grid_segmentation.hpp"
#include "cluster/samples.hpp"
#include "io/volume_io.hpp"

using namespace vseg;
using namespace vseg::cluster;
namespace fs = std::filesystem;

namespace {

using Run = vseg::testing::CliRun;
Run run(const std::string& args) { return vseg::testing::run_vseg(args); }

fs::path tmpdir() {
  fs::path d = fs::temp_directory_path() / ("vseg_cluster_cli_" + std::to_string(::getpid()));
  fs::create_directories(d);
  return d;
}

double field(const std::string& out, const std::string& key) {
  std::size_t p = out.find(key);
  REQUIRE_MESSAGE(p != std::string::npos, out);
  return std::stod(out.substr(p + key.size()));
}

float noisy_sphere(int i, int j, int k, SplitMix64& rng) {
  double r = std::sqrt(std::pow(i - 12.0, 2) + std::pow(j - 12.0, 2) + std::pow(k - 8.0, 2));
  double g = std::sqrt(-2 * std::log(1 - rng.uniform())) * std::cos(6.283185307 * rng.uniform());
  return float((r < 6 ? 100.0 : 20.0) + 25.0 * g);
}

}  // namespace

TEST_CASE("vseg maxflow: DIMACS file gives the flow and the source side") {
  fs::path d = tmpdir();
  std::ofstream(d / "g.max") << "c example\np max 6 8\nn 1 s\nn 6 t\n"
                                "a 1 2 5\na 1 3 15\na 2 4 5\na 2 5 5\na 3 4 5\na 3 5 5\na 4 6 15\na 5 6 5\n";
  Run r = run("maxflow " + (d / "g.max").string());
  CHECK(r.code == 0);
  CHECK(field(r.out, "flow:") == 15);
  // Residual-reachable from s: {1, 3} (arc 1->2 and 2->5 ... saturated) -> 2 nodes with s.
  CHECK(field(r.out, "source-side nodes:") == 2);
  std::ofstream(d / "bad.max") << "p max 3 1\nn 1 s\nn 3 t\na 1 9 2\n";
  Run b = run("maxflow " + (d / "bad.max").string());
  CHECK(b.code == 2);
  CHECK(b.out.find("bad.max:4: arc head 9 is outside 1..3") != std::string::npos);
  fs::remove_all(d);
}

TEST_CASE("vseg gmm: two blobs, weights column, BIC when k is omitted") {
  fs::path d = tmpdir();
  SplitMix64 rng(3);
  {
    std::ofstream f(d / "s.txt");
    f << "# x y weight\n";
    for (int i = 0; i < 4000; ++i) {
      bool a = i % 4 != 0;
      double g1 = std::sqrt(-2 * std::log(1 - rng.uniform())) * std::cos(6.283185307 * rng.uniform());
      double g2 = std::sqrt(-2 * std::log(1 - rng.uniform())) * std::cos(6.283185307 * rng.uniform());
      f << (a ? 10 : 30) + g1 << ", " << (a ? 5 : -5) + 0.5 * g2 << ", 1\n";
    }
  }
  Run r = run("gmm " + (d / "s.txt").string() + " --classes 2 --weights");
  CHECK(r.code == 0);
  CHECK(r.out.find("k: 2") != std::string::npos);
  CHECK(r.out.find("(weighted)") != std::string::npos);
  CHECK(std::isfinite(field(r.out, "avg log-likelihood:")));
  Run s = run("gmm " + (d / "s.txt").string() + " --weights --max-classes 4");
  CHECK(s.code == 0);
  CHECK(s.out.find("k: 2") != std::string::npos);
  CHECK(s.out.find("bic k=4:") != std::string::npos);
  std::ofstream(d / "bad.txt") << "1 2\n3\n";
  Run b = run("gmm " + (d / "bad.txt").string() + " --classes 1");
  CHECK(b.code == 2);
  CHECK(b.out.find("line 2: expected 2 numbers, found 1") != std::string::npos);
  fs::remove_all(d);
}

TEST_CASE("vseg gmm: --classes 3 fits three components; the old --k and --kmax are refused") {
  fs::path d = tmpdir();
  SplitMix64 rng(11);
  {
    std::ofstream f(d / "three.txt");
    for (int i = 0; i < 3000; ++i) {
      double g = std::sqrt(-2 * std::log(1 - rng.uniform())) * std::cos(6.283185307 * rng.uniform());
      f << 20.0 * (i % 3) + g << "\n";  // blobs at 0, 20, 40, sd 1
    }
  }
  const std::string s = (d / "three.txt").string();
  Run r = run("gmm " + s + " --classes 3 --iterations 300 --seed 2");
  REQUIRE_MESSAGE(r.code == 0, r.out);
  CHECK(r.out.find("k: 3") != std::string::npos);
  CHECK(r.out.find("bic k=") == std::string::npos);  // the count was given, not selected
  std::vector<double> means;
  for (std::size_t p = r.out.find("mean:"); p != std::string::npos; p = r.out.find("mean:", p + 1))
    means.push_back(std::stod(r.out.substr(p + 5)));
  REQUIRE(means.size() == 3);
  std::sort(means.begin(), means.end());
  CHECK(std::abs(means[0]) < 0.15);  // 1000 samples of sd 1: standard error 0.03
  CHECK(means[1] == doctest::Approx(20).epsilon(0.01));
  CHECK(means[2] == doctest::Approx(40).epsilon(0.01));
  Run k = run("gmm " + s + " --k 3");
  CHECK(k.code == 2);
  CHECK(k.out.find("unknown option --k ") != std::string::npos);
  CHECK(run("gmm " + s + " --kmax 4").code == 2);
  CHECK(run("gmm " + s + " --max-iter 10").code == 2);
  fs::remove_all(d);
}

TEST_CASE("vseg fcm: labels 1..K ordered by intensity, old option names refused") {
  fs::path d = tmpdir();
  Volume<float> v(30, 20, 10);
  v.spacing = {1, 1, 2};
  SplitMix64 rng(8);
  // three slabs along x at intensities 90, 10, 50 (not in intensity order), noise sd 3
  auto level = [](int i) { return i < 10 ? 90.0 : i < 20 ? 10.0 : 50.0; };
  for (int k = 0; k < 10; ++k)
    for (int j = 0; j < 20; ++j)
      for (int i = 0; i < 30; ++i) {
        double g = std::sqrt(-2 * std::log(1 - rng.uniform())) * std::cos(6.283185307 * rng.uniform());
        v(i, j, k) = float(level(i) + 3 * g);
      }
  write_volume((d / "in.nii").string(), v);
  Run r = run("fcm " + (d / "in.nii").string() + " --classes 3 --fuzziness 2 --iterations 50 -o " +
              (d / "lab.nii").string() + " --quiet");
  REQUIRE_MESSAGE(r.code == 0, r.out);
  Volume<std::uint8_t> lab = convert_volume<std::uint8_t>(read_volume((d / "lab.nii").string()));
  REQUIRE(lab.same_geometry(v));
  std::size_t wrong = 0;
  for (int k = 0; k < 10; ++k)
    for (int j = 0; j < 20; ++j)
      for (int i = 0; i < 30; ++i) {
        const int want = level(i) == 10.0 ? 1 : level(i) == 50.0 ? 2 : 3;  // by increasing intensity
        wrong += lab(i, j, k) != want;
      }
  CHECK(wrong == 0);
  // the printed centres increase
  std::size_t c = r.out.find("centres");
  REQUIRE(c != std::string::npos);
  std::istringstream centres(r.out.substr(c + 7));
  double c1, c2, c3;
  centres >> c1 >> c2 >> c3;
  CHECK(c1 == doctest::Approx(10).epsilon(0.05));
  CHECK(c2 == doctest::Approx(50).epsilon(0.05));
  CHECK(c3 == doctest::Approx(90).epsilon(0.05));
  CHECK(run("fcm " + (d / "in.nii").string() + " --m 2 -o " + (d / "x.nii").string()).code == 2);
  CHECK(run("fcm " + (d / "in.nii").string() + " --max-iter 5 -o " + (d / "x.nii").string()).code == 2);
  CHECK(!fs::exists(d / "x.nii"));
  fs::remove_all(d);
}

TEST_CASE("segment_grid: noisy two-class sphere, alpha-expansion beats the GMM labels") {
  const int nx = 24, ny = 24, nz = 16;
  SplitMix64 rng(5);
  std::vector<float> I(nx * ny * nz);
  std::vector<std::uint32_t> truth(I.size());
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        std::size_t p = i + nx * (j + ny * std::size_t(k));
        I[p] = noisy_sphere(i, j, k, rng);
        truth[p] = std::sqrt(std::pow(i - 12.0, 2) + std::pow(j - 12.0, 2) + std::pow(k - 8.0, 2)) < 6 ? 1 : 0;
      }
  GridSegmentationOptions o;
  o.classes = 2;
  o.lambda = 2.0;
  GridSegmentation s = segment_grid({nx, ny, nz}, {1, 1, 1}, I.data(), o);
  std::size_t ok = 0, ok0 = 0;
  for (std::size_t p = 0; p < I.size(); ++p) ok += s.labels[p] == truth[p], ok0 += s.gmm_labels[p] == truth[p];
  CAPTURE(ok0);
  CHECK(s.model.means[0] == doctest::Approx(20).epsilon(0.1));
  CHECK(s.model.means[1] == doctest::Approx(100).epsilon(0.05));
  CHECK(s.energy < s.energy_init);
  CHECK(ok > 0.99 * I.size());
  CHECK(ok > ok0);
}

TEST_CASE("vseg cut: segments a NIfTI volume into a label volume on the same grid") {
  fs::path d = tmpdir();
  Volume<float> v(24, 24, 16);
  v.spacing = {0.8, 0.8, 1.5};
  SplitMix64 rng(6);
  for (int k = 0; k < 16; ++k)
    for (int j = 0; j < 24; ++j)
      for (int i = 0; i < 24; ++i) v(i, j, k) = noisy_sphere(i, j, k, rng);
  write_volume((d / "in.nii").string(), v);
  Run r = run("cut " + (d / "in.nii").string() + " --classes 2 -o " + (d / "lab.nii.gz").string() + " --quiet");
  REQUIRE_MESSAGE(r.code == 0, r.out);
  Volume<std::uint8_t> lab = convert_volume<std::uint8_t>(read_volume((d / "lab.nii.gz").string()));
  CHECK(lab.same_geometry(v));
  std::size_t inside = 0;
  for (auto x : lab.data) inside += x == 1;
  double want = 4.0 / 3.0 * 3.14159265 * 216 / (0.8 * 0.8 * 1.5) * (0.8 * 0.8 * 1.5);  // r = 6 voxels
  CHECK(double(inside) == doctest::Approx(want).epsilon(0.15));
  Run b = run("cut " + (d / "in.nii").string() + " -o " + (d / "x.nii").string());
  CHECK(b.code == 2);
  fs::remove_all(d);
}
