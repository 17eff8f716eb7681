// k-means++ seeding and weighted Lloyd iterations; see kmeans.hpp.
#include "cluster/kmeans.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "core/error.hpp"

namespace vseg::cluster {

namespace {

inline double sqdist(const double* a, const double* b, int d) {
  double s = 0;
  for (int c = 0; c < d; ++c) {
    double t = a[c] - b[c];
    s += t * t;
  }
  return s;
}

// Picks the sample i with probability p_i / sum p, p given per sample; chunk sums make
// the draw independent of the thread count.
std::size_t draw(const std::vector<double>& p, double u) {
  const std::size_t n = p.size(), nc = sample_chunks(n);
  std::vector<double> cs(nc, 0.0);
#pragma omp parallel for schedule(static) if (nc >= kMinParallelChunks)
  for (std::size_t c = 0; c < nc; ++c) {
    double s = 0;
    for (std::size_t i = c * kSampleChunk, e = std::min(n, (c + 1) * kSampleChunk); i < e; ++i) s += p[i];
    cs[c] = s;
  }
  double total = 0;
  for (double v : cs) total += v;
  const double target = u * total;
  double acc = 0;
  std::size_t c = 0;
  while (c + 1 < nc && acc + cs[c] <= target) acc += cs[c++];
  const std::size_t e = std::min(n, (c + 1) * kSampleChunk);
  for (std::size_t i = c * kSampleChunk; i < e; ++i) {
    acc += p[i];
    if (acc > target && p[i] > 0) return i;
  }
  for (std::size_t i = e; i-- > 0;)  // rounding at the very end: the last positive entry
    if (p[i] > 0) return i;
  return 0;
}

}  // namespace

std::vector<double> kmeans_pp_seed(const SampleView& s, int k, std::uint64_t seed) {
  validate_samples(s, "kmeans++");
  const int d = s.d;
  const std::size_t n = s.n;
  std::size_t positive = 0;
  for (std::size_t i = 0; i < n; ++i) positive += s.weight(i) > 0;
  if (k < 1 || std::size_t(k) > positive)
    throw Error("kmeans++: k = " + std::to_string(k) + " needs 1 <= k <= " + std::to_string(positive) +
                " (samples with positive weight)");
  SplitMix64 rng(seed);
  std::vector<double> centers(std::size_t(k) * d);
  std::vector<double> p(n), dmin(n, std::numeric_limits<double>::infinity());
  for (std::size_t i = 0; i < n; ++i) p[i] = s.weight(i);
  for (int c = 0; c < k; ++c) {
    std::size_t pick = draw(p, rng.uniform());
    std::copy(s.row(pick), s.row(pick) + d, centers.begin() + std::size_t(c) * d);
    if (c + 1 == k) break;
    const double* cc = centers.data() + std::size_t(c) * d;
    // D_i^2 update and new weights p_i = w_i D_i^2 (duplicates of a centre get p = 0).
#pragma omp parallel for schedule(static) if (n >= kMinParallelChunks * kSampleChunk)
    for (std::size_t i = 0; i < n; ++i) {
      double q = sqdist(s.row(i), cc, d);
      if (q < dmin[i]) dmin[i] = q;
      p[i] = s.weight(i) * dmin[i];
    }
    double any = 0;
    for (std::size_t i = 0; i < n && any == 0; ++i) any = p[i];
    if (any == 0)  // fewer distinct points than k: fall back to weight-only draws
      for (std::size_t i = 0; i < n; ++i) p[i] = s.weight(i);
  }
  return centers;
}

KMeansResult kmeans_from(const SampleView& s, std::vector<double> centers, const KMeansOptions& opt) {
  validate_samples(s, "kmeans");
  const int d = s.d;
  const std::size_t n = s.n, nc = sample_chunks(n);
  if (centers.empty() || centers.size() % std::size_t(d))
    throw Error("kmeans: centre buffer size " + std::to_string(centers.size()) + " is not a positive multiple of d = " +
                std::to_string(d));
  const int k = int(centers.size() / std::size_t(d));
  KMeansResult r;
  r.labels.assign(n, 0);
  const std::size_t slot = std::size_t(k) * (d + 1) + 1;  // per chunk: k * (sum w x, sum w), J
  std::vector<double> part(nc * slot);
  std::vector<double> best_q(n);
  double prev = std::numeric_limits<double>::infinity();
  for (int it = 0; it < std::max(1, opt.max_iter); ++it) {
    // Assignment + partial sums per chunk (each chunk its own slot: any schedule is deterministic).
#pragma omp parallel for schedule(dynamic, 1) if (nc >= kMinParallelChunks)
    for (std::size_t c = 0; c < nc; ++c) {
      double* ps = part.data() + c * slot;
      std::fill(ps, ps + slot, 0.0);
      for (std::size_t i = c * kSampleChunk, e = std::min(n, (c + 1) * kSampleChunk); i < e; ++i) {
        const double* xi = s.row(i);
        int bk = 0;
        double bq = std::numeric_limits<double>::infinity();
        for (int j = 0; j < k; ++j) {
          double q = sqdist(xi, centers.data() + std::size_t(j) * d, d);
          if (q < bq) bq = q, bk = j;
        }
        r.labels[i] = std::uint32_t(bk);
        const double w = s.weight(i);
        best_q[i] = w * bq;
        double* acc = ps + std::size_t(bk) * (d + 1);
        for (int q = 0; q < d; ++q) acc[q] += w * xi[q];
        acc[d] += w;
        ps[slot - 1] += w * bq;
      }
    }
    std::vector<double> sum(slot, 0.0);
    for (std::size_t c = 0; c < nc; ++c)
      for (std::size_t q = 0; q < slot; ++q) sum[q] += part[c * slot + q];
    const double J = sum[slot - 1];
    r.inertia = J;
    r.iterations = it + 1;
    const bool done = it > 0 && prev - J <= opt.tol * prev;
    if (done || it + 1 >= opt.max_iter) break;
    prev = J;
    // Update; re-seed an empty cluster at the worst-served sample.
    for (int j = 0; j < k; ++j) {
      double* acc = sum.data() + std::size_t(j) * (d + 1);
      double* cj = centers.data() + std::size_t(j) * d;
      if (acc[d] > 0) {
        for (int q = 0; q < d; ++q) cj[q] = acc[q] / acc[d];
      } else {
        std::size_t worst = std::size_t(std::max_element(best_q.begin(), best_q.end()) - best_q.begin());
        std::copy(s.row(worst), s.row(worst) + d, cj);
        best_q[worst] = 0;
      }
    }
  }
  r.centers = std::move(centers);
  return r;
}

KMeansResult kmeans(const SampleView& s, int k, const KMeansOptions& opt) {
  return kmeans_from(s, kmeans_pp_seed(s, k, opt.seed), opt);
}

}  // namespace vseg::cluster
