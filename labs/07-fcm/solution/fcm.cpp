// Lab 07, reference solution: the two optimality conditions of J_m, one plain loop each.
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

#include "common/lab.hpp"
#include "lab.hpp"

namespace lab07 {
namespace {
double sq(const double* x, const double* c, int d) {
  double s = 0;
  for (int a = 0; a < d; ++a) {
    const double t = x[a] - c[a];
    s += t * t;
  }
  return s;
}
}  // namespace

void fcm_memberships(const vseg::cluster::SampleView& s, const std::vector<double>& centers, int k, double m,
                     std::vector<double>& u) {
  if (!(m > 1)) throw std::invalid_argument("fcm_memberships: m must be > 1");
  u.assign(s.n * std::size_t(k), 0.0);
  std::vector<double> d2(static_cast<std::size_t>(k));
  const double e = -1.0 / (m - 1);
  for (std::size_t i = 0; i < s.n; ++i) {
    int zeros = 0;
    double dmin = INFINITY;
    for (int c = 0; c < k; ++c) {
      d2[std::size_t(c)] = sq(s.row(i), &centers[std::size_t(c * s.d)], s.d);
      zeros += d2[std::size_t(c)] == 0;
      dmin = std::min(dmin, d2[std::size_t(c)]);
    }
    double* ui = &u[i * std::size_t(k)];
    if (zeros) {
      for (int c = 0; c < k; ++c) ui[c] = d2[std::size_t(c)] == 0 ? 1.0 / zeros : 0.0;
      continue;
    }
    double sum = 0;
    for (int c = 0; c < k; ++c) sum += (ui[c] = std::pow(d2[std::size_t(c)] / dmin, e));
    for (int c = 0; c < k; ++c) ui[c] /= sum;
  }
}

void fcm_update_centers(const vseg::cluster::SampleView& s, const std::vector<double>& u, int k, double m,
                        std::vector<double>& centers) {
  std::vector<double> num(std::size_t(k * s.d), 0.0), den(std::size_t(k), 0.0);
  for (std::size_t i = 0; i < s.n; ++i)
    for (int c = 0; c < k; ++c) {
      const double um = s.weight(i) * std::pow(u[i * std::size_t(k) + std::size_t(c)], m);
      den[std::size_t(c)] += um;
      for (int a = 0; a < s.d; ++a) num[std::size_t(c * s.d + a)] += um * s.row(i)[a];
    }
  centers.resize(std::size_t(k * s.d));
  for (int c = 0; c < k; ++c)
    if (den[std::size_t(c)] > 0)
      for (int a = 0; a < s.d; ++a) centers[std::size_t(c * s.d + a)] = num[std::size_t(c * s.d + a)] / den[std::size_t(c)];
}

double fcm_objective(const vseg::cluster::SampleView& s, const std::vector<double>& u,
                     const std::vector<double>& centers, int k, double m) {
  double J = 0;
  for (std::size_t i = 0; i < s.n; ++i)
    for (int c = 0; c < k; ++c)
      J += s.weight(i) * std::pow(u[i * std::size_t(k) + std::size_t(c)], m) * sq(s.row(i), &centers[std::size_t(c * s.d)], s.d);
  return J;
}

FcmRun fcm_run(const vseg::cluster::SampleView& s, std::vector<double> centers, double m, double tol, int max_iter) {
  const int k = int(centers.size() / std::size_t(s.d));
  double extent = 0;
  for (int a = 0; a < s.d; ++a) {
    double lo = INFINITY, hi = -INFINITY;
    for (std::size_t i = 0; i < s.n; ++i) lo = std::min(lo, s.row(i)[a]), hi = std::max(hi, s.row(i)[a]);
    extent = std::max(extent, hi - lo);
  }
  const double limit = tol * (extent > 0 ? extent : 1.0);
  FcmRun r;
  std::vector<double> u, next = centers;
  for (int it = 0; it < max_iter; ++it) {
    fcm_memberships(s, centers, k, m, u);
    r.objective.push_back(fcm_objective(s, u, centers, k, m));
    fcm_update_centers(s, u, k, m, next);
    double move = 0;
    for (std::size_t q = 0; q < centers.size(); ++q) move = std::max(move, std::fabs(next[q] - centers[q]));
    centers = next;
    r.iterations = it + 1;
    if (move <= limit) {
      r.converged = true;
      break;
    }
  }
  fcm_memberships(s, centers, k, m, r.memberships);
  r.centers = centers;
  return r;
}

}  // namespace lab07
