// Lab 07 tests: the student's FCM against the engine's vseg::cluster::fcm_from and slow
// twins of the two update formulas written from the textbook definitions.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "cluster/fcm.hpp"
#include "common/lab.hpp"
#include "lab.hpp"

namespace {

using Rng = lab::Rng;

struct Data {
  std::vector<double> x, w;
  int d;
  vseg::cluster::SampleView view(bool weighted) const {
    return {x.data(), weighted ? w.data() : nullptr, x.size() / std::size_t(d), d};
  }
};

// Gaussian blobs (like tissue intensities, d = 1, or intensity + gradient, d = 2).
Data blobs(std::size_t n, int d, std::uint64_t seed) {
  Rng r{seed};
  Data data{{}, {}, d};
  const double mu[3][2] = {{-40, 0}, {60, 20}, {300, -10}}, sd[3] = {15, 25, 40};
  for (std::size_t i = 0; i < n; ++i) {
    const int c = int(r.uniform() * 3);
    for (int a = 0; a < d; ++a) data.x.push_back(mu[c][a] + sd[c] * r.normal());
    data.w.push_back(1 + std::floor(5 * r.uniform()));
  }
  return data;
}

std::vector<double> init_centers(int d) { return d == 1 ? std::vector<double>{0, 100, 200} : std::vector<double>{0, 0, 100, 0, 200, 0}; }

double sqd(const double* x, const double* c, int d) {
  double s = 0;
  for (int a = 0; a < d; ++a) s += (x[a] - c[a]) * (x[a] - c[a]);
  return s;
}

// textbook twin: u_ic = 1 / sum_j (d_ic / d_ij)^(1/(m-1))
double twin_u(const double* x, const std::vector<double>& c, int k, int d, double m, int cls) {
  double s = 0;
  const double di = sqd(x, &c[std::size_t(cls * d)], d);
  for (int j = 0; j < k; ++j) s += std::pow(di / sqd(x, &c[std::size_t(j * d)], d), 1 / (m - 1));
  return 1 / s;
}

bool rel_close(double a, double b, double tol) { return std::fabs(a - b) <= tol * std::max(1.0, std::fabs(b)); }

}  // namespace

TEST_CASE("step1: memberships: the textbook formula, rows summing to 1, samples on centres") {
  for (int d : {1, 2})
    for (double m : {1.5, 2.0, 3.0}) {
      const Data data = blobs(500, d, 1 + d);
      const auto s = data.view(false);
      const auto c = init_centers(d);
      std::vector<double> u;
      lab07::fcm_memberships(s, c, 3, m, u);
      REQUIRE(u.size() == s.n * 3);
      for (std::size_t i = 0; i < s.n; ++i) {
        double sum = 0;
        for (int k = 0; k < 3; ++k) {
          REQUIRE(rel_close(u[3 * i + std::size_t(k)], twin_u(s.row(i), c, 3, d, m, k), 1e-12));
          sum += u[3 * i + std::size_t(k)];
        }
        REQUIRE(rel_close(sum, 1, 1e-12));
      }
    }
  // a sample exactly on a centre, and on two equal centres
  const std::vector<double> x{5, 7, 9}, c{5, 5, 20};
  const vseg::cluster::SampleView s{x.data(), nullptr, 3, 1};
  std::vector<double> u;
  lab07::fcm_memberships(s, c, 3, 2.0, u);
  CHECK(u[0] == 0.5);
  CHECK(u[1] == 0.5);
  CHECK(u[2] == 0.0);
  CHECK(u[3] > u[5]);
}

TEST_CASE("step2: centres and J_m: the weighted formulas; each half-step lowers J_m") {
  for (double m : {1.5, 2.0, 2.5}) {
    const Data data = blobs(800, 2, 7);
    const auto s = data.view(true);
    std::vector<double> c = init_centers(2), u;
    lab07::fcm_memberships(s, c, 3, m, u);
    const double J0 = lab07::fcm_objective(s, u, c, 3, m);
    // twin of J and of the centre formula
    double Jt = 0;
    std::vector<double> num(6, 0), den(3, 0);
    for (std::size_t i = 0; i < s.n; ++i)
      for (int k = 0; k < 3; ++k) {
        const double um = s.weight(i) * std::pow(u[3 * i + std::size_t(k)], m);
        Jt += um * sqd(s.row(i), &c[std::size_t(2 * k)], 2);
        den[std::size_t(k)] += um;
        for (int a = 0; a < 2; ++a) num[std::size_t(2 * k + a)] += um * s.row(i)[a];
      }
    CHECK(rel_close(J0, Jt, 1e-12));
    std::vector<double> c1 = c;
    lab07::fcm_update_centers(s, u, 3, m, c1);
    for (int q = 0; q < 6; ++q) CHECK(rel_close(c1[std::size_t(q)], num[std::size_t(q)] / den[std::size_t(q / 2)], 1e-12));
    // alternating optimisation: J(u, c1) <= J(u, c) and J(u(c1), c1) <= J(u, c1)
    const double J1 = lab07::fcm_objective(s, u, c1, 3, m);
    std::vector<double> u1;
    lab07::fcm_memberships(s, c1, 3, m, u1);
    const double J2 = lab07::fcm_objective(s, u1, c1, 3, m);
    CHECK(J1 <= J0 * (1 + 1e-12));
    CHECK(J2 <= J1 * (1 + 1e-12));
    // the engine's first iteration: the same J and the same new centres
    vseg::cluster::FcmOptions opt;
    opt.m = m;
    opt.max_iter = 1;
    const auto e = vseg::cluster::fcm_from(s, c, opt);
    CHECK(rel_close(e.objective.at(0), J0, 1e-10));
    for (int q = 0; q < 6; ++q) CHECK(rel_close(e.centers[std::size_t(q)], c1[std::size_t(q)], 1e-10));
  }
  // a class that no sample reaches keeps its centre
  const std::vector<double> x{0, 0, 0}, u{1, 0, 1, 0, 1, 0};
  std::vector<double> c{1, 42};
  lab07::fcm_update_centers({x.data(), nullptr, 3, 1}, u, 2, 2.0, c);
  CHECK(c[0] == 0);
  CHECK(c[1] == 42);
}

TEST_CASE("step3: the whole iteration equals the engine's fcm_from (centres, J history, iterations)") {
  for (int d : {1, 2})
    for (double m : {1.5, 2.0, 3.0}) {
      const Data data = blobs(3000, d, 20 + d);
      const auto s = data.view(true);
      vseg::cluster::FcmOptions opt;
      opt.m = m;
      opt.tol = 1e-7;
      opt.max_iter = 200;
      const auto e = vseg::cluster::fcm_from(s, init_centers(d), opt);
      const auto r = lab07::fcm_run(s, init_centers(d), m, opt.tol, opt.max_iter);
      CHECK(r.converged == e.converged);
      CHECK(std::abs(r.iterations - e.iterations) <= 1);  // the stop test is a threshold on rounded sums
      for (std::size_t q = 0; q < r.centers.size(); ++q) CHECK(std::fabs(r.centers[q] - e.centers[q]) <= 1e-6 * 340);
      const std::size_t common = std::min(r.objective.size(), e.objective.size());
      for (std::size_t t = 0; t < common; ++t) CHECK(rel_close(r.objective[t], e.objective[t], 1e-9));
      for (std::size_t t = 1; t < r.objective.size(); ++t) CHECK(r.objective[t] <= r.objective[t - 1] * (1 + 1e-12));
      REQUIRE(r.memberships.size() == s.n * 3);
    }
}

TEST_CASE("step4: what m does: memberships harden as m -> 1 and flatten towards 1/k as m grows") {
  const Data data = blobs(3000, 1, 40);
  const auto s = data.view(false);
  double prev_hard = 2;
  for (double m : {1.1, 1.5, 2.0, 4.0, 10.0}) {
    const auto r = lab07::fcm_run(s, init_centers(1), m, 1e-8, 500);
    double hard = 0;
    for (std::size_t i = 0; i < s.n; ++i)
      hard += *std::max_element(r.memberships.begin() + std::ptrdiff_t(3 * i), r.memberships.begin() + std::ptrdiff_t(3 * i + 3));
    hard /= double(s.n);
    const double spread = *std::max_element(r.centers.begin(), r.centers.end()) - *std::min_element(r.centers.begin(), r.centers.end());
    MESSAGE("m = " << m << ": mean largest membership " << hard << ", centre spread " << spread << ", "
            << r.iterations << " iterations");
    CHECK(hard < prev_hard);  // softer as m grows
    prev_hard = hard;
    // the nearest centre always has the largest membership, whatever m
    for (std::size_t i = 0; i < s.n; ++i) {
      int best = 0, nearest = 0;
      for (int k = 1; k < 3; ++k) {
        if (r.memberships[3 * i + std::size_t(k)] > r.memberships[3 * i + std::size_t(best)]) best = k;
        if (std::fabs(s.row(i)[0] - r.centers[std::size_t(k)]) < std::fabs(s.row(i)[0] - r.centers[std::size_t(nearest)])) nearest = k;
      }
      REQUIRE(best == nearest);
    }
    if (m == 1.1) CHECK(hard > 0.95);
    if (m == 10.0) CHECK(hard < 0.5);
  }
}
