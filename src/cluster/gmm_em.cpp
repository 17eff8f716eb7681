// Gaussian mixture EM with full covariances; see gmm_em.hpp for the math.
//
// Legend: K components, d dimensions, n samples; l_ik = log pi_k + log N(x_i | k);
// Linv_k = L_k^-1 (lower triangular, Sigma_k = L_k L_k^T); c_k = log pi_k - log|L_k| - d/2 log 2pi.
#include "cluster/gmm_em.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>
#include <string>

#include "cluster/kmeans.hpp"
#include "core/error.hpp"

// The 4-lane helpers below pass 32-byte vectors between internal inline functions only.
#pragma GCC diagnostic ignored "-Wpsabi"

namespace vseg::cluster {

namespace {

constexpr double kLog2Pi = 1.8378770664093454836;

// Per-component constants of one pass.
struct Prepared {
  int k, d;
  std::vector<double> c;     // k
  std::vector<double> mu;    // k * d
  std::vector<double> linv;  // k * d * d, lower triangle used
};

Prepared prepare(const Gmm& m) {
  Prepared p{m.k, m.d, std::vector<double>(m.k), m.means, std::vector<double>(std::size_t(m.k) * m.d * m.d, 0.0)};
  const int d = m.d;
  for (int k = 0; k < m.k; ++k) {
    Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> S(
        m.covs.data() + std::size_t(k) * d * d, d, d);
    Eigen::LLT<Eigen::MatrixXd> llt(S);
    if (llt.info() != Eigen::Success)
      throw Error("gmm: covariance of component " + std::to_string(k) +
                  " is not positive definite (increase the regularisation reg_covar)");
    Eigen::MatrixXd L = llt.matrixL();
    Eigen::MatrixXd Li = L.triangularView<Eigen::Lower>().solve(Eigen::MatrixXd::Identity(d, d));
    double logdet_half = 0;
    for (int j = 0; j < d; ++j) logdet_half += std::log(L(j, j));
    double w = m.weights[k];
    p.c[k] = (w > 0 ? std::log(w) : -std::numeric_limits<double>::infinity()) - logdet_half - 0.5 * d * kLog2Pi;
    for (int r = 0; r < d; ++r)
      for (int q = 0; q <= r; ++q) p.linv[(std::size_t(k) * d + r) * d + q] = Li(r, q);
  }
  return p;
}

// l_k for one sample into l[0..K); the differences x - mu_k into diff (K * d) when given.
// D > 0: compile-time dimension.
template <int D>
inline void log_joint(const Prepared& p, const double* x, double* l, double* diff_out = nullptr) {
  const int d = D > 0 ? D : p.d;
  double local[D > 0 ? D : 64];
  for (int k = 0; k < p.k; ++k) {
    const double* mu = p.mu.data() + std::size_t(k) * d;
    const double* li = p.linv.data() + std::size_t(k) * d * d;
    double* diff = diff_out ? diff_out + std::size_t(k) * d : local;
    for (int j = 0; j < d; ++j) diff[j] = x[j] - mu[j];
    double q = 0;
    for (int r = 0; r < d; ++r) {
      double y = 0;
      for (int c = 0; c <= r; ++c) y += li[r * d + c] * diff[c];
      q += y * y;
    }
    l[k] = p.c[k] - 0.5 * q;
  }
}

// log sum_k exp(l_k) = mx + log sum_k exp(l_k - mx), mx = max_k l_k. Overwrites l_k with
// e_k = exp(l_k - mx) and returns sum_k e_k in *esum (so r_k = e_k / esum).
inline double log_sum_exp(double* l, int K, double* esum) {
  double mx = l[0];
  for (int k = 1; k < K; ++k) mx = std::max(mx, l[k]);
  double s = 0;
  for (int k = 0; k < K; ++k) {
    l[k] = std::exp(l[k] - mx);
    s += l[k];
  }
  *esum = s;
  return mx + std::log(s);
}

// One E pass with statistics for the M-step. Per chunk slot layout, per component k:
// [N_k, S1_k (d), S2_k (d*d upper)] with S about mu_k, then the weighted log-likelihood.
template <int D>
void e_pass(const SampleView& s, const Prepared& p, std::vector<double>& part, bool stats) {
  const int K = p.k, d = D > 0 ? D : p.d;
  const std::size_t per = 1 + std::size_t(d) + std::size_t(d) * d;
  const std::size_t slot = std::size_t(K) * per + 1;
  const std::size_t n = s.n, nc = sample_chunks(n);
  part.assign(nc * slot, 0.0);
#pragma omp parallel if (nc >= kMinParallelChunks)
  {
    std::vector<double> l(K), diffs(std::size_t(K) * d);
    // Dynamic over chunks: each chunk owns its slot, so the sums do not depend on which
    // thread ran it, and a descheduled thread on a loaded machine does not stall the pass.
#pragma omp for schedule(dynamic, 1)
    for (std::size_t c = 0; c < nc; ++c) {
      double* ps = part.data() + c * slot;
      double ll = 0;
      for (std::size_t i = c * kSampleChunk, e = std::min(n, (c + 1) * kSampleChunk); i < e; ++i) {
        const double* x = s.row(i);
        const double w = s.weight(i);
        log_joint<D>(p, x, l.data(), diffs.data());
        double esum;
        const double lse = log_sum_exp(l.data(), K, &esum);
        if (w == 0) continue;
        ll += w * lse;
        if (!stats) continue;
        const double scale = w / esum;  // w r_ik = w e_k / sum_j e_j
        for (int k = 0; k < K; ++k) {
          const double rw = l[k] * scale;
          if (rw == 0) continue;
          double* acc = ps + std::size_t(k) * per;
          const double* diff = diffs.data() + std::size_t(k) * d;
          acc[0] += rw;
          for (int j = 0; j < d; ++j) acc[1 + j] += rw * diff[j];
          double* s2 = acc + 1 + d;
          for (int r = 0; r < d; ++r) {
            const double t = rw * diff[r];
            for (int q = r; q < d; ++q) s2[r * d + q] += t * diff[q];
          }
        }
      }
      ps[slot - 1] = ll;
    }
  }
}

// ---- blocked, vectorisable pass (d <= 4, K <= 16) ----
//
// Transcendentals dominate EM at small d: per sample K exp and one log. These inline
// versions have no calls or branches; relative error < 4e-16 (exp) and < 1e-15 (log), far
// below the 1e-6 per-sample log-likelihood agreement with scikit-learn that the benchmark
// checks (and the tests compare with std::exp / std::log at 1e-12).
//   exp(x), x <= 0 (0 below -708): x = k ln2 + r, |r| <= ln2/2, exp(r) by its Taylor
//     polynomial to degree 13 (Horner), 2^k from the exponent bits;
//   log(x), x >= 1 (a sum of exp(l_k - max) always is): x = 2^e m, m in [sqrt(1/2),
//     sqrt(2)), log m = 2 atanh(z), z = (m - 1) / (m + 1), |z| <= 0.1716, odd series to z^21.

// The same two functions on 4 lanes (GCC vector extensions: lane-wise arithmetic,
// compares give lane masks, casts between vector types reinterpret bits), so the block
// loops run without calls or branches on any x86-64 (two SSE2 halves, or one AVX2 op).
typedef double v4d __attribute__((vector_size(32)));
typedef std::int64_t v4i __attribute__((vector_size(32)));

inline v4d load4(const double* p) {
  v4d v;
  __builtin_memcpy(&v, p, sizeof v);
  return v;
}
inline void store4(double* p, v4d v) { __builtin_memcpy(p, &v, sizeof v); }

inline v4d exp_nonpos4(v4d x) {
  constexpr double kShift = 0x1.8p52, kLog2e = 1.4426950408889634074;
  constexpr double kLn2Hi = 6.93147180369123816490e-01, kLn2Lo = 1.90821492927058770002e-10;
  const v4d shift = {kShift, kShift, kShift, kShift}, zero = {0, 0, 0, 0}, floor = {-708.0, -708.0, -708.0, -708.0};
  const v4i small = x < floor;
  const v4d xc = small ? floor : x;
  const v4d t = xc * kLog2e + shift;
  const v4d k = t - shift;
  const v4d r = (xc - k * kLn2Hi) - k * kLn2Lo;
  v4d p = zero + 1.0 / 6227020800.0;
  p = p * r + 1.0 / 479001600.0;
  p = p * r + 1.0 / 39916800.0;
  p = p * r + 1.0 / 3628800.0;
  p = p * r + 1.0 / 362880.0;
  p = p * r + 1.0 / 40320.0;
  p = p * r + 1.0 / 5040.0;
  p = p * r + 1.0 / 720.0;
  p = p * r + 1.0 / 120.0;
  p = p * r + 1.0 / 24.0;
  p = p * r + 1.0 / 6.0;
  p = p * r + 0.5;
  p = p * r + 1.0;
  p = p * r + 1.0;
  const v4i ki = (v4i)t - (v4i)shift;
  const v4d scale = (v4d)((ki + 1023) << 52);
  return small ? zero : p * scale;
}

inline v4d log_ge1_4(v4d x) {
  constexpr double kShift = 0x1.8p52, kLn2 = 0.69314718055994530942;
  const v4d shift = {kShift, kShift, kShift, kShift}, sqrt2 = {1.4142135623730951, 1.4142135623730951, 1.4142135623730951, 1.4142135623730951};
  const v4i b = (v4i)x;
  v4i e = (b >> 52) - 1023;
  v4d m = (v4d)((b & 0x000FFFFFFFFFFFFFll) | 0x3FF0000000000000ll);  // [1, 2)
  const v4i big = m > sqrt2;
  m = big ? m * 0.5 : m;
  e = e - big;  // big is -1 in selected lanes
  const v4d ed = (v4d)((v4i)shift + e) - shift;
  const v4d z = (m - 1.0) / (m + 1.0), z2 = z * z;
  v4d q = z2 * 0.0 + 1.0 / 21;
  q = q * z2 + 1.0 / 19;
  q = q * z2 + 1.0 / 17;
  q = q * z2 + 1.0 / 15;
  q = q * z2 + 1.0 / 13;
  q = q * z2 + 1.0 / 11;
  q = q * z2 + 1.0 / 9;
  q = q * z2 + 1.0 / 7;
  q = q * z2 + 1.0 / 5;
  q = q * z2 + 1.0 / 3;
  q = q * z2 + 1.0;
  return ed * kLn2 + 2.0 * z * q;
}

// Scratch of one thread for the blocked pass: [k][i] and [k][j][i] so the loops over the
// samples i of a block are unit-stride.
struct BlockScratch {
  static constexpr int B = 256;
  std::vector<double> L, Dm, m, s, w;
  BlockScratch(int K, int d) : L(std::size_t(K) * B), Dm(std::size_t(K) * d * B), m(B), s(B), w(B) {}
};

// One chunk of samples [begin, end) into its slot ps (layout of e_pass).
template <int D>
[[gnu::always_inline]] inline void chunk_pass(const SampleView& s, const Prepared& p, std::size_t begin,
                                              std::size_t end, double* ps, bool stats, BlockScratch& sc) {
  constexpr int B = BlockScratch::B;
  constexpr int NS2 = D * (D + 1) / 2;
  const int K = p.k;
  const std::size_t per = 1 + std::size_t(D) + std::size_t(D) * D;
  double* Lb = sc.L.data();
  double* Db = sc.Dm.data();
  double* mb = sc.m.data();
  double* sb = sc.s.data();
  double* wb = sc.w.data();
  double ll = 0;
  for (std::size_t b0 = begin; b0 < end; b0 += B) {
    const int nb = int(std::min<std::size_t>(B, end - b0));
    const double* xb = s.x + b0 * D;
    for (int i = 0; i < nb; ++i) wb[i] = s.w ? s.w[b0 + i] : 1.0;
    for (int k = 0; k < K; ++k) {
      const double* mu = p.mu.data() + std::size_t(k) * D;
      const double* li = p.linv.data() + std::size_t(k) * D * D;
      const double ck = p.c[k];
      double* lk = Lb + std::size_t(k) * B;
      double* dk = Db + std::size_t(k) * D * B;
#pragma omp simd
      for (int i = 0; i < nb; ++i) {
        double df[D];
        for (int j = 0; j < D; ++j) {
          df[j] = xb[std::size_t(i) * D + j] - mu[j];
          dk[j * B + i] = df[j];
        }
        double q = 0;
        for (int r = 0; r < D; ++r) {
          double y = 0;
          for (int cc = 0; cc <= r; ++cc) y += li[r * D + cc] * df[cc];
          q += y * y;
        }
        lk[i] = ck - 0.5 * q;
      }
    }
    for (int i = 0; i < nb; ++i) mb[i] = Lb[i];
    for (int k = 1; k < K; ++k) {
      const double* lk = Lb + std::size_t(k) * B;
#pragma omp simd
      for (int i = 0; i < nb; ++i) mb[i] = lk[i] > mb[i] ? lk[i] : mb[i];
    }
    // Pad the block to a multiple of 4 lanes: weight 0, l = 0, so padded lanes add 0.
    const int nb4 = (nb + 3) & ~3;
    for (int i = nb; i < nb4; ++i) {
      wb[i] = 0;
      mb[i] = 0;
      for (int k = 0; k < K; ++k) Lb[std::size_t(k) * B + i] = 0;
      for (std::size_t j = 0; j < std::size_t(K) * D; ++j) Db[j * B + i] = 0;
    }
    for (int i = 0; i < nb4; ++i) sb[i] = 0;
    for (int k = 0; k < K; ++k) {
      double* lk = Lb + std::size_t(k) * B;
      for (int i = 0; i < nb4; i += 4) {
        const v4d e = exp_nonpos4(load4(lk + i) - load4(mb + i));
        store4(lk + i, e);
        store4(sb + i, load4(sb + i) + e);
      }
    }
    v4d ll4 = {0, 0, 0, 0};
    for (int i = 0; i < nb4; i += 4) ll4 += load4(wb + i) * (load4(mb + i) + log_ge1_4(load4(sb + i)));
    ll += (ll4[0] + ll4[1]) + (ll4[2] + ll4[3]);
    if (!stats) continue;
#pragma omp simd
    for (int i = 0; i < nb4; ++i) sb[i] = wb[i] / sb[i];  // w_i / sum_j e_ij
    for (int k = 0; k < K; ++k) {
      const double* ek = Lb + std::size_t(k) * B;
      const double* dk = Db + std::size_t(k) * D * B;
      double n_k = 0, s1[D], s2[NS2];
      for (int j = 0; j < D; ++j) s1[j] = 0;
      for (int j = 0; j < NS2; ++j) s2[j] = 0;
#pragma omp simd reduction(+ : n_k, s1[:D], s2[:NS2])
      for (int i = 0; i < nb; ++i) {
        const double rw = ek[i] * sb[i];
        n_k += rw;
        int t = 0;
        for (int r = 0; r < D; ++r) {
          const double a = rw * dk[r * B + i];
          s1[r] += a;
          for (int q = r; q < D; ++q) s2[t++] += a * dk[q * B + i];
        }
      }
      double* acc = ps + std::size_t(k) * per;
      acc[0] += n_k;
      int t = 0;
      for (int r = 0; r < D; ++r) {
        acc[1 + r] += s1[r];
        for (int q = r; q < D; ++q) acc[1 + D + r * D + q] += s2[t++];
      }
    }
  }
  ps[per * std::size_t(K)] = ll;
}

// Each dimension's chunk kernel compiled twice, for AVX2 and for the baseline, picked at
// load time (GCC function multi-versioning). Both give the same result for any thread
// count; the two ISAs may differ in the last bits (vector width changes the order of
// the per-block sums). The 4-lane inline exp/log makes an EM iteration clearly faster than
// std::exp / std::log per sample (bench_cluster gmm; figures:
// paper/measurements_from_code_comments.md).
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__) && !defined(__SANITIZE_ADDRESS__)
#define VSEG_GMM_CLONES __attribute__((target_clones("avx2", "default")))
#else
#define VSEG_GMM_CLONES
#endif
#define VSEG_GMM_CHUNK(D)                                                                                 \
  VSEG_GMM_CLONES void chunk_pass_##D(const SampleView& s, const Prepared& p, std::size_t b, std::size_t e, \
                                      double* ps, bool stats, BlockScratch& sc) {                          \
    chunk_pass<D>(s, p, b, e, ps, stats, sc);                                                             \
  }
VSEG_GMM_CHUNK(1)
VSEG_GMM_CHUNK(2)
VSEG_GMM_CHUNK(3)
VSEG_GMM_CHUNK(4)
#undef VSEG_GMM_CHUNK

void e_pass_blocked(const SampleView& s, const Prepared& p, std::vector<double>& part, bool stats) {
  const int K = p.k, d = p.d;
  const std::size_t per = 1 + std::size_t(d) + std::size_t(d) * d;
  const std::size_t slot = std::size_t(K) * per + 1;
  const std::size_t n = s.n, nc = sample_chunks(n);
  part.assign(nc * slot, 0.0);
  using Fn = void (*)(const SampleView&, const Prepared&, std::size_t, std::size_t, double*, bool, BlockScratch&);
  const Fn fn = d == 1 ? chunk_pass_1 : d == 2 ? chunk_pass_2 : d == 3 ? chunk_pass_3 : chunk_pass_4;
#pragma omp parallel if (nc >= kMinParallelChunks)
  {
    BlockScratch sc(K, d);
    // Dynamic over chunks: each chunk owns its slot, so the sums do not depend on which
    // thread ran it, and a descheduled thread on a loaded machine does not stall the pass.
#pragma omp for schedule(dynamic, 1)
    for (std::size_t c = 0; c < nc; ++c)
      fn(s, p, c * kSampleChunk, std::min(n, (c + 1) * kSampleChunk), part.data() + c * slot, stats, sc);
  }
}

// Runs the pass (dispatching the dimension), reduces the chunks in order, returns the
// weighted log-likelihood sum; stats (if requested) in sum[0 .. K*per).
double run_pass(const SampleView& s, const Prepared& p, std::vector<double>& part, std::vector<double>& sum,
                bool stats) {
  const bool blocked = p.k <= 16;
  switch (blocked ? p.d : 0) {
    case 1:
    case 2:
    case 3:
    case 4: e_pass_blocked(s, p, part, stats); break;
    default:
      if (p.d > 64) throw Error("gmm: feature dimension " + std::to_string(p.d) + " above 64");
      e_pass<0>(s, p, part, stats);
  }
  const std::size_t nc = sample_chunks(s.n);
  const std::size_t slot = part.size() / nc;
  sum.assign(slot, 0.0);
  for (std::size_t c = 0; c < nc; ++c)
    for (std::size_t q = 0; q < slot; ++q) sum[q] += part[c * slot + q];
  return sum[slot - 1];
}

double total_weight(const SampleView& s) {
  double t = 0;
  for (std::size_t c = 0, nc = sample_chunks(s.n); c < nc; ++c) {
    double ct = 0;
    for (std::size_t i = c * kSampleChunk, e = std::min(s.n, (c + 1) * kSampleChunk); i < e; ++i) ct += s.weight(i);
    t += ct;
  }
  return t;
}

// M-step from the reduced statistics (about the old means) into m.
void m_step(const std::vector<double>& sum, double reg, Gmm& m) {
  const int K = m.k, d = m.d;
  const std::size_t per = 1 + std::size_t(d) + std::size_t(d) * d;
  double ntot = 0;
  for (int k = 0; k < K; ++k) ntot += sum[std::size_t(k) * per];
  for (int k = 0; k < K; ++k) {
    const double* acc = sum.data() + std::size_t(k) * per;
    const double nk = acc[0];
    m.weights[k] = nk / ntot;
    if (!(nk > 0)) continue;  // dead component: keep its mean and covariance, weight 0
    double* mu = m.means.data() + std::size_t(k) * d;
    double* S = m.covs.data() + std::size_t(k) * d * d;
    double shift[64];
    for (int j = 0; j < d; ++j) shift[j] = acc[1 + j] / nk;
    for (int r = 0; r < d; ++r)
      for (int q = r; q < d; ++q) {
        double v = acc[1 + d + r * d + q] / nk - shift[r] * shift[q];
        if (r == q) v += reg;
        S[r * d + q] = S[q * d + r] = v;
      }
    for (int j = 0; j < d; ++j) mu[j] += shift[j];
  }
}

}  // namespace

void validate_gmm(const Gmm& m, const char* what) {
  if (m.k < 1 || m.d < 1) throw Error(std::string(what) + ": model needs k >= 1 and d >= 1");
  if (m.weights.size() != std::size_t(m.k) || m.means.size() != std::size_t(m.k) * m.d ||
      m.covs.size() != std::size_t(m.k) * m.d * m.d)
    throw Error(std::string(what) + ": model arrays do not match k = " + std::to_string(m.k) +
                ", d = " + std::to_string(m.d));
  for (double w : m.weights)
    if (!(w >= 0)) throw Error(std::string(what) + ": negative mixture weight");
  (void)prepare(m);  // throws on a covariance that is not positive definite
}

double gmm_bic(double avg_loglik, double total_w, int k, int d) {
  const double p = (k - 1) + double(k) * d + double(k) * d * (d + 1) / 2.0;
  return -2.0 * total_w * avg_loglik + p * std::log(total_w);
}

Gmm gmm_init_kmeans(const SampleView& s, int k, const GmmOptions& opt) {
  KMeansOptions ko;
  ko.seed = opt.seed;
  ko.max_iter = std::max(1, opt.kmeans_iter);
  KMeansResult km = kmeans(s, k, ko);
  const int d = s.d;
  Gmm m{k, d, std::vector<double>(k), km.centers, std::vector<double>(std::size_t(k) * d * d, 0.0)};
  // One M-step from the hard labels, accumulated about the k-means centres.
  const std::size_t per = 1 + std::size_t(d) + std::size_t(d) * d;
  std::vector<double> sum(std::size_t(k) * per, 0.0);
  for (std::size_t i = 0; i < s.n; ++i) {
    const std::uint32_t c = km.labels[i];
    const double w = s.weight(i);
    double* acc = sum.data() + std::size_t(c) * per;
    const double* x = s.row(i);
    const double* mu = km.centers.data() + std::size_t(c) * d;
    acc[0] += w;
    for (int r = 0; r < d; ++r) {
      acc[1 + r] += w * (x[r] - mu[r]);
      for (int q = r; q < d; ++q) acc[1 + d + r * d + q] += w * (x[r] - mu[r]) * (x[q] - mu[q]);
    }
  }
  m_step(sum, opt.reg_covar, m);
  for (int c = 0; c < k; ++c)  // an empty cluster (zero weight) gets a unit covariance
    if (!(m.weights[c] > 0))
      for (int r = 0; r < d; ++r) m.covs[std::size_t(c) * d * d + r * d + r] = 1.0;
  return m;
}

namespace {

// A fit whose parameters or likelihood left the double range is an error, never a result.
void require_finite_fit(const GmmResult& r) {
  auto finite = [](const std::vector<double>& v) {
    return std::all_of(v.begin(), v.end(), [](double x) { return std::isfinite(x); });
  };
  if (!finite(r.model.weights) || !finite(r.model.means) || !finite(r.model.covs) || !std::isfinite(r.avg_loglik) ||
      !std::isfinite(r.bic))
    throw Error("gmm: the fit left the double range (non-finite " +
                std::string(!finite(r.model.covs) || !finite(r.model.means) ? "parameters" : "log-likelihood") +
                "); rescale the samples");
}

}  // namespace

GmmResult gmm_fit_from(const SampleView& s, const Gmm& init, const GmmOptions& opt) {
  validate_samples(s, "gmm");
  validate_gmm(init, "gmm");
  if (init.d != s.d)
    throw Error("gmm: model dimension " + std::to_string(init.d) + " differs from the samples' " + std::to_string(s.d));
  GmmResult r;
  r.model = init;
  const double W = total_weight(s);
  std::vector<double> part, sum;
  double prev = -std::numeric_limits<double>::infinity();
  for (int it = 0; it < opt.max_iter; ++it) {
    Prepared p = prepare(r.model);
    double L = run_pass(s, p, part, sum, true) / W;
    r.loglik.push_back(L);
    r.iterations = it + 1;
    if (opt.tol > 0 && it > 0 && L - prev < opt.tol) {
      r.converged = true;  // the model of this pass is kept (no further M-step)
      break;
    }
    prev = L;
    m_step(sum, opt.reg_covar, r.model);
  }
  r.avg_loglik = gmm_avg_loglik(s, r.model);
  r.bic = gmm_bic(r.avg_loglik, W, r.model.k, r.model.d);
  require_finite_fit(r);
  return r;
}

GmmResult gmm_fit(const SampleView& s, int k, const GmmOptions& opt) {
  return gmm_fit_from(s, gmm_init_kmeans(s, k, opt), opt);
}

double gmm_avg_loglik(const SampleView& s, const Gmm& m) {
  validate_samples(s, "gmm");
  Prepared p = prepare(m);
  std::vector<double> part, sum;
  return run_pass(s, p, part, sum, false) / total_weight(s);
}

void gmm_log_joint(const SampleView& s, const Gmm& m, double* out) {
  Prepared p = prepare(m);
  const std::size_t n = s.n;
#pragma omp parallel for schedule(static) if (n >= kMinParallelChunks * kSampleChunk)
  for (std::size_t i = 0; i < n; ++i) log_joint<0>(p, s.row(i), out + i * std::size_t(m.k));
}

std::vector<std::uint32_t> gmm_labels(const SampleView& s, const Gmm& m) {
  Prepared p = prepare(m);
  std::vector<std::uint32_t> lab(s.n);
#pragma omp parallel if (s.n >= kMinParallelChunks * kSampleChunk)
  {
    std::vector<double> l(m.k);
#pragma omp for schedule(static)
    for (std::size_t i = 0; i < s.n; ++i) {
      log_joint<0>(p, s.row(i), l.data());
      lab[i] = std::uint32_t(std::max_element(l.begin(), l.end()) - l.begin());
    }
  }
  return lab;
}

GmmSelection gmm_select_bic(const SampleView& s, int k_max, const GmmOptions& opt) {
  if (k_max < 1) throw Error("gmm: k_max must be >= 1");
  GmmSelection sel;
  for (int k = 1; k <= k_max; ++k) {
    GmmResult r = gmm_fit(s, k, opt);
    sel.bic.push_back(r.bic);
    if (k == 1 || r.bic < sel.best.bic) sel.best = std::move(r);
  }
  return sel;
}

GmmResult gmm_fit_incremental(const SampleView& s, const GmmSplitOptions& so, const GmmOptions& opt) {
  GmmResult cur = gmm_fit(s, 1, opt);
  const int d = s.d;
  while (cur.model.k < so.k_max) {
    const Gmm& m = cur.model;
    // The widest component: largest covariance eigenvalue.
    int wide = 0;
    double lam = -1;
    Eigen::VectorXd axis;
    for (int k = 0; k < m.k; ++k) {
      Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> S(
          m.covs.data() + std::size_t(k) * d * d, d, d);
      Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es{Eigen::MatrixXd(S)};
      if (es.eigenvalues()(d - 1) > lam) lam = es.eigenvalues()(d - 1), wide = k, axis = es.eigenvectors().col(d - 1);
    }
    Gmm g = m;
    g.k = m.k + 1;
    g.weights.push_back(0);
    g.means.resize(std::size_t(g.k) * d);
    g.covs.resize(std::size_t(g.k) * d * d);
    const double off = so.split * std::sqrt(lam);
    g.weights[wide] = g.weights[m.k] = m.weights[wide] / 2;
    for (int j = 0; j < d; ++j) {
      const double mu = m.means[std::size_t(wide) * d + j];
      g.means[std::size_t(wide) * d + j] = mu + off * axis(j);
      g.means[std::size_t(m.k) * d + j] = mu - off * axis(j);
    }
    const double shrink = so.split * so.split * lam;
    for (int r = 0; r < d; ++r)
      for (int q = 0; q < d; ++q) {
        double v = m.covs[std::size_t(wide) * d * d + r * d + q] - shrink * axis(r) * axis(q);
        g.covs[std::size_t(wide) * d * d + r * d + q] = v;
        g.covs[std::size_t(m.k) * d * d + r * d + q] = v;
      }
    GmmResult next = gmm_fit_from(s, g, opt);
    if (next.avg_loglik - cur.avg_loglik < so.add_threshold) break;
    cur = std::move(next);
  }
  return cur;
}

}  // namespace vseg::cluster
