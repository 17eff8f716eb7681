// Tests of src/cluster/kmeans and gmm_em.
#include <doctest/doctest.h>
#include <omp.h>

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <vector>

#include "cluster/gmm_em.hpp"
#include "cluster/kmeans.hpp"
#include "core/error.hpp"

using namespace vseg;
using namespace vseg::cluster;

namespace {

struct Mixture {
  int d;
  std::vector<double> weights, means, sds;  // axis-aligned components, sds k * d
};

// n samples from the mixture (Box–Muller on SplitMix64), row-major n * d; labels optional.
std::vector<double> sample(const Mixture& m, std::size_t n, std::uint64_t seed, std::vector<int>* labels = nullptr) {
  SplitMix64 rng(seed);
  std::vector<double> x(n * m.d);
  const int k = int(m.weights.size());
  for (std::size_t i = 0; i < n; ++i) {
    double u = rng.uniform(), acc = 0;
    int c = 0;
    for (; c < k - 1; ++c) {
      acc += m.weights[c];
      if (u < acc) break;
    }
    if (labels) labels->push_back(c);
    for (int j = 0; j < m.d; ++j) {
      double r = std::sqrt(-2 * std::log(1 - rng.uniform())), t = 6.283185307179586 * rng.uniform();
      x[i * m.d + j] = m.means[c * m.d + j] + m.sds[c * m.d + j] * r * std::cos(t);
    }
  }
  return x;
}

Mixture three_blobs() {
  return Mixture{2, {0.5, 0.3, 0.2}, {100, 100, 120, 100, 100, 130}, {2, 1, 1, 3, 1.5, 1.5}};
}

// Index of the fitted component nearest to true mean c.
int match(const Gmm& g, const double* mu) {
  int best = 0;
  double bd = 1e300;
  for (int k = 0; k < g.k; ++k) {
    double s = 0;
    for (int j = 0; j < g.d; ++j) s += std::pow(g.means[k * g.d + j] - mu[j], 2);
    if (s < bd) bd = s, best = k;
  }
  return best;
}

}  // namespace

TEST_CASE("kmeans++: seeds are distinct samples and deterministic per seed") {
  Mixture m = three_blobs();
  std::vector<double> x = sample(m, 5000, 3);
  SampleView s{x.data(), nullptr, 5000, 2};
  auto a = kmeans_pp_seed(s, 3, 42), b = kmeans_pp_seed(s, 3, 42), c = kmeans_pp_seed(s, 3, 43);
  CHECK(a == b);
  CHECK(a != c);
  for (int k = 0; k < 3; ++k) {
    bool found = false;
    for (std::size_t i = 0; i < 5000 && !found; ++i) found = x[2 * i] == a[2 * k] && x[2 * i + 1] == a[2 * k + 1];
    CHECK(found);
  }
  // Zero-weight samples are never chosen.
  std::vector<double> w(5000, 0.0);
  for (std::size_t i = 0; i < 5000; i += 7) w[i] = 1.0;
  SampleView sw{x.data(), w.data(), 5000, 2};
  auto z = kmeans_pp_seed(sw, 3, 9);
  for (int k = 0; k < 3; ++k) {
    bool ok = false;
    for (std::size_t i = 0; i < 5000; i += 7) ok |= x[2 * i] == z[2 * k] && x[2 * i + 1] == z[2 * k + 1];
    CHECK(ok);
  }
}

TEST_CASE("kmeans: labels are the nearest centres and the blobs are found") {
  Mixture m = three_blobs();
  std::vector<int> truth;
  std::vector<double> x = sample(m, 20000, 5, &truth);
  SampleView s{x.data(), nullptr, 20000, 2};
  KMeansResult r = kmeans(s, 3, {});
  double J = 0;
  for (std::size_t i = 0; i < 20000; ++i) {
    int best = 0;
    double bd = 1e300;
    for (int k = 0; k < 3; ++k) {
      double q = std::pow(x[2 * i] - r.centers[2 * k], 2) + std::pow(x[2 * i + 1] - r.centers[2 * k + 1], 2);
      if (q < bd) bd = q, best = k;
    }
    REQUIRE(int(r.labels[i]) == best);
    J += bd;
  }
  CHECK(r.inertia == doctest::Approx(J).epsilon(1e-12));
  for (int c = 0; c < 3; ++c) {
    int k = 0;
    double bd = 1e300;
    for (int q = 0; q < 3; ++q) {
      double dd = std::hypot(r.centers[2 * q] - m.means[2 * c], r.centers[2 * q + 1] - m.means[2 * c + 1]);
      if (dd < bd) bd = dd, k = q;
    }
    CAPTURE(k);
    CHECK(bd < 0.5);
  }
}

TEST_CASE("gmm: EM log-likelihood never decreases (no regularisation)") {
  for (std::uint64_t seed = 1; seed <= 6; ++seed) {
    CAPTURE(seed);
    Mixture m{3, {0.4, 0.35, 0.25}, {0, 0, 0, 3, 1, 0, 1, 4, 2}, {1, 2, 0.5, 1, 1, 1, 2, 0.7, 1}};
    std::vector<double> x = sample(m, 6000, seed);
    GmmOptions o;
    o.reg_covar = 0;
    o.tol = 0;
    o.max_iter = 60;
    o.seed = seed;
    GmmResult r = gmm_fit(SampleView{x.data(), nullptr, 6000, 3}, 4, o);
    REQUIRE(r.loglik.size() == 60);
    for (std::size_t t = 1; t < r.loglik.size(); ++t) {
      CAPTURE(t);
      REQUIRE(r.loglik[t] >= r.loglik[t - 1] - 1e-12 * std::abs(r.loglik[t - 1]));
    }
    CHECK(r.avg_loglik >= r.loglik.back() - 1e-12);
  }
}

TEST_CASE("gmm: well-separated mixture recovered, means within 1%") {
  Mixture m = three_blobs();
  std::vector<double> x = sample(m, 60000, 11);
  GmmResult r = gmm_fit(SampleView{x.data(), nullptr, 60000, 2}, 3, {});
  CHECK(r.converged);
  for (int c = 0; c < 3; ++c) {
    int k = match(r.model, &m.means[2 * c]);
    CAPTURE(c);
    for (int j = 0; j < 2; ++j) {
      CHECK(std::abs(r.model.means[2 * k + j] - m.means[2 * c + j]) <= 0.01 * std::abs(m.means[2 * c + j]));
      // variance within 5%, covariance ~ 0
      CHECK(r.model.covs[4 * k + 3 * j] == doctest::Approx(m.sds[2 * c + j] * m.sds[2 * c + j]).epsilon(0.05));
    }
    CHECK(std::abs(r.model.covs[4 * k + 1]) < 0.05 * m.sds[2 * c] * m.sds[2 * c + 1]);
    CHECK(r.model.weights[k] == doctest::Approx(m.weights[c]).epsilon(0.03));
  }
}

TEST_CASE("gmm: integer weights equal duplicated samples") {
  Mixture m = three_blobs();
  std::vector<double> x = sample(m, 3000, 17);
  std::vector<double> w(3000), dup;
  SplitMix64 rng(4);
  for (std::size_t i = 0; i < 3000; ++i) {
    w[i] = double(rng.next() % 3);
    for (int c = 0; c < int(w[i]); ++c) dup.insert(dup.end(), &x[2 * i], &x[2 * i] + 2);
  }
  SampleView sw{x.data(), w.data(), 3000, 2}, sd{dup.data(), nullptr, dup.size() / 2, 2};
  GmmOptions o;
  o.tol = 0;
  o.max_iter = 30;
  Gmm init = gmm_init_kmeans(sd, 3, o);
  GmmResult a = gmm_fit_from(sw, init, o), b = gmm_fit_from(sd, init, o);
  CHECK(a.avg_loglik == doctest::Approx(b.avg_loglik).epsilon(1e-10));
  for (std::size_t q = 0; q < a.model.means.size(); ++q)
    CHECK(a.model.means[q] == doctest::Approx(b.model.means[q]).epsilon(1e-9));
  for (std::size_t q = 0; q < a.model.covs.size(); ++q)
    CHECK(a.model.covs[q] == doctest::Approx(b.model.covs[q]).epsilon(1e-8));
}

TEST_CASE("gmm: 1 thread and 2 threads give bit-identical results") {
  Mixture m{2, {0.5, 0.5}, {0, 0, 2, 1}, {1, 1, 1, 2}};
  std::vector<double> x = sample(m, 40000, 23);  // 10 chunks: the parallel path runs
  SampleView s{x.data(), nullptr, 40000, 2};
  GmmOptions o;
  o.tol = 0;
  o.max_iter = 12;
  int saved = omp_get_max_threads();
  omp_set_num_threads(1);
  GmmResult a = gmm_fit(s, 3, o);
  KMeansResult ka = kmeans(s, 4, {});
  omp_set_num_threads(2);
  GmmResult b = gmm_fit(s, 3, o);
  KMeansResult kb = kmeans(s, 4, {});
  omp_set_num_threads(saved);
  CHECK(a.loglik == b.loglik);
  CHECK(a.model.means == b.model.means);
  CHECK(a.model.covs == b.model.covs);
  CHECK(a.model.weights == b.model.weights);
  CHECK(ka.centers == kb.centers);
  CHECK(ka.inertia == kb.inertia);
}

TEST_CASE("gmm: BIC selects the true number of components") {
  Mixture m = three_blobs();
  std::vector<double> x = sample(m, 8000, 31);
  GmmSelection sel = gmm_select_bic(SampleView{x.data(), nullptr, 8000, 2}, 5, {});
  CHECK(sel.bic.size() == 5);
  CHECK(sel.best.model.k == 3);
  CHECK(sel.bic[2] < sel.bic[1]);
  CHECK(sel.bic[2] < sel.bic[3]);
}

TEST_CASE("gmm: incremental splitting of the widest component grows to the true k") {
  Mixture m{1, {0.3, 0.4, 0.3}, {0, 10, 20}, {1, 1, 1}};
  std::vector<double> x = sample(m, 9000, 37);
  GmmSplitOptions so;
  so.k_max = 6;
  GmmResult r = gmm_fit_incremental(SampleView{x.data(), nullptr, 9000, 1}, so, {});
  CHECK(r.model.k == 3);
  std::vector<double> mu = r.model.means;
  std::sort(mu.begin(), mu.end());
  CHECK(mu[0] == doctest::Approx(0).epsilon(0.1).scale(1));
  CHECK(mu[1] == doctest::Approx(10).epsilon(0.01));
  CHECK(mu[2] == doctest::Approx(20).epsilon(0.01));
}

TEST_CASE("gmm: malformed input is rejected with a message") {
  std::vector<double> x{1, 2, NAN, 4};
  CHECK_THROWS_AS(gmm_fit(SampleView{x.data(), nullptr, 2, 2}, 1, {}), Error);
  std::vector<double> y{1, 2, 3, 4};
  CHECK_THROWS_AS(gmm_fit(SampleView{y.data(), nullptr, 2, 2}, 3, {}), Error);
  std::vector<double> w{-1, 1};
  CHECK_THROWS_AS(kmeans(SampleView{y.data(), w.data(), 2, 2}, 1, {}), Error);
}

TEST_CASE("gmm: average log-likelihood equals a direct evaluation with std::exp and Eigen") {
  // Twin: log p(x) = log sum_k pi_k (2 pi)^(-d/2) |S_k|^(-1/2) exp(-1/2 (x-mu)^T S_k^-1 (x-mu)).
  for (int d = 1; d <= 5; ++d) {
    CAPTURE(d);
    Mixture m{d, {0.6, 0.4}, std::vector<double>(2 * d), std::vector<double>(2 * d)};
    for (int j = 0; j < 2 * d; ++j) m.means[j] = (j % 3) * 1.5 - (j / d), m.sds[j] = 0.5 + 0.25 * (j % 4);
    std::vector<double> x = sample(m, 3000, 50 + d);
    SampleView s{x.data(), nullptr, 3000, d};
    GmmOptions o;
    o.max_iter = 5;
    GmmResult r = gmm_fit(s, 3, o);
    const Gmm& g = r.model;
    double want = 0;
    for (std::size_t i = 0; i < 3000; ++i) {
      double p = 0;
      for (int k = 0; k < g.k; ++k) {
        Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> S(&g.covs[k * d * d], d, d);
        Eigen::Map<const Eigen::VectorXd> xi(&x[i * d], d), mu(&g.means[k * d], d);
        Eigen::VectorXd diff = xi - mu;
        double q = diff.dot(S.inverse() * diff);
        p += g.weights[k] * std::exp(-0.5 * q) / std::sqrt(std::pow(6.283185307179586, d) * S.determinant());
      }
      want += std::log(p);
    }
    want /= 3000;
    CHECK(r.avg_loglik == doctest::Approx(want).epsilon(1e-12));
    CHECK(gmm_avg_loglik(s, g) == doctest::Approx(want).epsilon(1e-12));
  }
}
