// Gaussian mixture EM with full covariances; see gmm_em.hpp for the math.
//
// Legend: K components, d dimensions, n samples; l_ik = log pi_k + log N(x_i | k);
// Linv_k = L_k^-1 (lower triangular, Sigma_k = L_k L_k^T); c_k = log pi_k - log|L_k| - d/2 log 2pi.
#include "cluster/gmm_em.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "cluster/kmeans.hpp"
#include "core/error.hpp"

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

// l_k for one sample into l[0..K). D > 0: compile-time dimension.
template <int D>
inline void log_joint(const Prepared& p, const double* x, double* l) {
  const int d = D > 0 ? D : p.d;
  double diff[D > 0 ? D : 64];
  for (int k = 0; k < p.k; ++k) {
    const double* mu = p.mu.data() + std::size_t(k) * d;
    const double* li = p.linv.data() + std::size_t(k) * d * d;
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
    std::vector<double> l(K);
    double diff[D > 0 ? D : 64];
#pragma omp for schedule(static)
    for (std::size_t c = 0; c < nc; ++c) {
      double* ps = part.data() + c * slot;
      double ll = 0;
      for (std::size_t i = c * kSampleChunk, e = std::min(n, (c + 1) * kSampleChunk); i < e; ++i) {
        const double* x = s.row(i);
        const double w = s.weight(i);
        log_joint<D>(p, x, l.data());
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
          const double* mu = p.mu.data() + std::size_t(k) * d;
          for (int j = 0; j < d; ++j) diff[j] = x[j] - mu[j];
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

// Runs the pass (dispatching the dimension), reduces the chunks in order, returns the
// weighted log-likelihood sum; stats (if requested) in sum[0 .. K*per).
double run_pass(const SampleView& s, const Prepared& p, std::vector<double>& part, std::vector<double>& sum,
                bool stats) {
  switch (p.d) {
    case 1: e_pass<1>(s, p, part, stats); break;
    case 2: e_pass<2>(s, p, part, stats); break;
    case 3: e_pass<3>(s, p, part, stats); break;
    case 4: e_pass<4>(s, p, part, stats); break;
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
