// Lab 08, reference solution: a hand-written Cholesky factor per component, log-sum-exp in
// the E-step, a two-pass M-step.
#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <vector>

#include "common/lab.hpp"
#include "lab.hpp"

namespace lab08 {
namespace {

constexpr double kLog2Pi = 1.8378770664093453;

// Lower Cholesky factor of the d x d row-major matrix A; throws when A is not positive definite.
std::vector<double> cholesky(const double* A, int d) {
  std::vector<double> L(std::size_t(d * d), 0.0);
  for (int j = 0; j < d; ++j) {
    double diag = A[j * d + j];
    for (int q = 0; q < j; ++q) diag -= L[std::size_t(j * d + q)] * L[std::size_t(j * d + q)];
    if (!(diag > 0)) throw std::domain_error("log_joint: a covariance is not positive definite");
    const double ljj = std::sqrt(diag);
    L[std::size_t(j * d + j)] = ljj;
    for (int r = j + 1; r < d; ++r) {
      double v = A[r * d + j];
      for (int q = 0; q < j; ++q) v -= L[std::size_t(r * d + q)] * L[std::size_t(j * d + q)];
      L[std::size_t(r * d + j)] = v / ljj;
    }
  }
  return L;
}

}  // namespace

void log_joint(const SampleView& s, const Gmm& model, std::vector<double>& out) {
  const int k = model.k, d = model.d;
  out.assign(s.n * std::size_t(k), 0.0);
  std::vector<double> y(static_cast<std::size_t>(d));
  for (int c = 0; c < k; ++c) {
    const std::vector<double> L = cholesky(&model.covs[std::size_t(c * d * d)], d);
    double logdet = 0;
    for (int j = 0; j < d; ++j) logdet += 2 * std::log(L[std::size_t(j * d + j)]);
    const double logpi = model.weights[std::size_t(c)] > 0 ? std::log(model.weights[std::size_t(c)])
                                                           : -std::numeric_limits<double>::infinity();
    const double* mu = &model.means[std::size_t(c * d)];
    for (std::size_t i = 0; i < s.n; ++i) {
      double q = 0;
      for (int j = 0; j < d; ++j) {  // forward substitution L y = x - mu
        double v = s.row(i)[j] - mu[j];
        for (int p = 0; p < j; ++p) v -= L[std::size_t(j * d + p)] * y[std::size_t(p)];
        y[std::size_t(j)] = v / L[std::size_t(j * d + j)];
        q += y[std::size_t(j)] * y[std::size_t(j)];
      }
      out[i * std::size_t(k) + std::size_t(c)] = logpi - 0.5 * (d * kLog2Pi + logdet + q);
    }
  }
}

double e_step(const SampleView& s, const Gmm& model, std::vector<double>& resp) {
  log_joint(s, model, resp);
  const int k = model.k;
  double total = 0, W = 0;
  for (std::size_t i = 0; i < s.n; ++i) {
    double* l = &resp[i * std::size_t(k)];
    const double M = *std::max_element(l, l + k);
    double sum = 0;
    for (int c = 0; c < k; ++c) sum += std::exp(l[c] - M);
    const double logp = M + std::log(sum);
    for (int c = 0; c < k; ++c) l[c] = std::exp(l[c] - logp);
    total += s.weight(i) * logp;
    W += s.weight(i);
  }
  return total / W;
}

Gmm m_step(const SampleView& s, const std::vector<double>& resp, const Gmm& prev, double reg_covar) {
  Gmm m = prev;
  const int k = m.k, d = m.d;
  std::vector<double> N(static_cast<std::size_t>(k), 0.0);
  for (std::size_t i = 0; i < s.n; ++i)
    for (int c = 0; c < k; ++c) N[std::size_t(c)] += s.weight(i) * resp[i * std::size_t(k) + std::size_t(c)];
  double Ntot = 0;
  for (double v : N) Ntot += v;
  for (int c = 0; c < k; ++c) {
    m.weights[std::size_t(c)] = N[std::size_t(c)] / Ntot;
    if (!(N[std::size_t(c)] > 0)) continue;
    double* mu = &m.means[std::size_t(c * d)];
    std::fill(mu, mu + d, 0.0);
    for (std::size_t i = 0; i < s.n; ++i) {
      const double wr = s.weight(i) * resp[i * std::size_t(k) + std::size_t(c)];
      for (int a = 0; a < d; ++a) mu[a] += wr * s.row(i)[a];
    }
    for (int a = 0; a < d; ++a) mu[a] /= N[std::size_t(c)];
    double* S = &m.covs[std::size_t(c * d * d)];
    std::fill(S, S + d * d, 0.0);
    for (std::size_t i = 0; i < s.n; ++i) {
      const double wr = s.weight(i) * resp[i * std::size_t(k) + std::size_t(c)];
      for (int a = 0; a < d; ++a)
        for (int b = 0; b < d; ++b) S[a * d + b] += wr * (s.row(i)[a] - mu[a]) * (s.row(i)[b] - mu[b]);
    }
    for (int a = 0; a < d; ++a) {
      for (int b = 0; b < d; ++b) S[a * d + b] /= N[std::size_t(c)];
      S[a * d + a] += reg_covar;
    }
  }
  return m;
}

EmRun em_fit(const SampleView& s, Gmm init, int max_iter, double tol, double reg_covar) {
  EmRun r;
  r.model = std::move(init);
  std::vector<double> resp;
  double prev = -std::numeric_limits<double>::infinity();
  for (int it = 0; it < max_iter; ++it) {
    const double L = e_step(s, r.model, resp);
    r.loglik.push_back(L);
    r.iterations = it + 1;
    if (tol > 0 && it > 0 && L - prev < tol) {
      r.converged = true;
      break;
    }
    prev = L;
    r.model = m_step(s, resp, r.model, reg_covar);
  }
  return r;
}

}  // namespace lab08
