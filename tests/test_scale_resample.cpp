// Tests of the resampler (src/volume/resample) against its direct tensor-product twin, its
// geometry (the image box kept), exactness on polynomials, and of `vseg resample`.
#include <doctest/doctest.h>

#include <omp.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <random>

#include "cli_runner.hpp"
#include "io/volume_io.hpp"
#include "volume/resample.hpp"

using namespace vseg;
namespace fs = std::filesystem;

namespace {

Volume<float> random_volume(std::int64_t nx, std::int64_t ny, std::int64_t nz, unsigned seed) {
  Volume<float> v(nx, ny, nz);
  v.spacing = {0.9, 1.1, 2.0};
  v.origin = {-12.5, 30, 4};
  v.direction = Mat3{{0, 1, 0, -1, 0, 0, 0, 0, 1}};  // a rotation about z
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-1000, 1000);
  for (float& x : v.data) x = u(rng);
  return v;
}

Vec3 centre(const Grid& g) {
  return g.index_to_world({double(g.nx() - 1) / 2, double(g.ny() - 1) / 2, double(g.nz() - 1) / 2});
}

// The world box corner (-1/2, -1/2, -1/2) in index space.
Vec3 box_corner(const Grid& g) { return g.index_to_world({-0.5, -0.5, -0.5}); }

}  // namespace

TEST_CASE("resample: separable passes equal the direct tensor-product sum, every kernel, up and down") {
  const Volume<float> in = random_volume(11, 9, 7, 3);
  for (ResampleKernel k : {ResampleKernel::nearest, ResampleKernel::linear, ResampleKernel::cubic})
    for (const std::array<std::int64_t, 3>& d :
         {std::array<std::int64_t, 3>{22, 18, 14}, {5, 4, 3}, {11, 20, 5}, {1, 1, 1}, {23, 9, 7}}) {
      CAPTURE(resample_kernel_name(k));
      CAPTURE(d[0]);
      CAPTURE(d[1]);
      CAPTURE(d[2]);
      const Grid g = resampled_grid_by_size(in, d);
      const Volume<float> fast = resample(in, g, k), slow = resample_reference(in, g, k);
      REQUIRE(fast.data.size() == slow.data.size());
      CHECK(fast.same_geometry(g));
      double worst = 0;
      for (std::size_t n = 0; n < fast.data.size(); ++n)
        worst = std::max(worst, std::abs(double(fast.data[n]) - double(slow.data[n])));
      CHECK(worst <= 2e-3);  // float rounding of the intermediate passes, values ~1000
      if (k == ResampleKernel::nearest) CHECK(worst == 0);
    }
}

TEST_CASE("resample: the grid keeps the image box (by size) and its centre (by spacing)") {
  const Volume<float> in = random_volume(10, 8, 6, 1);
  const Grid g = resampled_grid_by_size(in, {20, 16, 12});
  CHECK(g.spacing.x == doctest::Approx(0.45));
  CHECK(g.spacing.z == doctest::Approx(1.0));
  CHECK(norm(box_corner(g) - box_corner(in)) < 1e-12);
  CHECK(norm(centre(g) - centre(in)) < 1e-12);
  CHECK(g.direction == in.direction);
  const Grid s = resampled_grid_by_spacing(in, {0.3, 1.1, 0.7});
  CHECK(s.dims == std::array<std::int64_t, 3>{30, 8, 17});  // round(9 / 0.3), 8, round(12 / 0.7)
  CHECK(s.spacing == Vec3{0.3, 1.1, 0.7});
  CHECK(norm(centre(s) - centre(in)) < 1e-12);
  CHECK_THROWS_AS(resampled_grid_by_size(in, {0, 4, 4}), Error);
  CHECK_THROWS_AS(resampled_grid_by_spacing(in, {0.5, -1, 1}), Error);
  Grid shifted = g;
  shifted.origin.x += 0.1;
  CHECK_THROWS_AS(resample(in, shifted, ResampleKernel::linear), Error);
}

TEST_CASE("resample: same grid is the identity; linear and cubic reproduce a linear ramp inside the box") {
  const Volume<float> in = random_volume(9, 8, 7, 5);
  for (ResampleKernel k : {ResampleKernel::nearest, ResampleKernel::linear, ResampleKernel::cubic}) {
    const Volume<float> same = resample(in, in.grid(), k);
    CHECK(same.data == std::vector<float>(in.data.begin(), in.data.end()));
  }
  Volume<float> ramp(12, 10, 8);
  ramp.spacing = {1, 1.5, 2};
  for (std::int64_t k = 0; k < 8; ++k)
    for (std::int64_t j = 0; j < 10; ++j)
      for (std::int64_t i = 0; i < 12; ++i) ramp(i, j, k) = float(3 * i - 2 * j + 5 * k);
  const Grid g = resampled_grid_by_size(ramp, {27, 13, 19});
  for (ResampleKernel k : {ResampleKernel::linear, ResampleKernel::cubic}) {
    const Volume<float> r = resample(ramp, g, k);
    const std::int64_t margin = k == ResampleKernel::cubic ? 2 : 1;  // clamped taps beyond the border
    double worst = 0;
    for (std::int64_t kk = 0; kk < r.nz(); ++kk)
      for (std::int64_t jj = 0; jj < r.ny(); ++jj)
        for (std::int64_t ii = 0; ii < r.nx(); ++ii) {
          const Vec3 x = ramp.world_to_index(r.index_to_world({double(ii), double(jj), double(kk)}));
          if (x.x < double(margin - 1) || x.y < double(margin - 1) || x.z < double(margin - 1) ||
              x.x > double(ramp.nx() - margin) || x.y > double(ramp.ny() - margin) || x.z > double(ramp.nz() - margin))
            continue;
          worst = std::max(worst, std::abs(double(r(ii, jj, kk)) - (3 * x.x - 2 * x.y + 5 * x.z)));
        }
    CHECK(worst < 1e-4);
  }
}

TEST_CASE("resample: the result does not depend on the thread count") {
  const Volume<float> in = random_volume(33, 17, 9, 7);
  const Grid g = resampled_grid_by_size(in, {50, 40, 20});
  omp_set_num_threads(1);
  const Volume<float> one = resample(in, g, ResampleKernel::cubic);
  omp_set_num_threads(2);
  const Volume<float> two = resample(in, g, ResampleKernel::cubic);
  CHECK(one.data == std::vector<float>(two.data.begin(), two.data.end()));
}

TEST_CASE("vseg resample: keeps the voxel type and writes the grid; bad requests exit 2 with nothing written") {
  const fs::path d = fs::temp_directory_path() / ("vseg_resample_" + std::to_string(::getpid()));
  fs::create_directories(d);
  const std::string D = d.string() + "/";
  Volume<std::int16_t> v(8, 6, 4);
  v.spacing = {1, 1, 2};
  for (std::size_t n = 0; n < v.data.size(); ++n) v.data[n] = std::int16_t(int(n % 50) * 20 - 400);
  write_volume(D + "in.nii", v);
  const auto r = vseg::testing::run_vseg("resample " + D + "in.nii -o " + D + "out.nii.gz --size 16,12,8 --quiet");
  CAPTURE(r.out);
  REQUIRE(r.code == 0);
  const AnyVolume out = read_volume(D + "out.nii.gz");
  CHECK(dtype_of(out) == DType::i16);
  CHECK(grid_of(out).dims == std::array<std::int64_t, 3>{16, 12, 8});
  CHECK(grid_of(out).spacing.z == doctest::Approx(1.0));
  const auto s = vseg::testing::run_vseg("resample " + D + "in.nii -o " + D + "s.nii --spacing 0.5,0.5,1 --interpolation nearest");
  REQUIRE(s.code == 0);
  CHECK(grid_of(read_volume(D + "s.nii")).dims == std::array<std::int64_t, 3>{16, 12, 8});
  for (const std::string& bad : {std::string("--size 16,12"), std::string("--size 16,12,8 --spacing 1,1,1"),
                                 std::string("--size 0,4,4"), std::string("--spacing 1,x,1"),
                                 std::string("--size 4,4,4 --interpolation quadratic"), std::string("")}) {
    CAPTURE(bad);
    const auto e = vseg::testing::run_vseg_split("resample " + D + "in.nii -o " + D + "bad.nii " + bad);
    CHECK(e.code == 2);
    CHECK(e.err.rfind("vseg resample: ", 0) == 0);
    CHECK_FALSE(fs::exists(D + "bad.nii"));
  }
  const auto m = vseg::testing::run_vseg_split("resample " + D + "missing.nii -o " + D + "bad.nii --size 4,4,4");
  CHECK(m.code == 2);
  CHECK(m.err.find("missing.nii") != std::string::npos);
  fs::remove_all(d);
}
