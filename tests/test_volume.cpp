// Tests of src/volume basics: geometry transforms, grid validation, conversion, label metrics.
#include <doctest/doctest.h>

#include <cmath>
#include <limits>

#include "volume/label_metrics.hpp"
#include "volume/volume.hpp"

using namespace vseg;

TEST_CASE("Grid: index_to_world and world_to_index are inverse, voxel centres at integer indices") {
  Grid g;
  g.dims = {10, 20, 30};
  g.spacing = {0.5, 0.75, 1.25};
  g.origin = {-12.5, 3.0, 100.0};
  double c = std::cos(0.7), s = std::sin(0.7);
  // rotation about (1,1,1)/sqrt(3) by 0.7 rad (Rodrigues), an oblique direction
  double k = 1 / std::sqrt(3.0), t = 1 - c;
  g.direction.m = {c + k * k * t, k * k * t - k * s, k * k * t + k * s, k * k * t + k * s, c + k * k * t,
                   k * k * t - k * s, k * k * t - k * s, k * k * t + k * s, c + k * k * t};
  CHECK(determinant(g.direction) == doctest::Approx(1.0));
  CHECK(g.index_to_world({0, 0, 0}) == g.origin);
  Vec3 p = g.index_to_world({1, 0, 0});
  CHECK(norm(p - g.origin) == doctest::Approx(0.5));  // one voxel step along i is spacing.x mm
  Vec3 q = g.index_to_world({0, 0, 2});
  CHECK(norm(q - g.origin) == doctest::Approx(2.5));
  for (Vec3 ijk : {Vec3{0, 0, 0}, Vec3{3.25, 7.5, 29}, Vec3{-0.5, 19.5, 0.1}}) {
    Vec3 back = g.world_to_index(g.index_to_world(ijk));
    CHECK(back.x == doctest::Approx(ijk.x));
    CHECK(back.y == doctest::Approx(ijk.y));
    CHECK(back.z == doctest::Approx(ijk.z));
  }
  Mat3 A = g.index_to_world_matrix();
  Vec3 r = A * Vec3{3, 4, 5} + g.origin;
  Vec3 e = g.index_to_world({3, 4, 5});
  CHECK(norm(r - e) < 1e-12);
}

TEST_CASE("validate_grid: rejects bad dims and spacing with a message naming the source") {
  Grid g;
  g.dims = {4, 4, 4};
  CHECK_NOTHROW(validate_grid(g, "ok.nii"));
  auto message = [](const Grid& x) {
    try {
      validate_grid(x, "bad.nii", std::size_t(1) << 30);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  Grid z = g;
  z.dims[1] = 0;
  CHECK(message(z).find("bad.nii: invalid dimensions") == 0);
  Grid big = g;
  big.dims = {1 << 20, 1 << 20, 1 << 20};
  CHECK(message(big).find("exceed the memory limit") != std::string::npos);
  Grid ovf = g;
  ovf.dims = {std::int64_t(1) << 40, std::int64_t(1) << 40, 4};
  CHECK(message(ovf).find("overflow") != std::string::npos);
  for (double sp : {0.0, -1.0, std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity()}) {
    Grid b = g;
    b.spacing.y = sp;
    CHECK(message(b).find("invalid spacing") != std::string::npos);
  }
}

TEST_CASE("convert_volume: rounds to nearest and saturates, keeping geometry") {
  Volume<float> f(3, 1, 1);
  f.spacing = {2, 3, 4};
  f.data = {-1e6f, 2.5f, 70000.7f};
  auto i = convert_volume<std::int16_t>(f);
  CHECK(i.data[0] == -32768);
  CHECK(i.data[1] == 2);  // nearbyint: ties to even
  CHECK(i.data[2] == 32767);
  CHECK(i.spacing == f.spacing);
  auto u = convert_volume<std::uint8_t>(AnyVolume(f));
  CHECK(u.data[0] == 0);
  CHECK(u.data[2] == 255);
}

TEST_CASE("label_scores: precision, recall and F on a known overlap; match_labels renames") {
  Volume<std::int32_t> a(10, 1, 1), b(10, 1, 1);
  // b: label 1 on voxels 0..4, label 2 on 5..9; a: label 1 on 0..5, label 2 on 6..9
  for (int n = 0; n < 10; ++n) {
    b.data[n] = n < 5 ? 1 : 2;
    a.data[n] = n < 6 ? 1 : 2;
  }
  auto s = label_scores(a, b);
  REQUIRE(s.size() == 2);
  CHECK(s[0].label == 1);
  CHECK(s[0].precision == doctest::Approx(5.0 / 6.0));
  CHECK(s[0].recall == doctest::Approx(1.0));
  CHECK(s[0].f_measure == doctest::Approx(2.0 * 5 / 11));
  CHECK(s[1].precision == doctest::Approx(1.0));
  CHECK(s[1].recall == doctest::Approx(4.0 / 5.0));
  Volume<std::int32_t> c = a;
  for (auto& v : c.data) v = v == 1 ? 7 : 9;  // arbitrary cluster numbers
  auto m = match_labels(c, b);
  CHECK(m.data == a.data);
  Volume<std::int32_t> wrong(9, 1, 1);
  CHECK_THROWS_AS(label_scores(wrong, b), Error);
}
