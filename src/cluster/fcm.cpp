#include "cluster/fcm.hpp"

#include <algorithm>
#include <cmath>

#include "cluster/kmeans.hpp"
#include "core/report.hpp"
#include "core/error.hpp"

namespace vseg::cluster {
namespace {

constexpr int kMaxClasses = 64;

// Memberships of one sample from its squared distances d2[0..k): u_k ∝ d2_k^(-1/(m-1)).
inline void memberships(const double* d2, int k, double m, double* u) {
  int zeros = 0;
  for (int c = 0; c < k; ++c) zeros += d2[c] == 0;
  if (zeros) {
    for (int c = 0; c < k; ++c) u[c] = d2[c] == 0 ? 1.0 / zeros : 0.0;
    return;
  }
  double sum = 0;
  if (m == 2) {
    for (int c = 0; c < k; ++c) sum += (u[c] = 1.0 / d2[c]);
  } else if (m == 1.5) {
    for (int c = 0; c < k; ++c) sum += (u[c] = 1.0 / (d2[c] * d2[c]));
  } else {
    double e = -1.0 / (m - 1);
    // scale by the smallest distance first so the powers cannot overflow or underflow
    double dmin = d2[0];
    for (int c = 1; c < k; ++c) dmin = std::min(dmin, d2[c]);
    for (int c = 0; c < k; ++c) sum += (u[c] = std::pow(d2[c] / dmin, e));
  }
  for (int c = 0; c < k; ++c) u[c] /= sum;
}

inline double power_m(double u, double m) {
  if (m == 2) return u * u;
  if (m == 1.5) return u * std::sqrt(u);
  return std::pow(u, m);
}

// One pass over the samples: per chunk, sums of w u^m x (k * d), of w u^m (k) and J_m (1),
// accumulated in locals and stored once into the chunk's slot. D > 0 fixes the dimension
// at compile time (unrolled inner loops), and likewise K > 0 the class count; 0 = runtime.
template <int D, int K>
void fcm_pass(const SampleView& s, int k_runtime, int d_runtime, double m, const double* centers, double* partial,
              std::size_t slot) {
  const int d = D > 0 ? D : d_runtime;
  const int k = K > 0 ? K : k_runtime;
  const std::size_t chunks = sample_chunks(s.n);
#pragma omp parallel for schedule(static) if (chunks >= kMinParallelChunks)
  for (std::int64_t ch = 0; ch < std::int64_t(chunks); ++ch) {
    double acc[kMaxClasses * 5 + 1];  // D <= 4 uses the stack; larger d the chunk's slot
    double* a = (D > 0) ? acc : &partial[std::size_t(ch) * slot];
    static_assert(kMaxClasses * 5 + 1 >= kMaxClasses * (4 + 1) + 1);
    std::fill(a, a + slot, 0.0);
    double d2[kMaxClasses], u[kMaxClasses];
    const std::size_t end = std::min(s.n, std::size_t(ch + 1) * kSampleChunk);
    for (std::size_t i = std::size_t(ch) * kSampleChunk; i < end; ++i) {
      const double* x = s.row(i);
      for (int c = 0; c < k; ++c) {
        double sum = 0;
        for (int q = 0; q < d; ++q) {
          double t = x[q] - centers[c * d + q];
          sum += t * t;
        }
        d2[c] = sum;
      }
      memberships(d2, k, m, u);
      const double w = s.weight(i);
      double j = 0;
      for (int c = 0; c < k; ++c) {
        double um = w * power_m(u[c], m);
        a[std::size_t(k * d + c)] += um;
        j += um * d2[c];
        for (int q = 0; q < d; ++q) a[c * d + q] += um * x[q];
      }
      a[slot - 1] += j;
    }
    if (D > 0) std::copy(a, a + slot, &partial[std::size_t(ch) * slot]);
  }
}

}  // namespace

FcmResult fcm(const SampleView& s, int k, const FcmOptions& opt) {
  validate_samples(s, "fcm");
  return fcm_from(s, kmeans_pp_seed(s, k, opt.seed), opt);
}

FcmResult fcm_from(const SampleView& s, std::vector<double> centers, const FcmOptions& opt) {
  validate_samples(s, "fcm");
  const int d = s.d;
  const int k = int(centers.size() / std::size_t(d));
  if (k < 1 || k > kMaxClasses || centers.size() != std::size_t(k) * std::size_t(d))
    throw Error("fcm: need 1.." + std::to_string(kMaxClasses) + " centres of dimension " + std::to_string(d));
  if (!(opt.m > 1)) throw Error("fcm: the fuzzifier m must be > 1");
  // extent of the data, for a scale-free tolerance
  double extent = 0;
  for (int a = 0; a < d; ++a) {
    double lo = 1e300, hi = -1e300;
    for (std::size_t i = 0; i < s.n; ++i) lo = std::min(lo, s.row(i)[a]), hi = std::max(hi, s.row(i)[a]);
    extent = std::max(extent, hi - lo);
  }
  const double tol = opt.tol * (extent > 0 ? extent : 1.0);

  FcmResult r;
  const std::size_t chunks = sample_chunks(s.n);
  const std::size_t slot = std::size_t(k) * std::size_t(d + 1) + 1;  // sum u^m x (k*d), sum u^m (k), J
  std::vector<double> partial(chunks * slot);
  // the pass specialised for the common small dimensions and class counts
  using Pass = void (*)(const SampleView&, int, int, double, const double*, double*, std::size_t);
  static constexpr Pass kPasses[5][5] = {
      {fcm_pass<0, 0>, fcm_pass<0, 0>, fcm_pass<0, 2>, fcm_pass<0, 3>, fcm_pass<0, 4>},
      {fcm_pass<1, 0>, fcm_pass<1, 0>, fcm_pass<1, 2>, fcm_pass<1, 3>, fcm_pass<1, 4>},
      {fcm_pass<2, 0>, fcm_pass<2, 0>, fcm_pass<2, 2>, fcm_pass<2, 3>, fcm_pass<2, 4>},
      {fcm_pass<3, 0>, fcm_pass<3, 0>, fcm_pass<3, 2>, fcm_pass<3, 3>, fcm_pass<3, 4>},
      {fcm_pass<4, 0>, fcm_pass<4, 0>, fcm_pass<4, 2>, fcm_pass<4, 3>, fcm_pass<4, 4>}};
  const Pass pass = kPasses[d <= 4 ? d : 0][k <= 4 ? k : 0];
  Progress progress("fcm", std::uint64_t(std::max(opt.max_iter, 0)));
  for (int it = 0; it < opt.max_iter; ++it) {
    progress.advance();
    pass(s, k, d, opt.m, centers.data(), partial.data(), slot);
    // chunk sums in chunk order: the same result for every thread count
    std::vector<double> total(slot, 0.0);
    for (std::size_t ch = 0; ch < chunks; ++ch)
      for (std::size_t q = 0; q < slot; ++q) total[q] += partial[ch * slot + q];
    r.objective.push_back(total[slot - 1]);  // J of this pass
    double move = 0;
    for (int c = 0; c < k; ++c) {
      double wsum = total[std::size_t(k * d + c)];
      if (!(wsum > 0)) continue;  // an empty class keeps its centre
      for (int a = 0; a < d; ++a) {
        double nc = total[std::size_t(c * d + a)] / wsum;
        move = std::max(move, std::abs(nc - centers[std::size_t(c * d + a)]));
        centers[std::size_t(c * d + a)] = nc;
      }
    }
    r.iterations = it + 1;
    if (move <= tol) {
      r.converged = true;
      break;
    }
  }
  r.centers = centers;
  // final memberships and labels from the final centres
  r.labels.resize(s.n);
  if (opt.keep_memberships) r.memberships.resize(s.n * std::size_t(k));
#pragma omp parallel for schedule(static)
  for (std::int64_t i = 0; i < std::int64_t(s.n); ++i) {
    double d2[kMaxClasses], u[kMaxClasses];
    const double* x = s.row(std::size_t(i));
    for (int c = 0; c < k; ++c) {
      double sum = 0;
      for (int a = 0; a < d; ++a) {
        double t = x[a] - centers[std::size_t(c * d + a)];
        sum += t * t;
      }
      d2[c] = sum;
    }
    memberships(d2, k, opt.m, u);
    int best = 0;
    for (int c = 1; c < k; ++c)
      if (u[c] > u[best]) best = c;
    r.labels[std::size_t(i)] = std::uint32_t(best);
    if (opt.keep_memberships)
      for (int c = 0; c < k; ++c) r.memberships[std::size_t(i) * std::size_t(k) + std::size_t(c)] = u[c];
  }
  return r;
}

}  // namespace vseg::cluster
