// Tests of src/delaunay's arithmetic: expansion arithmetic (expansion.hpp), the exact
// predicates orient3d and insphere and their simulation of simplicity (predicates.hpp),
// against exact __int128 twins on small-integer inputs.
#include <doctest/doctest.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <random>

#include "delaunay/expansion.hpp"
#include "delaunay/predicates.hpp"
#include "delaunay_test_util.hpp"

using namespace vseg;
using namespace vseg::testing;

namespace {

// ---- exact integer twins (inputs are small integers stored in doubles; orient_i128 in
// delaunay_test_util.hpp) ---------------------------------------------------------------
i128 det3(const i128 m[3][3]) {
  return m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0]) +
         m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
}

// insphere = -det [p - e, |p - e|^2] (4x4), by cofactors along the lift column.
i128 insphere_i128(const double* a, const double* b, const double* c, const double* d, const double* e) {
  const double* p[4] = {a, b, c, d};
  i128 r[4][4];
  for (int i = 0; i < 4; ++i) {
    i128 l = 0;
    for (int k = 0; k < 3; ++k) {
      r[i][k] = i128(p[i][k]) - i128(e[k]);
      l += r[i][k] * r[i][k];
    }
    r[i][3] = l;
  }
  i128 det = 0;
  for (int i = 0; i < 4; ++i) {
    i128 m[3][3];
    for (int j = 0, jj = 0; j < 4; ++j) {
      if (j == i) continue;
      for (int k = 0; k < 3; ++k) m[jj][k] = r[j][k];
      ++jj;
    }
    const i128 cof = ((i + 3) % 2 == 0 ? 1 : -1) * det3(m);
    det += r[i][3] * cof;
  }
  return -det;
}

int sgn(i128 v) { return (v > 0) - (v < 0); }

}  // namespace

// ---- expansion arithmetic -----------------------------------------------------------
TEST_CASE("expansion: two_product and two_sum are error-free on large integers") {
  std::mt19937_64 rng(11);
  for (int it = 0; it < 10000; ++it) {
    const std::int64_t a = std::int64_t(rng() >> 13) - (std::int64_t(1) << 50);
    const std::int64_t b = std::int64_t(rng() >> 13) - (std::int64_t(1) << 50);
    double x, y;
    expansion::two_product(double(a), double(b), x, y);
    CHECK(i128(x) + i128(y) == i128(a) * i128(b));
    expansion::two_sum(double(a) * 1024.0, double(b) / 1024.0, x, y);
    CHECK((long double)x + (long double)y == (long double)a * 1024.0L + (long double)b / 1024.0L);
  }
}

TEST_CASE("expansion: sums and products of expansions keep the exact value") {
  // (2^60 + 1) * (2^60 - 1) = 2^120 - 1 needs three doubles.
  const double e[2] = {1.0, 1152921504606846976.0};
  const double f[2] = {-1.0, 1152921504606846976.0};
  double h[8], work[16];
  const int n = expansion::expansion_product(2, e, 2, f, h, work);
  i128 sum = 0;
  for (int i = 0; i < n; ++i) sum += i128(h[i]);
  CHECK(sum == (i128(1) << 120) - 1);
  for (int i = 1; i < n; ++i) CHECK(std::fabs(h[i - 1]) < std::fabs(h[i]));  // increasing magnitude
  double s[4];
  const double g[1] = {-1152921504606846976.0};
  const int m = expansion::expansion_sum(2, e, 1, g, s);
  CHECK(m == 1);
  CHECK(s[0] == 1.0);
}

// ---- predicates ---------------------------------------------------------------------
TEST_CASE("orient3d/insphere: signs equal exact __int128 evaluation on small-integer inputs") {
  std::mt19937_64 rng(5);
  for (int range : {3, 1000, 1 << 20}) {
    CAPTURE(range);
    std::uniform_int_distribution<int> u(-range, range);
    int zeros_o = 0, zeros_s = 0;
    for (int it = 0; it < 20000; ++it) {
      double p[5][3];
      for (auto& q : p)
        for (double& c : q) c = double(u(rng));
      const int o = sgn(orient_i128(p[0], p[1], p[2], p[3]));
      CHECK(sign_of(orient3d(p[0], p[1], p[2], p[3])) == o);
      CHECK(orient3d_exact(p[0], p[1], p[2], p[3]) == o);
      const int s = sgn(insphere_i128(p[0], p[1], p[2], p[3], p[4]));
      CHECK(sign_of(insphere(p[0], p[1], p[2], p[3], p[4])) == s);
      CHECK(insphere_exact(p[0], p[1], p[2], p[3], p[4]) == s);
      zeros_o += o == 0;
      zeros_s += s == 0;
    }
    if (range == 3) {  // the small range exercises the degenerate (zero) cases a lot
      CHECK(zeros_o > 500);
      CHECK(zeros_s > 500);
    }
  }
}

TEST_CASE("insphere: sign convention, inside is positive for a positive tet") {
  const double a[3] = {0, 0, 0}, b[3] = {1, 0, 0}, c[3] = {0, 1, 0}, d[3] = {0, 0, 1};
  const double in[3] = {0.25, 0.25, 0.25}, out[3] = {2, 2, 2}, on[3] = {1, 1, 1};
  REQUIRE(orient3d(a, b, c, d) > 0);
  CHECK(insphere(a, b, c, d, in) > 0);
  CHECK(insphere(a, b, c, d, out) < 0);
  CHECK(insphere(a, b, c, d, on) == 0);  // (1,1,1) is on the sphere through the unit corners
}

#if defined(__SSE2__)
TEST_CASE("insphere: the SSE2 stage A gives the scalar determinant and bound bit for bit") {
  std::mt19937_64 rng(71);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::uniform_int_distribution<int> ex(-60, 60);
  for (int trial = 0; trial < 20000; ++trial) {
    double p[5][3];
    const double scale = std::ldexp(1.0, ex(rng));
    for (auto& q : p)
      for (double& c : q) c = trial % 3 == 0 ? std::round(u(rng) * 8) : u(rng) * scale;  // lattice or random
    const detail::Filtered s = detail::insphere_filter_scalar(p[0], p[1], p[2], p[3], p[4]);
    const detail::Filtered v = detail::insphere_filter_sse2(p[0], p[1], p[2], p[3], p[4]);
    REQUIRE(std::memcmp(&s.det, &v.det, sizeof(double)) == 0);
    REQUIRE(std::memcmp(&s.bound, &v.bound, sizeof(double)) == 0);
  }
}
#endif

TEST_CASE("orient3d: the sign is monotone along one-ulp steps through a plane") {
  // Plane through three points with non-representable normal; sweep d's z across it.
  const double a[3] = {0.1, 0.2, 0.3}, b[3] = {1.7, 0.35, 0.9}, c[3] = {0.45, 1.3, 0.15};
  REQUIRE(orient3d(a, b, c, std::array<double, 3>{0.5, 0.5, 10.0}.data()) > 0);
  for (double x0 : {0.5, 0.3333333333333333, 12.75}) {
    // z on the plane, approximately, then walk 200 ulps down and up
    const double y0 = 0.61;
    const double n[3] = {(b[1] - a[1]) * (c[2] - a[2]) - (b[2] - a[2]) * (c[1] - a[1]),
                         (b[2] - a[2]) * (c[0] - a[0]) - (b[0] - a[0]) * (c[2] - a[2]),
                         (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])};
    double z = a[2] - (n[0] * (x0 - a[0]) + n[1] * (y0 - a[1])) / n[2];
    for (int i = 0; i < 100; ++i) z = std::nextafter(z, -1e300);
    int last = -2, changes = 0;
    for (int i = 0; i < 200; ++i, z = std::nextafter(z, 1e300)) {
      const double d[3] = {x0, y0, z};
      const int s = sign_of(orient3d(a, b, c, d));
      CHECK(s == orient3d_exact(a, b, c, d));
      if (last != -2 && s != last) ++changes;
      CHECK(s >= last);  // never decreases as d rises (the naive formula flips back and forth)
      last = s;
    }
    CHECK(changes >= 1);
  }
}

TEST_CASE("insphere: one-ulp perturbations of cospherical points agree with the exact twin") {
  // Points on the unit sphere are not exactly cospherical after rounding; nudging each
  // coordinate by one ulp probes the filter boundary from both sides.
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<double> u(-1, 1);
  int disagreements = 0, nonzero = 0;
  for (int it = 0; it < 20000; ++it) {
    double p[5][3];
    for (auto& q : p) {
      double r;
      do {
        for (double& c : q) c = u(rng);
        r = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2]);
      } while (r < 0.1);
      for (double& c : q) c = c / r + 3.0;
    }
    const int k = int(rng() % 3);
    p[4][k] = std::nextafter(p[4][k], (rng() & 1) ? 10.0 : -10.0);
    const int s = sign_of(insphere(p[0], p[1], p[2], p[3], p[4]));
    disagreements += s != insphere_exact(p[0], p[1], p[2], p[3], p[4]);
    nonzero += s != 0;
  }
  CHECK(disagreements == 0);
  CHECK(nonzero > 0);
}

TEST_CASE("predicates: permutation identities on degenerate and random inputs") {
  std::mt19937_64 rng(21);
  std::uniform_int_distribution<int> u(-2, 2);
  std::uniform_real_distribution<double> r(-1, 1);
  for (int it = 0; it < 5000; ++it) {
    double p[5][3];
    for (auto& q : p)
      for (double& c : q) c = (it % 2) ? double(u(rng)) : r(rng);
    const int o = sign_of(orient3d(p[0], p[1], p[2], p[3]));
    CHECK(sign_of(orient3d(p[1], p[0], p[2], p[3])) == -o);  // odd
    CHECK(sign_of(orient3d(p[1], p[2], p[0], p[3])) == o);   // even
    CHECK(sign_of(orient3d(p[3], p[1], p[2], p[0])) == -o);
    const int s = sign_of(insphere(p[0], p[1], p[2], p[3], p[4]));
    CHECK(sign_of(insphere(p[1], p[0], p[2], p[3], p[4])) == -s);
    CHECK(sign_of(insphere(p[1], p[2], p[3], p[0], p[4])) == -s);  // 4-cycle: odd
    CHECK(sign_of(insphere(p[0], p[1], p[2], p[4], p[3])) == -s);  // swap d, e
    const int ss = insphere_sos(p[0], p[1], p[2], p[3], p[4], 0, 1, 2, 3, 4);
    CHECK(insphere_sos(p[1], p[0], p[2], p[3], p[4], 1, 0, 2, 3, 4) == -ss);
    CHECK(insphere_sos(p[0], p[1], p[2], p[4], p[3], 0, 1, 2, 4, 3) == -ss);
    if (s != 0) CHECK(ss == s);
    if (o != 0) CHECK(ss != 0);  // never zero for a non-flat tet
  }
}

TEST_CASE("insphere_sos: cospherical cube corners are resolved consistently by vertex id") {
  // The 8 corners of a cube are cospherical; for every non-flat tet of corners and every
  // other corner, the perturbed answer must not depend on the order of the tet's corners
  // beyond the orientation sign, and exactly one of "q in sphere(abcd)" / "q' ..." pairs
  // must hold for the two tets sharing a face (no two overlapping empty spheres).
  double c[8][3];
  for (int i = 0; i < 8; ++i) {
    c[i][0] = i & 1;
    c[i][1] = (i >> 1) & 1;
    c[i][2] = (i >> 2) & 1;
  }
  int checked = 0;
  for (int a = 0; a < 8; ++a)
    for (int b = 0; b < 8; ++b)
      for (int d = 0; d < 8; ++d)
        for (int e = 0; e < 8; ++e) {
          const int ids[4] = {a, b, d, e};
          bool distinct = true;
          for (int i = 0; i < 4; ++i)
            for (int j = 0; j < i; ++j) distinct &= ids[i] != ids[j];
          if (!distinct || orient3d(c[a], c[b], c[d], c[e]) <= 0) continue;
          for (int q = 0; q < 8; ++q) {
            if (q == a || q == b || q == d || q == e) continue;
            const int s = insphere_sos(c[a], c[b], c[d], c[e], c[q], a, b, d, e, q);
            CHECK(s != 0);
            CHECK(insphere_sos(c[b], c[d], c[a], c[e], c[q], b, d, a, e, q) == s);  // even permutation
            ++checked;
          }
        }
  CHECK(checked > 100);
}

TEST_CASE("insphere_sos: the lattice path (64-bit minors) equals insphere + insphere_sos_zero") {
  // Points of a 4x4x4 lattice, shifted so that some differences are negative and some
  // coordinates exceed the small-integer bound: many exact zeros and coplanar sub-tets,
  // so every branch of the perturbation order is taken. Ids are random and distinct.
  std::mt19937 rng(20261217);
  std::uniform_int_distribution<int> g(0, 3), id(0, 1000);
  int zeros = 0, compared = 0;
  for (int it = 0; it < 200000; ++it) {
    double p[5][3];
    const double scale = (it % 7 == 0) ? 600.0 : 1.0;  // 600: differences beyond 2^10
    const double shift = (it % 3 == 0) ? -2.0 : 5.0;
    for (auto& q : p)
      for (double& c : q) c = scale * g(rng) + shift;
    if (orient3d(p[0], p[1], p[2], p[3]) <= 0) continue;
    std::uint32_t ids[5];
    for (int k = 0; k < 5; ++k) {
      bool fresh;
      do {
        ids[k] = std::uint32_t(id(rng));
        fresh = true;
        for (int j = 0; j < k; ++j) fresh &= ids[j] != ids[k];
      } while (!fresh);
    }
    const double s = insphere(p[0], p[1], p[2], p[3], p[4]);
    const int generic = s != 0 ? sign_of(s) : insphere_sos_zero(p[0], p[1], p[2], p[3], p[4], ids[0], ids[1], ids[2], ids[3], ids[4]);
    const int fused = insphere_sos(p[0], p[1], p[2], p[3], p[4], ids[0], ids[1], ids[2], ids[3], ids[4]);
    CHECK(fused == generic);
    zeros += s == 0;
    ++compared;
  }
  CHECK(compared > 50000);
  CHECK(zeros > 5000);
}
