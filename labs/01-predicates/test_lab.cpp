// Lab 01 tests: the student's predicates against the engine's (vseg::orient3d, vseg::insphere)
// and its stage-C-only exact twins (vseg::orient3d_exact, vseg::insphere_exact).
#include <doctest/doctest.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

#include "delaunay/predicates.hpp"
#include "common/lab.hpp"
#include "lab.hpp"

namespace {

using P = std::array<double, 3>;

using Rng = lab::Rng;
P point(Rng& r) { return {r.uniform(), r.uniform(), r.uniform()}; }

std::vector<std::array<P, 5>> random_cases(std::size_t n, std::uint64_t seed) {
  Rng r{seed};
  std::vector<std::array<P, 5>> out(n);
  for (auto& c : out)
    for (auto& p : c) p = point(r);
  return out;
}

// Three nearly collinear points a, b, c (a on a grid of ulps around (0.5, 0.5)) and any d:
// orient3d is within a few ulps of zero, with both signs over the grid.
std::vector<std::array<P, 4>> orient_sweep() {
  std::vector<std::array<P, 4>> out;
  const double u = 0x1p-53;
  for (int i = 0; i < 64; ++i)
    for (int j = 0; j < 64; ++j)
      out.push_back({P{0.5 + i * u, 0.5 + j * u, 0.0}, P{12, 12, 0}, P{24, 24, 0}, P{1, 3, 2}});
  return out;
}

// A positively oriented tet inscribed in a sphere (centre m, radius ~1, coordinates rounded)
// and e on a grid of ulps around a fifth point of the same sphere.
std::vector<std::array<P, 5>> insphere_sweep() {
  const P m{0.1, 0.2, 0.3};
  auto on = [&](double x, double y, double z) { return P{m[0] + x, m[1] + y, m[2] + z}; };
  P a = on(1, 0, 0), b = on(0, 1, 0), c = on(0, 0, 1), d = on(-1, 0, 0);
  if (vseg::orient3d_exact(a.data(), b.data(), c.data(), d.data()) < 0) std::swap(c, d);
  const P e0 = on(0.6, -0.8, 0);
  std::vector<std::array<P, 5>> out;
  for (int i = -32; i < 32; ++i)
    for (int j = -32; j < 32; ++j) {
      P e = e0;
      for (int k = 0; k < std::abs(i); ++k) e[0] = std::nextafter(e[0], i < 0 ? -1.0 : 2.0);
      for (int k = 0; k < std::abs(j); ++k) e[1] = std::nextafter(e[1], j < 0 ? -2.0 : 1.0);
      out.push_back({a, b, c, d, e});
    }
  return out;
}

// Exactly degenerate inputs: coplanar lattice points, repeated points (orient3d = 0) and the
// corners of a unit cube with a fifth corner (cospherical: insphere = 0).
std::vector<std::array<P, 5>> degenerate_cases() {
  std::vector<std::array<P, 5>> out;
  for (int s = 0; s < 8; ++s) {
    auto pl = [&](double x, double y) { return P{x + s, y - s, (x + 2 * y) + 0.25 * s}; };  // z = x + 2y + const
    out.push_back({pl(0, 0), pl(3, 1), pl(-2, 5), pl(7, -4), P{1.0 * s, 2, 3}});
  }
  const P o{0, 0, 0}, x{1, 0, 0}, y{0, 1, 0}, z{0, 0, 1};
  for (const P& e : {P{1, 1, 0}, P{1, 0, 1}, P{0, 1, 1}, P{1, 1, 1}}) out.push_back({o, x, y, z, e});
  out.push_back({o, x, y, o, z});  // a repeated point
  return out;
}

int sgn(double v) { return (v > 0) - (v < 0); }

}  // namespace

TEST_CASE("step1: naive orient3d and insphere agree with the engine on random input") {
  for (const auto& c : random_cases(20000, 1)) {
    const double* p[5] = {c[0].data(), c[1].data(), c[2].data(), c[3].data(), c[4].data()};
    const double o = lab01::orient3d_naive(p[0], p[1], p[2], p[3]);
    const double ref_o = vseg::orient3d(p[0], p[1], p[2], p[3]);
    REQUIRE(sgn(o) == sgn(ref_o));
    REQUIRE(std::fabs(o - ref_o) <= 1e-12);  // the same determinant, up to rounding
    const double s = lab01::insphere_naive(p[0], p[1], p[2], p[3], p[4]);
    const double ref_s = vseg::insphere(p[0], p[1], p[2], p[3], p[4]);
    REQUIRE(sgn(s) == sgn(ref_s));
    REQUIRE(std::fabs(s - ref_s) <= 1e-12);
  }
}

TEST_CASE("step2: the naive predicates give wrong signs near degeneracy (counted against the exact twin)") {
  int wrong_o = 0, wrong_s = 0, zero_o = 0;
  for (const auto& c : orient_sweep()) {
    const int naive = sgn(lab01::orient3d_naive(c[0].data(), c[1].data(), c[2].data(), c[3].data()));
    const int exact = vseg::orient3d_exact(c[0].data(), c[1].data(), c[2].data(), c[3].data());
    wrong_o += naive != exact;
    zero_o += exact == 0;
  }
  for (const auto& c : insphere_sweep()) {
    const int naive = sgn(lab01::insphere_naive(c[0].data(), c[1].data(), c[2].data(), c[3].data(), c[4].data()));
    const int exact = vseg::insphere_exact(c[0].data(), c[1].data(), c[2].data(), c[3].data(), c[4].data());
    wrong_s += naive != exact;
  }
  MESSAGE("orient3d sweep: " << wrong_o << " of 4096 naive signs wrong (" << zero_o << " exact zeros); "
          "insphere sweep: " << wrong_s << " of 4096 wrong");
  CHECK(wrong_o > 0);
  CHECK(wrong_s > 0);
}

TEST_CASE("step3: exact orient3d by expansion arithmetic equals the engine's exact twin") {
  auto check = [](const P& a, const P& b, const P& c, const P& d) {
    REQUIRE(lab01::orient3d_exact(a.data(), b.data(), c.data(), d.data()) ==
            vseg::orient3d_exact(a.data(), b.data(), c.data(), d.data()));
  };
  for (const auto& c : random_cases(2000, 2)) check(c[0], c[1], c[2], c[3]);
  for (const auto& c : orient_sweep()) check(c[0], c[1], c[2], c[3]);
  int zeros = 0;
  for (const auto& c : degenerate_cases()) {
    check(c[0], c[1], c[2], c[3]);
    zeros += lab01::orient3d_exact(c[0].data(), c[1].data(), c[2].data(), c[3].data()) == 0;
  }
  CHECK(zeros == 9);  // the 8 coplanar quadruples and the repeated point
  // huge and tiny magnitudes inside the exact range
  const P a{1e30, 1e-30, 3}, b{-1e30, 2e-30, 1}, c{5, 1e30, -1e-30}, d{1e-20, 1, 1e30};
  check(a, b, c, d);
  check(a, b, d, c);
}

TEST_CASE("step4: exact insphere equals the engine's exact twin, zero on cospherical points") {
  auto check = [](const std::array<P, 5>& c) {
    REQUIRE(lab01::insphere_exact(c[0].data(), c[1].data(), c[2].data(), c[3].data(), c[4].data()) ==
            vseg::insphere_exact(c[0].data(), c[1].data(), c[2].data(), c[3].data(), c[4].data()));
  };
  for (const auto& c : random_cases(500, 3)) check(c);
  const auto sweep = insphere_sweep();
  for (std::size_t i = 0; i < sweep.size(); i += 4) check(sweep[i]);
  for (const auto& c : degenerate_cases()) check(c);
  const auto cube = degenerate_cases();
  for (std::size_t i = 8; i < 12; ++i)
    CHECK(lab01::insphere_exact(cube[i][0].data(), cube[i][1].data(), cube[i][2].data(), cube[i][3].data(),
                                cube[i][4].data()) == 0);
}

TEST_CASE("step5: filtered predicates: the exact signs, the fallback only near degeneracy") {
  lab01::FilterStats so, ss;
  for (const auto& c : random_cases(20000, 4)) {
    const double* p[5] = {c[0].data(), c[1].data(), c[2].data(), c[3].data(), c[4].data()};
    REQUIRE(lab01::orient3d_filtered(p[0], p[1], p[2], p[3], &so) == vseg::orient3d_exact(p[0], p[1], p[2], p[3]));
    REQUIRE(lab01::insphere_filtered(p[0], p[1], p[2], p[3], p[4], &ss) == vseg::sign_of(vseg::insphere(p[0], p[1], p[2], p[3], p[4])));
  }
  CHECK(so.calls == 20000);
  CHECK(ss.calls == 20000);
  MESSAGE("random input: orient3d fallbacks " << so.exact << ", insphere fallbacks " << ss.exact << " of 20000");
  CHECK(so.exact <= 20);  // random tets are almost never near-flat
  CHECK(ss.exact <= 20);
  lab01::FilterStats sweep_o, sweep_s;
  for (const auto& c : orient_sweep())
    REQUIRE(lab01::orient3d_filtered(c[0].data(), c[1].data(), c[2].data(), c[3].data(), &sweep_o) ==
            vseg::orient3d_exact(c[0].data(), c[1].data(), c[2].data(), c[3].data()));
  for (const auto& c : insphere_sweep())
    REQUIRE(lab01::insphere_filtered(c[0].data(), c[1].data(), c[2].data(), c[3].data(), c[4].data(), &sweep_s) ==
            vseg::insphere_exact(c[0].data(), c[1].data(), c[2].data(), c[3].data(), c[4].data()));
  for (const auto& c : degenerate_cases()) {
    REQUIRE(lab01::orient3d_filtered(c[0].data(), c[1].data(), c[2].data(), c[3].data()) ==
            vseg::orient3d_exact(c[0].data(), c[1].data(), c[2].data(), c[3].data()));
    REQUIRE(lab01::insphere_filtered(c[0].data(), c[1].data(), c[2].data(), c[3].data(), c[4].data()) ==
            vseg::insphere_exact(c[0].data(), c[1].data(), c[2].data(), c[3].data(), c[4].data()));
  }
  MESSAGE("sweeps: orient3d fallbacks " << sweep_o.exact << ", insphere fallbacks " << sweep_s.exact << " of 4096");
  CHECK(sweep_o.exact > 0);  // the filter must not claim certainty it does not have
  CHECK(sweep_s.exact > 0);
}
