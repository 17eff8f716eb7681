// k-means: k-means++ seeding and Lloyd iterations over weighted samples (see samples.hpp).
//
// Objective (weighted inertia):  J = sum_i w_i min_k |x_i - c_k|^2.
// k-means++ (Arthur & Vassilvitskii 2007): the first centre is sample i with probability
// w_i / sum w; each further centre is sample i with probability w_i D_i^2 / sum_j w_j D_j^2,
// D_i the distance to the nearest centre chosen so far. Lloyd: assign each sample to its
// nearest centre, move each centre to the weighted mean of its samples, until the
// relative decrease of J is below tol or max_iter; an emptied cluster is re-seeded at the
// sample with the largest w_i D_i^2. Deterministic for a given seed, for any thread count.
//
// FCM (issue 5) reuses kmeans_pp_seed for its initial centres.
#pragma once
#include <cstdint>
#include <vector>

#include "cluster/samples.hpp"

namespace vseg::cluster {

// k centres, k * d row-major, chosen among the samples by k-means++ with `seed`.
// Requires 1 <= k <= number of samples with positive weight.
std::vector<double> kmeans_pp_seed(const SampleView& s, int k, std::uint64_t seed);

struct KMeansOptions {
  int max_iter = 100;
  double tol = 1e-9;       // stop when (J_prev - J) <= tol * J_prev
  std::uint64_t seed = 1;  // k-means++ seed
};

struct KMeansResult {
  std::vector<double> centers;        // k * d
  std::vector<std::uint32_t> labels;  // n, nearest centre of each sample
  double inertia = 0;                 // J of the returned centres and labels
  int iterations = 0;
};

// Lloyd from k-means++ seeds.
KMeansResult kmeans(const SampleView& s, int k, const KMeansOptions& opt = {});
// Lloyd from given centres (k * d).
KMeansResult kmeans_from(const SampleView& s, std::vector<double> centers, const KMeansOptions& opt = {});

}  // namespace vseg::cluster
