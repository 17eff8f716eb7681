// Lab 07: fuzzy C-means, and what the fuzzifier m does (labs/07-fcm/README.md).
//
// Samples: vseg::cluster::SampleView (cluster/samples.hpp): n rows of d doubles, optional
// weights w_i (nullptr: all 1). k classes, centres k x d row-major, memberships n x k
// row-major (u[i * k + c]). Legend: d_ic = |x_i - c_c|^2 (squared Euclidean), m > 1.
#pragma once
#include <vector>

#include "cluster/samples.hpp"

namespace lab07 {

// Step 1: u_ic = 1 / sum_j (d_ic / d_ij)^(1/(m-1)); a sample at distance 0 from z >= 1
// centres gives 1/z to each of them and 0 to the others.
void fcm_memberships(const vseg::cluster::SampleView& s, const std::vector<double>& centers, int k, double m,
                     std::vector<double>& u);

// Step 2: c_c = sum_i w_i u_ic^m x_i / sum_i w_i u_ic^m (a class with zero total weight
// keeps its previous centre, passed in `centers`).
void fcm_update_centers(const vseg::cluster::SampleView& s, const std::vector<double>& u, int k, double m,
                        std::vector<double>& centers);

// Step 2: J_m = sum_i w_i sum_c u_ic^m d_ic.
double fcm_objective(const vseg::cluster::SampleView& s, const std::vector<double>& u,
                     const std::vector<double>& centers, int k, double m);

struct FcmRun {
  std::vector<double> centers;      // final, k x d
  std::vector<double> memberships;  // from the final centres, n x k
  std::vector<double> objective;    // J_m of (u(c_t), c_t) for every iteration t
  int iterations = 0;
  bool converged = false;
};

// Step 3: from the given centres, repeat { u = memberships(c); record J_m(u, c);
// c' = centres(u); stop when max_{c,a} |c'_ca - c_ca| <= tol * extent } at most max_iter
// times; extent = the largest range (max - min) of the data over the d coordinates.
FcmRun fcm_run(const vseg::cluster::SampleView& s, std::vector<double> centers, double m, double tol, int max_iter);

}  // namespace lab07
