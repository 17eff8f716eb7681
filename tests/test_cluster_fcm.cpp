// Tests of cluster::fcm: the fused, chunked implementation against a slow, literal twin,
// monotone objective, recovery of separated clusters, weights, thread independence.
#include <doctest/doctest.h>
#include <omp.h>

#include <cmath>
#include <random>

#include "cluster/fcm.hpp"

using namespace vseg::cluster;

namespace {

// Literal FCM iteration from the equations, one formula per line (the lab's starting point).
std::vector<double> fcm_twin_step(const std::vector<double>& x, const std::vector<double>& w, int d,
                                  const std::vector<double>& c, double m) {
  std::size_t n = x.size() / std::size_t(d);
  int k = int(c.size()) / d;
  std::vector<double> num(c.size(), 0.0), den(std::size_t(k), 0.0);
  for (std::size_t i = 0; i < n; ++i) {
    std::vector<double> dist2(static_cast<std::size_t>(k));
    for (int a = 0; a < k; ++a) {
      double s = 0;
      for (int q = 0; q < d; ++q) s += std::pow(x[i * d + q] - c[a * d + q], 2);
      dist2[a] = s;
    }
    for (int a = 0; a < k; ++a) {
      double sum = 0;
      for (int b = 0; b < k; ++b) sum += std::pow(dist2[a] / dist2[b], 1.0 / (m - 1));
      double u = 1.0 / sum;
      double um = w[i] * std::pow(u, m);
      den[a] += um;
      for (int q = 0; q < d; ++q) num[a * d + q] += um * x[i * d + q];
    }
  }
  std::vector<double> out(c.size());
  for (int a = 0; a < k; ++a)
    for (int q = 0; q < d; ++q) out[a * d + q] = num[a * d + q] / den[a];
  return out;
}

struct Blobs {
  std::vector<double> x, w;
  std::vector<double> truth;  // k * 2
};

Blobs blobs(std::size_t per_blob, std::uint32_t seed) {
  Blobs b;
  b.truth = {0, 0, 10, 0, 5, 9};
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0, 0.5);
  for (int c = 0; c < 3; ++c)
    for (std::size_t i = 0; i < per_blob; ++i) {
      b.x.push_back(b.truth[2 * c] + g(rng));
      b.x.push_back(b.truth[2 * c + 1] + g(rng));
      b.w.push_back(1.0);
    }
  return b;
}

}  // namespace

TEST_CASE("fcm: one iteration equals the literal twin for m = 1.5, 2 and 3") {
  Blobs b = blobs(200, 1);
  SampleView s{b.x.data(), b.w.data(), b.w.size(), 2};
  std::vector<double> c0 = {1, 1, 8, 1, 4, 7};
  for (double m : {1.5, 2.0, 3.0}) {
    CAPTURE(m);
    FcmOptions o;
    o.m = m;
    o.max_iter = 1;
    FcmResult r = fcm_from(s, c0, o);
    std::vector<double> twin = fcm_twin_step(b.x, b.w, 2, c0, m);
    for (std::size_t q = 0; q < twin.size(); ++q) CHECK(r.centers[q] == doctest::Approx(twin[q]).epsilon(1e-12));
  }
}

TEST_CASE("fcm: objective never increases and separated blobs are recovered within 1%") {
  Blobs b = blobs(3000, 2);
  SampleView s{b.x.data(), nullptr, b.w.size(), 2};
  FcmOptions o;
  o.keep_memberships = true;
  FcmResult r = fcm(s, 3, o);
  CHECK(r.converged);
  for (std::size_t i = 1; i < r.objective.size(); ++i) CHECK(r.objective[i] <= r.objective[i - 1] * (1 + 1e-12));
  for (int t = 0; t < 3; ++t) {
    double best = 1e300;
    for (int c = 0; c < 3; ++c)
      best = std::min(best, std::hypot(r.centers[2 * c] - b.truth[2 * t], r.centers[2 * c + 1] - b.truth[2 * t + 1]));
    CHECK(best < 0.1);  // 1% of the blob spacing (10)
  }
  for (std::size_t i = 0; i < 50; ++i) {
    double sum = r.memberships[3 * i] + r.memberships[3 * i + 1] + r.memberships[3 * i + 2];
    CHECK(sum == doctest::Approx(1.0));
  }
  // labels follow blobs: the first 3000 samples share one label
  for (std::size_t i = 1; i < 3000; ++i) CHECK(r.labels[i] == r.labels[0]);
}

TEST_CASE("fcm: a weight of 2 equals the sample given twice") {
  Blobs b = blobs(100, 3);
  std::vector<double> x2 = b.x, w2 = b.w;
  // duplicate sample 0, and give it weight 2 in the other set
  x2.push_back(b.x[0]);
  x2.push_back(b.x[1]);
  w2.push_back(1.0);
  std::vector<double> w = b.w;
  w[0] = 2.0;
  std::vector<double> c0 = {1, 1, 8, 1, 4, 7};
  FcmOptions o;
  o.max_iter = 5;
  FcmResult a = fcm_from(SampleView{b.x.data(), w.data(), w.size(), 2}, c0, o);
  FcmResult c = fcm_from(SampleView{x2.data(), w2.data(), w2.size(), 2}, c0, o);
  for (std::size_t q = 0; q < 6; ++q) CHECK(a.centers[q] == doctest::Approx(c.centers[q]).epsilon(1e-12));
}

TEST_CASE("fcm: 1 thread and 2 threads give bit-identical centres") {
  Blobs b = blobs(20000, 4);
  SampleView s{b.x.data(), nullptr, b.w.size(), 2};
  int saved = omp_get_max_threads();
  omp_set_num_threads(1);
  FcmResult a = fcm(s, 3);
  omp_set_num_threads(2);
  FcmResult c = fcm(s, 3);
  omp_set_num_threads(saved);
  CHECK(a.centers == c.centers);
  CHECK(a.labels == c.labels);
  CHECK(a.iterations == c.iterations);
}
