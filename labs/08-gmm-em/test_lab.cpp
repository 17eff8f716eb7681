// Lab 08 tests: the student's EM against the engine's vseg::cluster::gmm_log_joint,
// gmm_avg_loglik and gmm_fit_from, and a twin of log N written with an explicit inverse and
// determinant (Eigen) instead of a Cholesky factor.
#include <doctest/doctest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

#include "cluster/gmm_em.hpp"
#include "common/lab.hpp"
#include "lab.hpp"

namespace {

using Rng = lab::Rng;

struct Data {
  std::vector<double> x, w;
  int d;
  lab08::SampleView view(bool weighted) const { return {x.data(), weighted ? w.data() : nullptr, x.size() / std::size_t(d), d}; }
};

// Three correlated Gaussian blobs in d dimensions.
Data blobs(std::size_t n, int d, std::uint64_t seed) {
  Rng r{seed};
  Data data{{}, {}, d};
  for (std::size_t i = 0; i < n; ++i) {
    const int c = int(r.uniform() * 3);
    const double z0 = r.normal(), z1 = r.normal(), z2 = r.normal();
    const double base[3] = {c * 8.0, c * c * 2.0 - 3, -4.0 * c};
    const double v[3] = {base[0] + (1 + c) * z0, base[1] + 0.6 * z0 + 0.8 * z1, base[2] + 0.3 * z1 + (0.5 + c) * z2};
    for (int a = 0; a < d; ++a) data.x.push_back(v[a]);
    data.w.push_back(1 + std::floor(3 * r.uniform()));
  }
  return data;
}

// A model with random SPD covariances (A A^T + 0.5 I).
lab08::Gmm random_model(int k, int d, std::uint64_t seed) {
  Rng r{seed};
  lab08::Gmm m;
  m.k = k, m.d = d;
  double sum = 0;
  for (int c = 0; c < k; ++c) sum += (m.weights.emplace_back(0.2 + r.uniform()));
  for (double& w : m.weights) w /= sum;
  for (int c = 0; c < k; ++c) {
    for (int a = 0; a < d; ++a) m.means.push_back(10 * r.uniform() - 2);
    Eigen::MatrixXd A(d, d);
    for (int a = 0; a < d; ++a)
      for (int b = 0; b < d; ++b) A(a, b) = 2 * r.uniform() - 1;
    const Eigen::MatrixXd S = A * A.transpose() + 0.5 * Eigen::MatrixXd::Identity(d, d);
    for (int a = 0; a < d; ++a)
      for (int b = 0; b < d; ++b) m.covs.push_back(S(a, b));
  }
  return m;
}

// log(pi N(x)) by inverse and determinant: the slow twin.
double twin_log_joint(const double* x, const lab08::Gmm& m, int c) {
  const int d = m.d;
  Eigen::MatrixXd S(d, d);
  Eigen::VectorXd v(d);
  for (int a = 0; a < d; ++a) {
    v(a) = x[a] - m.means[std::size_t(c * d + a)];
    for (int b = 0; b < d; ++b) S(a, b) = m.covs[std::size_t(c * d * d + a * d + b)];
  }
  const double q = v.dot(S.inverse() * v);
  return std::log(m.weights[std::size_t(c)]) - 0.5 * (d * std::log(2 * M_PI) + std::log(S.determinant()) + q);
}

bool close(double a, double b, double tol) { return std::fabs(a - b) <= tol * std::max(1.0, std::fabs(b)); }

}  // namespace

TEST_CASE("step1: log(pi_k N(x | mu_k, Sigma_k)) by Cholesky equals the engine and the inverse/determinant twin") {
  for (int d : {1, 2, 3}) {
    const Data data = blobs(400, d, 10 + d);
    const auto s = data.view(false);
    const auto m = random_model(3, d, 20 + d);
    std::vector<double> l;
    lab08::log_joint(s, m, l);
    REQUIRE(l.size() == s.n * 3);
    std::vector<double> ref(s.n * 3);
    vseg::cluster::gmm_log_joint(s, m, ref.data());
    for (std::size_t i = 0; i < s.n; ++i)
      for (int c = 0; c < 3; ++c) {
        REQUIRE(close(l[3 * i + std::size_t(c)], ref[3 * i + std::size_t(c)], 1e-10));
        REQUIRE(close(l[3 * i + std::size_t(c)], twin_log_joint(s.row(i), m, c), 1e-9));
      }
  }
  auto bad = random_model(2, 2, 5);
  bad.covs[4] = 1, bad.covs[5] = 2, bad.covs[6] = 2, bad.covs[7] = 1;  // eigenvalues 3 and -1
  const Data data = blobs(10, 2, 1);
  std::vector<double> l;
  CHECK_THROWS_AS(lab08::log_joint(data.view(false), bad, l), std::domain_error);
}

TEST_CASE("step2: E-step by log-sum-exp: responsibilities sum to 1, L equals the engine's, also far from every mean") {
  for (int d : {1, 3}) {
    const Data data = blobs(600, d, 30 + d);
    const auto s = data.view(true);
    const auto m = random_model(3, d, 40 + d);
    std::vector<double> r;
    const double L = lab08::e_step(s, m, r);
    CHECK(close(L, vseg::cluster::gmm_avg_loglik(s, m), 1e-12));
    for (std::size_t i = 0; i < s.n; ++i) {
      double sum = 0;
      for (int c = 0; c < 3; ++c) sum += r[3 * i + std::size_t(c)];
      REQUIRE(close(sum, 1, 1e-12));
    }
  }
  // samples 1e4 standard deviations away: every exp(l_ik) underflows to 0, log-sum-exp does not
  Data far{{1e4, -2e4, 3e4, 5e4}, {}, 1};
  lab08::Gmm m = random_model(2, 1, 3);
  m.covs = {1.0, 2.0};
  std::vector<double> r;
  const double L = lab08::e_step(far.view(false), m, r);
  CHECK(std::isfinite(L));
  CHECK(close(L, vseg::cluster::gmm_avg_loglik(far.view(false), m), 1e-12));
  for (std::size_t i = 0; i < 4; ++i) CHECK(close(r[2 * i] + r[2 * i + 1], 1, 1e-12));
  CHECK(r[0] < 1e-100);  // the wider component takes the far samples
}

TEST_CASE("step3: M-step equals one engine iteration; a collapsed component needs reg_covar") {
  for (int d : {1, 2, 3}) {
    const Data data = blobs(800, d, 50 + d);
    const auto s = data.view(true);
    const lab08::Gmm init = vseg::cluster::gmm_init_kmeans(s, 3);
    std::vector<double> r;
    lab08::e_step(s, init, r);
    const lab08::Gmm m = lab08::m_step(s, r, init, 1e-6);
    vseg::cluster::GmmOptions opt;
    opt.max_iter = 1;
    opt.tol = 0;
    const auto e = vseg::cluster::gmm_fit_from(s, init, opt);
    for (int c = 0; c < 3; ++c) CHECK(close(m.weights[std::size_t(c)], e.model.weights[std::size_t(c)], 1e-10));
    for (std::size_t q = 0; q < m.means.size(); ++q) CHECK(close(m.means[q], e.model.means[q], 1e-9));
    for (std::size_t q = 0; q < m.covs.size(); ++q) CHECK(close(m.covs[q], e.model.covs[q], 1e-8));
  }
  // 20 identical samples owned by component 0, the rest by component 1
  Data data{{}, {}, 1};
  for (int i = 0; i < 20; ++i) data.x.push_back(7.5);
  for (int i = 0; i < 20; ++i) data.x.push_back(i * 0.37);
  std::vector<double> r;
  for (int i = 0; i < 40; ++i) r.insert(r.end(), {i < 20 ? 1.0 : 0.0, i < 20 ? 0.0 : 1.0});
  const lab08::Gmm prev = random_model(2, 1, 9);
  const lab08::Gmm raw = lab08::m_step(data.view(false), r, prev, 0.0);
  CHECK(raw.covs[0] == 0.0);  // a zero variance: no density
  std::vector<double> l;
  CHECK_THROWS_AS(lab08::log_joint(data.view(false), raw, l), std::domain_error);
  const lab08::Gmm reg = lab08::m_step(data.view(false), r, prev, 1e-6);
  CHECK(close(reg.covs[0], 1e-6, 1e-9));
  CHECK(close(reg.weights[0], 0.5, 1e-15));
  lab08::log_joint(data.view(false), reg, l);
  CHECK(std::isfinite(l[0]));
  // a component that owns nothing keeps its parameters with weight 0
  std::vector<double> r1(80, 0.0);
  for (int i = 0; i < 40; ++i) r1[std::size_t(2 * i + 1)] = 1;
  const lab08::Gmm dead = lab08::m_step(data.view(false), r1, prev, 1e-6);
  CHECK(dead.weights[0] == 0.0);
  CHECK(dead.means[0] == prev.means[0]);
  CHECK(dead.covs[0] == prev.covs[0]);
}

TEST_CASE("step4: EM equals the engine's gmm_fit_from: the same log-likelihood history; L never decreases") {
  for (int d : {1, 2}) {
    const Data data = blobs(2000, d, 60 + d);
    const auto s = data.view(true);
    const lab08::Gmm init = vseg::cluster::gmm_init_kmeans(s, 3);
    vseg::cluster::GmmOptions opt;
    opt.max_iter = 100;
    opt.tol = 1e-7;
    const auto e = vseg::cluster::gmm_fit_from(s, init, opt);
    const auto r = lab08::em_fit(s, init, opt.max_iter, opt.tol, opt.reg_covar);
    CHECK(std::abs(r.iterations - e.iterations) <= 1);
    const std::size_t common = std::min(r.loglik.size(), e.loglik.size());
    for (std::size_t t = 0; t < common; ++t) CHECK(close(r.loglik[t], e.loglik[t], 1e-9));
    for (std::size_t t = 1; t < r.loglik.size(); ++t) CHECK(r.loglik[t] >= r.loglik[t - 1] - 1e-12);
    MESSAGE("d = " << d << ": " << r.iterations << " iterations, L " << r.loglik.front() << " -> " << r.loglik.back());
  }
  // data with a cluster of identical samples: EM runs to the end only because of reg_covar,
  // and the collapsed component's density makes L large
  Data data{{}, {}, 1};
  Rng g{77};
  for (int i = 0; i < 30; ++i) data.x.push_back(4.0);
  for (int i = 0; i < 300; ++i) data.x.push_back(10 + 3 * g.normal());
  const auto s = data.view(false);
  lab08::Gmm init;
  init.k = 2, init.d = 1, init.weights = {0.5, 0.5}, init.means = {4.2, 10}, init.covs = {1, 9};
  const auto r = lab08::em_fit(s, init, 300, 1e-9, 1e-6);
  CHECK(std::isfinite(r.loglik.back()));
  MESSAGE("with a collapsed component: variance " << r.model.covs[0] << ", L " << r.loglik.back());
  CHECK(r.model.covs[0] < 1e-4);
}
