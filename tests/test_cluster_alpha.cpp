// Tests of src/cluster/alpha_expansion: brute-force optima and move optimality.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "cluster/alpha_expansion.hpp"
#include "cluster/samples.hpp"
#include "core/error.hpp"

using namespace vseg;
using namespace vseg::cluster;

namespace {

struct Problem {
  std::uint32_t n;
  int L;
  std::vector<double> D;
  EdgeList e;
};

Problem random_problem(SplitMix64& rng, std::uint32_t n, int L, int m, double wmax) {
  Problem p{n, L, std::vector<double>(std::size_t(n) * L), {}};
  for (double& d : p.D) d = 10 * rng.uniform();
  for (int k = 0; k < m; ++k) {
    std::uint32_t a = std::uint32_t(rng.next() % n), b = std::uint32_t(rng.next() % n);
    if (a == b) continue;
    p.e.push(a, b, wmax * rng.uniform());
  }
  return p;
}

// Minimum energy over all L^n labellings.
double brute_force(const Problem& p, const double* V) {
  std::vector<std::uint32_t> f(p.n, 0);
  double best = 1e300;
  for (;;) {
    best = std::min(best, labelling_energy(p.n, p.L, p.D.data(), p.e, V, f.data()));
    std::uint32_t i = 0;
    while (i < p.n && ++f[i] == std::uint32_t(p.L)) f[i++] = 0;
    if (i == p.n) return best;
  }
}

// Best energy reachable from f by one α-expansion move, over all α and all 2^n moves.
double best_expansion(const Problem& p, const double* V, const std::vector<std::uint32_t>& f) {
  double best = 1e300;
  std::vector<std::uint32_t> g(p.n);
  for (int a = 0; a < p.L; ++a)
    for (std::uint32_t mask = 0; mask < (1u << p.n); ++mask) {
      for (std::uint32_t q = 0; q < p.n; ++q) g[q] = (mask >> q) & 1 ? std::uint32_t(a) : f[q];
      best = std::min(best, labelling_energy(p.n, p.L, p.D.data(), p.e, V, g.data()));
    }
  return best;
}

}  // namespace

TEST_CASE("alpha_expansion: two labels reach the brute-force optimum (exact min-cut)") {
  SplitMix64 rng(1);
  for (int it = 0; it < 200; ++it) {
    CAPTURE(it);
    std::uint32_t n = 1 + std::uint32_t(rng.next() % 10);
    Problem p = random_problem(rng, n, 2, int(2 * n), 8.0);
    AlphaExpansionResult r = alpha_expansion(n, 2, p.D.data(), p.e, nullptr, {});
    REQUIRE(r.energy == doctest::Approx(brute_force(p, nullptr)).epsilon(1e-12));
    REQUIRE(r.energy == doctest::Approx(labelling_energy(n, 2, p.D.data(), p.e, nullptr, r.labels.data())));
  }
}

TEST_CASE("alpha_expansion: Potts with 3-4 labels, no expansion move improves, within factor 2") {
  SplitMix64 rng(2);
  int optimal = 0, total = 0;
  for (int it = 0; it < 150; ++it) {
    CAPTURE(it);
    std::uint32_t n = 2 + std::uint32_t(rng.next() % 6);
    int L = 3 + int(rng.next() % 2);
    Problem p = random_problem(rng, n, L, int(2 * n), 10.0);
    std::vector<std::uint32_t> init(n);
    for (auto& l : init) l = std::uint32_t(rng.next() % L);
    AlphaExpansionResult r = alpha_expansion(n, L, p.D.data(), p.e, nullptr, init);
    const double opt = brute_force(p, nullptr);
    REQUIRE(r.energy >= opt - 1e-9);
    REQUIRE(r.energy <= 2 * opt + 1e-9);
    // The result is a local minimum of the expansion neighbourhood (each move is an exact cut).
    REQUIRE(best_expansion(p, nullptr, r.labels) >= r.energy - 1e-9 * std::abs(r.energy));
    optimal += r.energy <= opt + 1e-9;
    ++total;
  }
  CHECK(optimal >= total * 8 / 10);  // in practice nearly always optimal on tiny problems
}

TEST_CASE("alpha_expansion: truncated-linear metric, expansion-optimal and within 2c of the optimum") {
  const int L = 4;
  std::vector<double> V(L * L);
  for (int a = 0; a < L; ++a)
    for (int b = 0; b < L; ++b) V[a * L + b] = std::min(std::abs(a - b), 2);
  SplitMix64 rng(3);
  for (int it = 0; it < 60; ++it) {
    CAPTURE(it);
    std::uint32_t n = 2 + std::uint32_t(rng.next() % 5);
    Problem p = random_problem(rng, n, L, int(2 * n), 6.0);
    AlphaExpansionResult r = alpha_expansion(n, L, p.D.data(), p.e, V.data(), {});
    const double opt = brute_force(p, V.data());
    REQUIRE(r.energy <= 2 * 2 * opt + 1e-9);  // c = max V / min nonzero V = 2
    REQUIRE(best_expansion(p, V.data(), r.labels) >= r.energy - 1e-9 * std::abs(r.energy));
  }
}

TEST_CASE("alpha_expansion: larger random Potts problems stay within factor 2 of the brute-force optimum") {
  SplitMix64 rng(4);
  for (int it = 0; it < 4; ++it) {
    CAPTURE(it);
    Problem p = random_problem(rng, 12, 3, 30, 12.0);
    AlphaExpansionResult r = alpha_expansion(12, 3, p.D.data(), p.e, nullptr, {});
    const double opt = brute_force(p, nullptr);
    CHECK(r.energy <= 2 * opt + 1e-9);
    CHECK(r.energy >= opt - 1e-9);
  }
}

TEST_CASE("alpha_expansion: denoises a 3-label image better than the per-pixel minimum") {
  const int w = 40, h = 40, L = 3;
  SplitMix64 rng(9);
  std::vector<std::uint32_t> truth(w * h);
  std::vector<double> D(std::size_t(w) * h * L);
  EdgeList e;
  int argmin_ok = 0;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      std::uint32_t p = std::uint32_t(x + w * y);
      truth[p] = x < 15 ? 0 : (y < 20 ? 1 : 2);
      double I = double(truth[p]) + 0.6 * std::sqrt(-2 * std::log(1 - rng.uniform())) * std::cos(6.2831853 * rng.uniform());
      int best = 0;
      for (int l = 0; l < L; ++l) {
        D[p * L + l] = (I - l) * (I - l);
        if (D[p * L + l] < D[p * L + best]) best = l;
      }
      argmin_ok += std::uint32_t(best) == truth[p];
      if (x + 1 < w) e.push(p, p + 1, 0.6);
      if (y + 1 < h) e.push(p, p + w, 0.6);
    }
  AlphaExpansionResult r = alpha_expansion(w * h, L, D.data(), e, nullptr, {});
  int ok = 0;
  for (int p = 0; p < w * h; ++p) ok += r.labels[p] == truth[p];
  CAPTURE(argmin_ok);
  CHECK(ok > 0.97 * w * h);
  CHECK(ok > argmin_ok + 0.05 * w * h);
  CHECK(r.moves >= 2);
}

TEST_CASE("alpha_expansion: non-metric smoothness and bad labels are rejected") {
  std::vector<double> V{0, 1, 5, 1, 0, 1, 5, 1, 0};  // 5 > 1 + 1
  std::vector<double> D(6, 0.0);
  EdgeList e;
  e.push(0, 1, 1.0);
  CHECK_THROWS_AS(alpha_expansion(2, 3, D.data(), e, V.data(), {}), Error);
  CHECK_THROWS_AS(alpha_expansion(2, 3, D.data(), e, nullptr, {0, 3}), Error);
}
