// Lab 07, your file (labs/07-fcm/README.md). Not allowed: the engine's cluster/fcm.hpp.
#include <cmath>
#include <vector>

#include "common/lab.hpp"
#include "lab.hpp"

namespace lab07 {

// Per sample: the k squared distances; the zero-distance rule first; then the formula.
// Tip: u_ic = d_ic^(-1/(m-1)) / sum_j d_ij^(-1/(m-1)), scaled by the smallest d first so the
// powers cannot overflow.
void fcm_memberships(const vseg::cluster::SampleView& s, const std::vector<double>& centers, int k, double m,
                     std::vector<double>& u) {
  (void)s, (void)centers, (void)k, (void)m, (void)u;
  throw lab::NotImplemented("fcm_memberships");
}

void fcm_update_centers(const vseg::cluster::SampleView& s, const std::vector<double>& u, int k, double m,
                        std::vector<double>& centers) {
  (void)s, (void)u, (void)k, (void)m, (void)centers;
  throw lab::NotImplemented("fcm_update_centers");
}

double fcm_objective(const vseg::cluster::SampleView& s, const std::vector<double>& u,
                     const std::vector<double>& centers, int k, double m) {
  (void)s, (void)u, (void)centers, (void)k, (void)m;
  throw lab::NotImplemented("fcm_objective");
}

FcmRun fcm_run(const vseg::cluster::SampleView& s, std::vector<double> centers, double m, double tol, int max_iter) {
  (void)s, (void)centers, (void)m, (void)tol, (void)max_iter;
  throw lab::NotImplemented("fcm_run");
}

}  // namespace lab07
