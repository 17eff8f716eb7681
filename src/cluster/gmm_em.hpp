// Gaussian mixture models fitted by EM, full covariances [thesis §5.3, ref. 28].
//
// Model: p(x) = sum_k pi_k N(x | mu_k, Sigma_k), K components in d dimensions.
// Samples: SampleView (samples.hpp), n * d row-major, optional weights w_i (a tet's voxel
// count: a sample of weight w counts as w identical samples).
//
// EM, one iteration = one pass over the samples with the current parameters:
//   E: log r_ik = l_ik - log sum_j exp(l_ij),  l_ik = log pi_k + log N(x_i | mu_k, Sigma_k)
//      (log-sum-exp with the max subtracted; log N via the Cholesky factor Sigma = L L^T:
//       log N = -1/2 (d log 2pi + 2 sum log L_jj + |L^-1 (x - mu)|^2))
//   M: N_k = sum_i w_i r_ik,  pi_k = N_k / sum N,  mu_k' = sum w r x / N_k,
//      Sigma_k' = sum w r (x - mu_k')(x - mu_k')^T / N_k + reg_covar * I
//      (accumulated about the previous mean mu_k and shifted, for accuracy).
// The pass also yields the average log-likelihood per unit weight of the current
// parameters, L = sum_i w_i log p(x_i) / sum_i w_i; EM stops when L gains less than tol.
// Without regularisation L never decreases; reg_covar (default 1e-6, as scikit-learn)
// keeps Sigma positive definite on degenerate clusters.
//
// Initialisation: k-means++ (seed) + Lloyd, then one M-step from the hard labels.
// Model selection: BIC = -2 W L + p log W with W = sum w and p = (K-1) + K d + K d(d+1)/2
// free parameters; gmm_select_bic fits K = 1..k_max and keeps the lowest BIC.
// Incremental variant (the thesis toolkit's): start with one component; repeatedly split
// the widest component (largest covariance eigenvalue lambda, eigenvector v) into two at
// mu +/- beta sqrt(lambda) v with Sigma - beta^2 lambda v v^T and half the weight each
// (beta = split coefficient, 0.5), refit by EM, and keep the split while the average
// log-likelihood gains at least add_threshold (0.001 nats per unit weight).
// INTERPRETATION: the toolkit's "add threshold" is read as this per-sample gain, which is
// invariant to rescaling the features.
//
// Parallelism: OpenMP over fixed chunks of samples, partial sums added in chunk order, so
// results are bit-identical for any thread count (samples.hpp).
#pragma once
#include <cstdint>
#include <vector>

#include "cluster/samples.hpp"

namespace vseg::cluster {

struct Gmm {
  int k = 0, d = 0;
  std::vector<double> weights;  // k, sum 1
  std::vector<double> means;    // k * d
  std::vector<double> covs;     // k * d * d, row-major, symmetric positive definite
};

struct GmmOptions {
  int max_iter = 200;
  double tol = 1e-7;         // stop when the average log-likelihood gains less (tol <= 0: run max_iter)
  double reg_covar = 1e-6;   // added to every covariance diagonal after the M-step
  std::uint64_t seed = 1;    // k-means++ seed for the initialisation
  int kmeans_iter = 20;      // Lloyd iterations of the initialisation
};

struct GmmResult {
  Gmm model;
  std::vector<double> loglik;  // average log-likelihood before each M-step (history)
  double avg_loglik = 0;       // of the returned model
  double bic = 0;              // of the returned model
  int iterations = 0;
  bool converged = false;
};

// Initial model (k-means++ / Lloyd / one M-step).
Gmm gmm_init_kmeans(const SampleView& s, int k, const GmmOptions& opt = {});
// EM from k-means initialisation / from a given model.
GmmResult gmm_fit(const SampleView& s, int k, const GmmOptions& opt = {});
GmmResult gmm_fit_from(const SampleView& s, const Gmm& init, const GmmOptions& opt = {});

// Average log-likelihood per unit weight of the model.
double gmm_avg_loglik(const SampleView& s, const Gmm& m);
// log(pi_k N(x_i | k)) for every sample and component: out is n * k.
void gmm_log_joint(const SampleView& s, const Gmm& m, double* out);
// Most probable component per sample (n).
std::vector<std::uint32_t> gmm_labels(const SampleView& s, const Gmm& m);
double gmm_bic(double avg_loglik, double total_weight, int k, int d);

struct GmmSelection {
  GmmResult best;
  std::vector<double> bic;  // bic[k-1] for k = 1..k_max
};
GmmSelection gmm_select_bic(const SampleView& s, int k_max, const GmmOptions& opt = {});

struct GmmSplitOptions {
  int k_max = 10;
  double split = 0.5;           // beta
  double add_threshold = 0.001; // minimum gain of the average log-likelihood per split
};
GmmResult gmm_fit_incremental(const SampleView& s, const GmmSplitOptions& split, const GmmOptions& opt = {});

// Throws vseg::Error when the model is malformed or a covariance is not positive definite.
void validate_gmm(const Gmm& m, const char* what);

}  // namespace vseg::cluster
