// Lab 08, your file (labs/08-gmm-em/README.md). Not allowed: the engine's gmm_fit*,
// gmm_log_joint, gmm_avg_loglik. Eigen is available (Eigen/Dense) but not needed.
#include <cmath>
#include <stdexcept>
#include <vector>

#include "common/lab.hpp"
#include "lab.hpp"

namespace lab08 {

// Per component: Cholesky of Sigma (d x d, lower L), log det = 2 sum log L_jj, then per sample
// forward substitution L y = x - mu and |y|^2. log pi_k = -inf for a weight of 0.
void log_joint(const SampleView& s, const Gmm& model, std::vector<double>& out) {
  (void)s, (void)model, (void)out;
  throw lab::NotImplemented("log_joint");
}

// log-sum-exp per sample: M = max_j l_ij, log p = M + log sum_j exp(l_ij - M).
double e_step(const SampleView& s, const Gmm& model, std::vector<double>& resp) {
  (void)s, (void)model, (void)resp;
  throw lab::NotImplemented("e_step");
}

// Two passes per component (the mean first, then the scatter about it) are accurate enough.
Gmm m_step(const SampleView& s, const std::vector<double>& resp, const Gmm& prev, double reg_covar) {
  (void)s, (void)resp, (void)prev, (void)reg_covar;
  throw lab::NotImplemented("m_step");
}

EmRun em_fit(const SampleView& s, Gmm init, int max_iter, double tol, double reg_covar) {
  (void)s, (void)init, (void)max_iter, (void)tol, (void)reg_covar;
  throw lab::NotImplemented("em_fit");
}

}  // namespace lab08
