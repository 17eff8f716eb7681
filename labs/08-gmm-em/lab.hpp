// Lab 08: EM for a Gaussian mixture, with log-sum-exp and regularised covariances
// (labs/08-gmm-em/README.md).
//
// Model: vseg::cluster::Gmm (cluster/gmm_em.hpp): k components in d dimensions, weights pi
// (k), means (k x d), covariances (k x d x d, row-major, symmetric positive definite).
// Samples: vseg::cluster::SampleView (n x d, optional weights w_i; nullptr: all 1).
// Legend: l_ik = log pi_k + log N(x_i | mu_k, Sigma_k), r_ik the responsibilities,
// W = sum_i w_i, L = (1/W) sum_i w_i log p(x_i) the average log-likelihood.
#pragma once
#include <vector>

#include "cluster/gmm_em.hpp"
#include "cluster/samples.hpp"

namespace lab08 {

using vseg::cluster::Gmm;
using vseg::cluster::SampleView;

// Step 1: out = l_ik (n x k). log N through the Cholesky factor Sigma = L L^T:
//   log N(x) = -1/2 ( d log 2 pi + 2 sum_j log L_jj + |L^-1 (x - mu)|^2 ).
// Throws std::domain_error when a covariance is not positive definite (Cholesky fails).
void log_joint(const SampleView& s, const Gmm& model, std::vector<double>& out);

// Step 2: the E-step: r_ik = exp(l_ik - log sum_j exp(l_ij)) (n x k), computed with the
// largest l_ij subtracted (log-sum-exp). Returns L of the model.
double e_step(const SampleView& s, const Gmm& model, std::vector<double>& resp);

// Step 3: the M-step: N_k = sum_i w_i r_ik, pi_k = N_k / sum N, mu_k = sum w r x / N_k,
// Sigma_k = sum w r (x - mu_k)(x - mu_k)^T / N_k + reg_covar I. A component with N_k = 0
// keeps prev's mean and covariance, with weight 0.
Gmm m_step(const SampleView& s, const std::vector<double>& resp, const Gmm& prev, double reg_covar);

struct EmRun {
  Gmm model;
  std::vector<double> loglik;  // L before each M-step
  int iterations = 0;
  bool converged = false;
};

// Step 4: repeat { L = e_step(model); record L; stop (keeping this model) when this is not
// the first iteration, tol > 0 and L - L_previous < tol; model = m_step(...) } at most
// max_iter times (the engine's vseg::cluster::gmm_fit_from rule).
EmRun em_fit(const SampleView& s, Gmm init, int max_iter, double tol, double reg_covar);

}  // namespace lab08
