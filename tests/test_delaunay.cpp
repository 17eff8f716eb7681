// Tests of src/delaunay: expansion arithmetic, exact predicates and their simulation of
// simplicity, the spatial sort, and the triangulation (validators, degenerate families,
// batches, relocation, queries, CLI).
#include <doctest/doctest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <set>
#include <string>

#include "core/error.hpp"
#include "delaunay/expansion.hpp"
#include "delaunay/predicates.hpp"
#include "delaunay/spatial_sort.hpp"
#include "delaunay/triangulation.hpp"
#include "delaunay/validate.hpp"

using namespace vseg;
using i128 = __int128;

namespace {

// ---- exact integer twins (inputs are small integers stored in doubles) -------------
i128 orient_i128(const double* a, const double* b, const double* c, const double* d) {
  i128 u[3], v[3], w[3];
  for (int i = 0; i < 3; ++i) {
    u[i] = i128(b[i]) - i128(a[i]);
    v[i] = i128(c[i]) - i128(a[i]);
    w[i] = i128(d[i]) - i128(a[i]);
  }
  return u[0] * (v[1] * w[2] - v[2] * w[1]) - u[1] * (v[0] * w[2] - v[2] * w[0]) + u[2] * (v[0] * w[1] - v[1] * w[0]);
}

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

Points random_points(std::size_t n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Points p;
  for (std::size_t i = 0; i < n; ++i) p.push_back({u(rng), u(rng), u(rng)});
  return p;
}

Points grid_points(int n) {
  Points p;
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) p.push_back({double(i), double(j), double(k)});
  return p;
}

// The finite tets as sorted quadruples of input indices (comparable across constructions).
std::vector<std::array<std::uint32_t, 4>> tet_set(const Triangulation& t) {
  std::vector<std::array<std::uint32_t, 4>> s;
  for (TetId i = 0; i < t.num_slots(); ++i) {
    if (!t.is_live(i) || t.is_ghost(i)) continue;
    std::array<std::uint32_t, 4> q;
    for (int k = 0; k < 4; ++k) q[k] = t.input_id[t.tet_v[4 * i + k]];
    std::sort(q.begin(), q.end());
    s.push_back(q);
  }
  std::sort(s.begin(), s.end());
  return s;
}

void require_valid(const Triangulation& t, bool brute) {
  const ValidationReport r = validate(t);
  INFO(r.summary());
  REQUIRE(r.ok());
  if (brute) {
    const ValidationReport b = check_empty_spheres(t);
    INFO(b.summary());
    REQUIRE(b.ok());
  }
}

// 6 x the volume of the finite tets, exactly, for integer input.
i128 six_volume(const Triangulation& t) {
  i128 v = 0;
  for (TetId i = 0; i < t.num_slots(); ++i)
    if (t.is_live(i) && !t.is_ghost(i))
      v += orient_i128(t.point(t.tet_v[4 * i]), t.point(t.tet_v[4 * i + 1]), t.point(t.tet_v[4 * i + 2]),
                       t.point(t.tet_v[4 * i + 3]));
  return v;
}

}  // namespace

// ---- expansion arithmetic -------------------------------------------------------------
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

// ---- spatial sort -----------------------------------------------------------------------
TEST_CASE("hilbert_index: a bijection whose consecutive cells are face neighbours") {
  const int bits = 3, n = 1 << bits;
  std::vector<std::array<int, 3>> cell(n * n * n, {-1, -1, -1});
  for (int x = 0; x < n; ++x)
    for (int y = 0; y < n; ++y)
      for (int z = 0; z < n; ++z) {
        const std::uint64_t h = hilbert_index(x, y, z, bits);
        REQUIRE(h < cell.size());
        CHECK(cell[h][0] == -1);
        cell[h] = {x, y, z};
      }
  for (std::size_t h = 1; h < cell.size(); ++h) {
    const int d = std::abs(cell[h][0] - cell[h - 1][0]) + std::abs(cell[h][1] - cell[h - 1][1]) +
                  std::abs(cell[h][2] - cell[h - 1][2]);
    CHECK(d == 1);
  }
}

TEST_CASE("hilbert_index: the automaton equals Skilling's transform on every cell up to 2^7, and at 21 bits") {
  std::size_t differ = 0;
  for (int bits = 1; bits <= 7; ++bits) {
    const std::uint32_t n = 1u << bits;
    for (std::uint32_t x = 0; x < n; ++x)
      for (std::uint32_t y = 0; y < n; ++y)
        for (std::uint32_t z = 0; z < n; ++z) differ += hilbert_index(x, y, z, bits) != hilbert_index_reference(x, y, z, bits);
  }
  CHECK(differ == 0);
  std::mt19937_64 rng(5);
  for (int i = 0; i < 100000; ++i) {
    const std::uint32_t x = rng() & 0x1fffff, y = rng() & 0x1fffff, z = rng() & 0x1fffff;
    differ += hilbert_index(x, y, z, 21) != hilbert_index_reference(x, y, z, 21);
  }
  CHECK(differ == 0);
}

TEST_CASE("brio_sort: a deterministic permutation in rounds of doubling size, short steps inside them") {
  const Points p = random_points(20000, 3);
  std::vector<std::uint32_t> a(p.size()), b;
  for (std::size_t i = 0; i < a.size(); ++i) a[i] = std::uint32_t(i);
  const PointView view{p.x.data(), p.y.data(), p.z.data(), 1};
  BrioRounds rounds;
  brio_sort(view, a, {}, &rounds);
  b.resize(p.size());
  for (std::size_t i = 0; i < b.size(); ++i) b[i] = std::uint32_t(i);
  brio_sort(view, b);
  CHECK(a == b);
  std::vector<std::uint32_t> s = a;
  std::sort(s.begin(), s.end());
  for (std::size_t i = 0; i < s.size(); ++i) REQUIRE(s[i] == i);
  // 20000 points, min_round 1000: 6 rounds, the last holding about half of them, the first
  // (20000 / 32 expected) at most about min_round.
  const std::vector<std::size_t>& ends = rounds.ends;
  REQUIRE(ends.size() == 6);
  CHECK(ends.back() == p.size());
  CHECK(std::is_sorted(ends.begin(), ends.end()));
  const double last = double(ends[5] - ends[4]), before = double(ends[4] - ends[3]);
  CHECK(std::abs(last - 10000.0) < 500.0);  // binomial: sigma ~ 71
  CHECK(std::abs(before - 5000.0) < 400.0);
  CHECK(ends[0] < 1000);
  // Every round is Hilbert-ordered: mean step far below random (~0.66), largest in the
  // smallest rounds (sparser points).
  for (std::size_t r = 3; r < ends.size(); ++r) {
    double step = 0;
    for (std::size_t i = ends[r - 1] + 1; i < ends[r]; ++i) {
      const Vec3 d = p[a[i]] - p[a[i - 1]];
      step += std::sqrt(d.x * d.x + d.y * d.y + d.z * d.z);
    }
    step /= double(ends[r] - ends[r - 1] - 1);
    CHECK(step < 0.2);
  }
}

TEST_CASE("brio_sort: the same order with 1 and 2 threads (parallel keys and radix passes)") {
  const Points p = random_points(300000, 5);  // rounds of >= 65536 points use the threads
  const PointView view{p.x.data(), p.y.data(), p.z.data(), 1};
  std::vector<std::uint32_t> a(p.size()), b(p.size());
  for (std::size_t i = 0; i < a.size(); ++i) a[i] = b[i] = std::uint32_t(i);
  SpatialSortOptions two;
  two.threads = 2;
  brio_sort(view, a);
  brio_sort(view, b, two);
  CHECK(a == b);
}

TEST_CASE("exact_duplicates: groups of equal points map to their smallest rank, in any order") {
  Points p = random_points(5000, 9);
  p.push_back(p[10]);                 // 5000 ~ 10
  p.push_back(p[10]);                 // 5001 ~ 10
  p.push_back({0.0, 0.5, 0.25});      // 5002
  p.push_back({-0.0, 0.5, 0.25});     // 5003 ~ 5002 (-0 == +0)
  p.push_back({0.5, 0.5, std::nextafter(0.25, 1.0)});  // one ulp away: not a duplicate
  const PointView view{p.x.data(), p.y.data(), p.z.data(), 1};
  std::vector<std::uint32_t> ids(p.size()), rank(p.size());
  for (std::size_t i = 0; i < ids.size(); ++i) ids[i] = std::uint32_t(i);
  rank = ids;
  rank[5001] = 0;  // the smallest rank of the group {10, 5000, 5001} is point 5001
  rank[0] = 5001;
  for (int shuffled = 0; shuffled < 2; ++shuffled) {
    if (shuffled) std::shuffle(ids.begin(), ids.end(), std::mt19937_64(3));
    const auto d = exact_duplicates(view, ids.data(), ids.size(), rank.data(), 2);
    const std::vector<std::pair<std::uint32_t, std::uint32_t>> expect = {{10, 5001}, {5000, 5001}, {5003, 5002}};
    CHECK(d == expect);
  }
}

TEST_CASE("brio_sort: the twins it finds are exact_duplicates', also in one crowded cell") {
  // A tight cluster and one far point: the cluster shares a handful of Hilbert cells, so
  // the runs of equal keys are long and hold distinct points next to equal ones.
  Points p;
  std::mt19937_64 rng(17);
  std::uniform_int_distribution<int> cell(0, 9);
  for (int i = 0; i < 3000; ++i) p.push_back({1e-6 * cell(rng), 1e-6 * cell(rng), 0.5 + 1e-6 * cell(rng)});
  p.push_back({1000.0, -1000.0, 1000.0});
  p.push_back({0.0, 0.0, 0.5});
  p.push_back({-0.0, 0.0, 0.5});  // -0 == +0
  const PointView view{p.x.data(), p.y.data(), p.z.data(), 1};
  std::vector<std::uint32_t> ids(p.size()), rank(p.size());
  for (std::size_t i = 0; i < ids.size(); ++i) ids[i] = std::uint32_t(i);
  for (std::size_t i = 0; i < rank.size(); ++i) rank[i] = std::uint32_t((i * 7919) % rank.size());  // a permutation
  const Twins expect = exact_duplicates(view, ids.data(), ids.size(), rank.data());
  REQUIRE(expect.size() > 1500);  // 3000 points on 10^3 positions: most have twins
  for (bool brio : {true, false}) {
    SpatialSortOptions options;
    options.brio = brio;
    std::vector<std::uint32_t> order = ids;
    BrioRounds rounds;
    brio_sort(view, order, options, &rounds, rank.data());
    CHECK(rounds.twins == expect);
    std::vector<std::uint32_t> sorted = order;
    std::sort(sorted.begin(), sorted.end());
    CHECK(sorted == ids);
  }
  // Without ranks, a point's rank is its id.
  const Twins by_id = exact_duplicates(view, ids.data(), ids.size(), ids.data());
  std::vector<std::uint32_t> order = ids;
  BrioRounds rounds;
  brio_sort(view, order, {}, &rounds);
  CHECK(rounds.twins == by_id);
}

// ---- triangulation ----------------------------------------------------------------------
TEST_CASE("triangulation: uniform random points are fully valid (several seeds, 1k-50k)") {
  for (auto [n, seed] : {std::pair<std::size_t, std::uint64_t>{1000, 1}, {1000, 2}, {10000, 3}, {50000, 4}}) {
    CAPTURE(n);
    CAPTURE(seed);
    const Points p = random_points(n, seed);
    Triangulation t(p);
    CHECK(t.num_inserted() == n);
    CHECK(t.duplicates().empty());
    require_valid(t, n <= 1000);
    // uniform points in a cube: about 6.5-6.8 tets per point
    CHECK(double(t.num_tets()) / double(n) > 6.0);
    CHECK(double(t.num_tets()) / double(n) < 7.0);
  }
}

TEST_CASE("triangulation: integer grid 20^3 (every cube cospherical) is valid, no flat tet") {
  const Points p = grid_points(20);
  Triangulation t(p);
  CHECK(t.num_inserted() == p.size());
  require_valid(t, false);  // check_orientation rejects flat tets
  CHECK(six_volume(t) == i128(6) * 19 * 19 * 19);
  Triangulation small(grid_points(5));
  require_valid(small, true);
}

TEST_CASE("triangulation: sum of tet volumes equals the hull volume exactly (integer input)") {
  std::mt19937_64 rng(17);
  std::uniform_int_distribution<int> u(0, 10);
  Points p;
  for (int i = 0; i < 8; ++i) p.push_back({double(10 * (i & 1)), double(10 * ((i >> 1) & 1)), double(10 * (i >> 2))});
  for (int i = 0; i < 400; ++i) p.push_back({double(u(rng)), double(u(rng)), double(u(rng))});
  Triangulation t(p);
  require_valid(t, true);
  CHECK(six_volume(t) == 6000);  // the hull is the box [0,10]^3
  // And for a random integer cloud: the volume enclosed by the hull triangles (divergence
  // theorem, sum of det(a, b, c) / 6) equals the volume of the tets.
  Points q;
  std::uniform_int_distribution<int> w(-50, 50);
  for (int i = 0; i < 300; ++i) q.push_back({double(w(rng)), double(w(rng)), double(w(rng))});
  Triangulation s(q);
  require_valid(s, true);
  const std::vector<VertexId> hull = s.hull_faces();
  const double origin[3] = {0, 0, 0};
  i128 hv = 0;
  for (std::size_t f = 0; f < hull.size(); f += 3)
    hv += orient_i128(origin, s.point(hull[f]), s.point(hull[f + 1]), s.point(hull[f + 2]));
  CHECK(hv == six_volume(s));
  CHECK(hv > 0);
}

TEST_CASE("triangulation: points on a sphere (exactly cospherical integer points) plus centre") {
  Points p;
  const int R2 = 1105;  // 5 * 13 * 17: many representations as a sum of three squares
  for (int x = -33; x <= 33; ++x)
    for (int y = -33; y <= 33; ++y)
      for (int z = -33; z <= 33; ++z)
        if (x * x + y * y + z * z == R2) p.push_back({double(x), double(y), double(z)});
  REQUIRE(p.size() > 150);
  Triangulation hull_only(p);
  require_valid(hull_only, true);
  // The centre as a batch of its own: its cavity is every tet, with all points as corners,
  // more than fill_cavity's dense table takes (the sorted fallback links the new tets).
  const std::uint64_t large = hull_only.times.large_cavities;
  hull_only.insert_points(std::vector<double>{0, 0, 0});
  CHECK(hull_only.times.large_cavities == large + 1);
  require_valid(hull_only, true);
  p.push_back({0, 0, 0});
  Triangulation t(p);
  require_valid(t, true);
  // With the centre inside, every tet has the centre as a corner (all others on the sphere).
  for (TetId i = 0; i < t.num_slots(); ++i) {
    if (!t.is_live(i) || t.is_ghost(i)) continue;
    bool has_centre = false;
    for (int k = 0; k < 4; ++k) {
      const double* q = t.point(t.tet_v[4 * i + k]);
      has_centre |= q[0] == 0 && q[1] == 0 && q[2] == 0;
    }
    CHECK(has_centre);
  }
}

TEST_CASE("triangulation: points on a few planes and collinear runs") {
  std::mt19937_64 rng(23);
  std::uniform_real_distribution<double> u(0, 1);
  Points p;
  for (int i = 0; i < 600; ++i) {
    const double a = u(rng), b = u(rng);
    switch (i % 3) {
      case 0: p.push_back({a, b, 0.0}); break;
      case 1: p.push_back({a, b, 1.0}); break;
      default: p.push_back({0.5, a, b}); break;
    }
  }
  for (int line = 0; line < 5; ++line)
    for (int k = 0; k < 40; ++k) p.push_back({0.125 * k / 8.0, 0.25 * line + 0.0625 * k / 8.0, 0.5});
  for (int k = 0; k < 50; ++k) p.push_back({double(k) / 64.0, double(k) / 32.0, double(k) / 128.0});
  Triangulation t(p);
  CHECK(t.num_inserted() == p.size());
  require_valid(t, true);
}

TEST_CASE("triangulation: grid perturbed by one ulp is valid and matches the brute-force oracle") {
  std::mt19937_64 rng(29);
  Points p = grid_points(7);
  for (std::size_t i = 0; i < p.size(); ++i) {
    double* c[3] = {&p.x[i], &p.y[i], &p.z[i]};
    for (double* v : c) {
      *v += 1.0;  // keep clear of 0, whose one-ulp neighbours are denormal (outside the exact range)
      const unsigned r = unsigned(rng() % 3);
      if (r == 1) *v = std::nextafter(*v, 1e9);
      if (r == 2) *v = std::nextafter(*v, -1e9);
    }
  }
  Triangulation t(p);
  require_valid(t, true);
}

TEST_CASE("triangulation: duplicates are reported and never inserted twice") {
  Points p = random_points(3000, 31);
  const std::size_t unique = p.size();
  for (std::size_t i = 0; i < 500; ++i) p.push_back(p[(i * 7) % unique]);
  p.push_back(p[0]);
  Triangulation t(p);
  CHECK(t.num_inserted() == unique);
  CHECK(t.duplicates().size() == 501);
  std::set<std::uint32_t> dup_inputs;
  for (const Duplicate& d : t.duplicates()) {
    CHECK(!t.is_inserted(d.vertex));
    CHECK(t.is_inserted(d.existing));
    for (int c = 0; c < 3; ++c) CHECK(t.point(d.vertex)[c] == t.point(d.existing)[c]);
    CHECK(t.vertex_of_input[d.input] == d.existing);
    dup_inputs.insert(d.input);
  }
  CHECK(dup_inputs.size() == 501);
  for (std::uint32_t i = 0; i < p.size(); ++i) {
    const double* q = t.point(t.vertex_of_input[i]);
    CHECK((q[0] == p.x[i] && q[1] == p.y[i] && q[2] == p.z[i]));
  }
  require_valid(t, false);
  // A batch made only of existing points changes nothing.
  const std::size_t tets = t.num_tets();
  Points again;
  for (std::size_t i = 0; i < 100; ++i) again.push_back(p[i]);
  CHECK(t.insert_points(again).size() == 100);
  CHECK(t.num_tets() == tets);
}

TEST_CASE("triangulation: batch insertion gives the same tet set as bulk construction") {
  SUBCASE("random points") {
    const Points p = random_points(6000, 37);
    Triangulation bulk(p);
    Triangulation batched;
    for (std::size_t b = 0; b < 4; ++b) {
      Points part;
      for (std::size_t i = b * 1500; i < (b + 1) * 1500; ++i) part.push_back(p[i]);
      batched.insert_points(part);
    }
    require_valid(batched, false);
    CHECK(tet_set(bulk) == tet_set(batched));
  }
  SUBCASE("integer grid: the symbolic perturbation does not depend on insertion order") {
    const Points p = grid_points(9);
    Triangulation bulk(p);
    Triangulation batched;
    // interleaved batches: every third point
    for (int b = 0; b < 3; ++b) {
      // keep input ids aligned with bulk: pass the points in input order, batch by batch
      Points part;
      for (std::size_t i = std::size_t(b) * p.size() / 3; i < std::size_t(b + 1) * p.size() / 3; ++i)
        part.push_back(p[i]);
      batched.insert_points(part);
    }
    require_valid(batched, false);
    CHECK(tet_set(bulk) == tet_set(batched));
  }
}

TEST_CASE("canonicalize: a valid triangulation whose arrays depend only on the tet set") {
  const Points p = random_points(3000, 41);
  Triangulation a(p);
  Triangulation b(p);
  // Another slot history, same vertex ids: remove and re-insert 50 vertices in place.
  std::vector<VertexId> ids;
  std::vector<double> same;
  for (VertexId v = 0; v < 3000; v += 60) {
    ids.push_back(v);
    for (int c = 0; c < 3; ++c) same.push_back(b.point(v)[c]);
  }
  b.relocate(ids, same, RelocateMethod::Local);
  const auto set_before = tet_set(a);
  CHECK(a.tet_v != b.tet_v);  // different histories, different slot numbering
  a.canonicalize();
  b.canonicalize();
  require_valid(a, false);
  CHECK(tet_set(a) == set_before);
  CHECK(a.tet_v == b.tet_v);
  CHECK(a.tet_adj == b.tet_adj);
  CHECK(a.num_slots() == a.num_tets() + a.num_ghost_tets());  // free slots dropped
  for (TetId t = 0; t < a.num_slots(); ++t) {  // the canonical rotation, sorted
    const VertexId* v = &a.tet_v[4 * t];
    CHECK_MESSAGE(v[0] > v[1], t);
    if (a.is_ghost(t)) {
      CHECK(v[0] > v[2]);
    } else {
      CHECK(v[1] > std::max(v[2], v[3]));
    }
    if (t > 0) CHECK(!std::lexicographical_compare(v, v + 4, v - 4, v));
  }
  const auto copy = a.tet_v;
  a.canonicalize();
  CHECK(a.tet_v == copy);  // idempotent
}

TEST_CASE("triangulation: 2-thread construction gives the 1-thread arrays in reproducible mode") {
  // 70k points: the last two BRIO rounds (17k, 35k points) are inserted in parallel.
  for (int family = 0; family < 3; ++family) {
    CAPTURE(family);
    Points p = family == 1 ? grid_points(42) : random_points(70000, 43);  // grid: 74,088 points
    if (family == 2)  // every 20th point repeated later: duplicates found by both threads
      for (std::size_t i = 0; i < 70000; i += 20) p.push_back(p[i]);
    Triangulation one, two;
    one.set_threads(1, true);
    two.set_threads(2, true);
    one.insert_points(p);
    two.insert_points(p);
    CHECK(two.times.deferred > 0);                 // some cavities met the other slab
    CHECK(two.times.deferred < p.size() / 2);      // but most points went in parallel
    require_valid(two, false);
    auto dup_set = [](const Triangulation& t) {
      std::set<std::pair<std::uint32_t, std::uint32_t>> d;
      for (const Duplicate& x : t.duplicates()) d.insert({x.input, t.input_id[x.existing]});
      return d;
    };
    CHECK(dup_set(one) == dup_set(two));
    CHECK(two.duplicates().size() == (family == 2 ? 3500u : 0u));
    CHECK(one.vertex_of_input == two.vertex_of_input);
    CHECK(one.tet_v == two.tet_v);
    CHECK(one.tet_adj == two.tet_adj);
    CHECK(one.vertex_tet == two.vertex_tet);
    // A further batch into the parallel-built triangulation, also in parallel.
    Points more = random_points(40000, 44);
    if (family == 1)
      for (std::size_t i = 0; i < more.size(); ++i) more.x[i] = more.x[i] * 41, more.y[i] *= 41, more.z[i] *= 41;
    one.insert_points(more);
    two.insert_points(more);
    require_valid(two, false);
    CHECK(one.tet_v == two.tet_v);
  }
}

TEST_CASE("triangulation: coordinates outside the exact range are rejected") {
  Points p = random_points(10, 61);
  p.x[3] = 1e-200;
  CHECK_THROWS_WITH_AS(Triangulation{p}, doctest::Contains("point 3"), Error);
  p.x[3] = 0.0;  // zero is fine
  CHECK_NOTHROW(Triangulation{p});
  p.y[4] = 1e120;
  CHECK_THROWS_AS(Triangulation{p}, Error);
}

TEST_CASE("triangulation: all points coplanar is an error naming the problem") {
  Points p;
  for (int i = 0; i < 50; ++i) p.push_back({double(i % 7), double(i / 7), 2.0});
  CHECK_THROWS_WITH_AS(Triangulation{p}, doctest::Contains("coplanar"), Error);
  p.z.pop_back();
  CHECK_THROWS_WITH_AS(Triangulation{p}, doctest::Contains("differ in length"), Error);
}

TEST_CASE("triangulation: incident tets, 1-ring, edges, hull faces and TetMesh export agree") {
  const Points p = random_points(2000, 41);
  Triangulation t(p);
  const auto edges = t.edges();
  std::size_t ring_sum = 0, incident_sum = 0;
  for (VertexId v = 0; v < t.num_vertices(); ++v) {
    const auto ring = t.vertex_ring(v);
    ring_sum += ring.size();
    for (VertexId u : ring) {
      const auto e = std::minmax(u, v);
      CHECK(std::binary_search(edges.begin(), edges.end(), std::make_pair(e.first, e.second)));
    }
    for (TetId i : t.incident_tets(v)) {
      bool has = false;
      for (int k = 0; k < 4; ++k) has |= t.tet_v[4 * i + k] == v;
      CHECK(has);
      incident_sum += !t.is_ghost(i);
    }
  }
  CHECK(ring_sum == 2 * edges.size());
  CHECK(incident_sum == 4 * t.num_tets());
  CHECK(t.hull_faces().size() == 3 * t.num_ghost_tets());
  std::vector<VertexId> map;
  const TetMesh mesh = t.to_tet_mesh(&map);
  CHECK(mesh.num_tets() == t.num_tets());
  CHECK(mesh.num_points() == 2000);
  CHECK(map.size() == 2000);
  for (std::size_t i = 0; i < mesh.num_tets(); ++i) {
    const double a[3] = {mesh.points.x[mesh.tet[4 * i]], mesh.points.y[mesh.tet[4 * i]], mesh.points.z[mesh.tet[4 * i]]};
    const double b[3] = {mesh.points.x[mesh.tet[4 * i + 1]], mesh.points.y[mesh.tet[4 * i + 1]],
                         mesh.points.z[mesh.tet[4 * i + 1]]};
    const double c[3] = {mesh.points.x[mesh.tet[4 * i + 2]], mesh.points.y[mesh.tet[4 * i + 2]],
                         mesh.points.z[mesh.tet[4 * i + 2]]};
    const double d[3] = {mesh.points.x[mesh.tet[4 * i + 3]], mesh.points.y[mesh.tet[4 * i + 3]],
                         mesh.points.z[mesh.tet[4 * i + 3]]};
    REQUIRE(orient3d(a, b, c, d) > 0);
  }
}

TEST_CASE("validators: a corrupted triangulation is rejected") {
  Triangulation t(random_points(500, 43));
  REQUIRE(validate(t).ok());
  TetId i = 0;
  while (t.is_ghost(i)) ++i;
  SUBCASE("swapped corners (negative orientation)") {
    std::swap(t.tet_v[4 * i], t.tet_v[4 * i + 1]);
    CHECK(!check_orientation(t).ok());
    CHECK(!check_combinatorics(t).ok());  // the neighbours now see other triangles
  }
  SUBCASE("broken adjacency") {
    t.tet_adj[4 * i] = t.tet_adj[4 * i + 1];
    CHECK(!check_combinatorics(t).ok());
  }
  SUBCASE("a vertex moved inside a circumsphere") {
    // Move a vertex a little: the combinatorics stay valid, Delaunay or orientation breaks.
    std::mt19937_64 rng(3);
    bool broke = false;
    for (int it = 0; it < 50 && !broke; ++it) {
      const VertexId v = VertexId(rng() % t.num_vertices());
      for (int c = 0; c < 3; ++c) t.xyz[3 * v + c] += 0.05;
      broke = !check_delaunay(t).ok() || !check_orientation(t).ok();
    }
    CHECK(broke);
  }
}

TEST_CASE("relocate: local repair and rebuild restore the Delaunay triangulation of the moved points") {
  for (double fraction : {0.02, 0.1, 0.5}) {
    CAPTURE(fraction);
    const Points p = random_points(3000, 47);
    Triangulation local(p), rebuild(p);
    std::mt19937_64 rng(53);
    std::normal_distribution<double> g(0.0, 0.003);
    std::vector<VertexId> ids;
    std::vector<double> pos;
    for (VertexId v = 0; v < local.num_vertices(); ++v)
      if (double(rng() % 1000) < 1000 * fraction) {
        ids.push_back(v);
        for (int c = 0; c < 3; ++c) pos.push_back(local.point(v)[c] + g(rng));
      }
    const RelocateResult a = local.relocate(ids, pos, RelocateMethod::Local);
    const RelocateResult b = rebuild.relocate(ids, pos, RelocateMethod::Rebuild);
    CHECK(a.used == RelocateMethod::Local);
    CHECK(b.used == RelocateMethod::Rebuild);
    require_valid(local, false);
    require_valid(rebuild, false);
    CHECK(tet_set(local) == tet_set(rebuild));
    // and both equal a fresh construction of the moved points
    Points moved(p);
    for (std::size_t i = 0; i < ids.size(); ++i)
      moved.set(local.input_id[ids[i]], {pos[3 * i], pos[3 * i + 1], pos[3 * i + 2]});
    CHECK(tet_set(Triangulation(moved)) == tet_set(local));
  }
}

TEST_CASE("relocate: a 2-thread rebuild gives the 1-thread arrays in reproducible mode") {
  const Points p = random_points(60000, 67);
  Triangulation one, two;
  one.set_threads(1, true);
  two.set_threads(2, true);
  one.insert_points(p);
  two.insert_points(p);
  std::mt19937_64 rng(71);
  std::normal_distribution<double> g(0.0, 0.002);
  std::vector<VertexId> ids;
  std::vector<double> pos;
  for (VertexId v = 0; v < one.num_vertices(); v += 3) {
    ids.push_back(v);
    for (int c = 0; c < 3; ++c) pos.push_back(one.point(v)[c] + g(rng));
  }
  one.relocate(ids, pos, RelocateMethod::Rebuild);
  two.relocate(ids, pos, RelocateMethod::Rebuild);
  CHECK(two.times.deferred > 0);  // the rebuild ran parallel rounds
  require_valid(two, false);
  CHECK(one.tet_v == two.tet_v);
  CHECK(one.tet_adj == two.tet_adj);
}

TEST_CASE("relocate: hull vertices and grid points (degenerate links) stay valid") {
  Points p = grid_points(6);
  Triangulation t(p);
  std::vector<VertexId> ids;
  std::vector<double> pos;
  for (VertexId v = 0; v < t.num_vertices(); v += 7) {
    ids.push_back(v);
    const double* q = t.point(v);
    // an exact grid translation by a quarter cell keeps things degenerate but distinct
    pos.insert(pos.end(), {q[0] + 0.25, q[1], q[2] + 0.5});
  }
  t.relocate(ids, pos, RelocateMethod::Local);
  require_valid(t, true);
  // a move onto another vertex is a duplicate, reported
  const VertexId a = 0, b = 1;
  const double* qb = t.point(b);
  const RelocateResult r = t.relocate({a}, {qb[0], qb[1], qb[2]}, RelocateMethod::Local);
  CHECK(r.duplicates.size() == 1);
  CHECK(!t.is_inserted(a));
  require_valid(t, false);
}

TEST_CASE("vseg delaunay: writes TetGen files and --check passes") {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / "vseg_test_delaunay";
  fs::create_directories(dir);
  const Points p = random_points(500, 59);
  {
    std::ofstream f(dir / "pts.xyz");
    char line[128];
    for (std::size_t i = 0; i < p.size(); ++i) {
      std::snprintf(line, sizeof line, "%.17g %.17g %.17g\n", p.x[i], p.y[i], p.z[i]);
      f << line;
    }
  }
  const std::string cmd = std::string(VSEG_CLI) + " delaunay " + (dir / "pts.xyz").string() + " -o " +
                          (dir / "out.node").string() + " --check --brute > " + (dir / "log.txt").string();
  REQUIRE(std::system(cmd.c_str()) == 0);
  CHECK(fs::exists(dir / "out.node"));
  CHECK(fs::exists(dir / "out.ele"));
  std::ifstream log(dir / "log.txt");
  const std::string text((std::istreambuf_iterator<char>(log)), std::istreambuf_iterator<char>());
  CHECK(text.find("check       ok") != std::string::npos);
  std::ifstream ele(dir / "out.ele");
  std::size_t count = 0;
  ele >> count;
  CHECK(count == Triangulation(p).num_tets());
  const std::string bad = std::string(VSEG_CLI) + " delaunay " + (dir / "missing.xyz").string() + " 2> " +
                          (dir / "err.txt").string();
  CHECK(std::system(bad.c_str()) != 0);
  fs::remove_all(dir);
}

TEST_CASE("vseg delaunay: --threads 1 and --threads 2 write the same file") {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / "vseg_test_delaunay_threads";
  fs::create_directories(dir);
  const Points p = random_points(40000, 61);  // the last round (20k points) runs in parallel
  {
    std::ofstream f(dir / "pts.xyz");
    char line[128];
    for (std::size_t i = 0; i < p.size(); ++i) {
      std::snprintf(line, sizeof line, "%.17g %.17g %.17g\n", p.x[i], p.y[i], p.z[i]);
      f << line;
    }
  }
  std::string text[2];
  for (int t = 1; t <= 2; ++t) {
    const std::string ele = (dir / ("t" + std::to_string(t) + ".ele")).string();
    const std::string cmd = std::string(VSEG_CLI) + " delaunay " + (dir / "pts.xyz").string() + " -o " + ele +
                            " --threads " + std::to_string(t) + " > " + (dir / "log.txt").string();
    REQUIRE(std::system(cmd.c_str()) == 0);
    std::ifstream f(ele);
    text[t - 1].assign((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  }
  CHECK(text[0].size() > 100000);
  CHECK(text[0] == text[1]);
  std::ifstream log(dir / "log.txt");
  const std::string out((std::istreambuf_iterator<char>(log)), std::istreambuf_iterator<char>());
  CHECK(out.find("2 threads") != std::string::npos);
  fs::remove_all(dir);
}
