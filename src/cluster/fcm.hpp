// Fuzzy C-means (Bezdek) over weighted samples (see samples.hpp).
//
// Minimises  J_m = sum_i w_i sum_k u_ik^m |x_i - c_k|^2,  sum_k u_ik = 1, m > 1 (fuzzifier),
// alternating the two optimality conditions
//   u_ik = 1 / sum_j (|x_i - c_k|^2 / |x_i - c_j|^2)^(1/(m-1))     (memberships)
//   c_k  = sum_i w_i u_ik^m x_i / sum_i w_i u_ik^m                 (centres)
// from k-means++ centres. A sample sitting exactly on centres shares its membership
// equally among them. Stops when the largest centre move is below tol times the data's
// extent, or after max_iter iterations. m = 1.5 by default, as in the toolkit the thesis used.
// One fused pass per iteration over the samples, chunked so that the result is identical
// for any number of OpenMP threads; fast paths for m = 2 and m = 1.5 avoid pow().
#pragma once
#include <cstdint>
#include <vector>

#include "cluster/samples.hpp"

namespace vseg::cluster {

struct FcmOptions {
  double m = 1.5;
  double tol = 1e-6;
  int max_iter = 100;
  std::uint64_t seed = 1;
  bool keep_memberships = false;  // fill FcmResult::memberships (n * k)
};

struct FcmResult {
  std::vector<double> centers;          // k * d
  std::vector<std::uint32_t> labels;    // n: argmax_k u_ik (ties: lowest k)
  std::vector<double> memberships;      // n * k when requested
  std::vector<double> objective;        // J_m before each centre update, one per iteration
  int iterations = 0;
  bool converged = false;
};

FcmResult fcm(const SampleView& s, int k, const FcmOptions& opt = {});
// From given initial centres (k * d).
FcmResult fcm_from(const SampleView& s, std::vector<double> centers, const FcmOptions& opt = {});

}  // namespace vseg::cluster
