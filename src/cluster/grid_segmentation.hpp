// Grid segmentation: GMM data terms + Potts α-expansion on the 6-connected voxel grid
// (the `vseg cut` pipeline, without file I/O).
//
//   1. fit a K-component GMM to the voxel intensities (a deterministic stride subsample of
//      at most max_samples voxels), components sorted by mean so label 0 is the darkest;
//   2. data costs D_p(l) = -log(pi_l N(I_p | mu_l, sigma_l^2)) for every voxel;
//   3. Potts smoothness with w_pq = lambda * exp(-(I_p - I_q)^2 / (2 sigma^2)) / dist(p,q)
//      (graph_builders.hpp); sigma <= 0 picks the RMS of the 6-neighbour differences;
//   4. α-expansion from the maximum-probability labels.
#pragma once
#include <array>
#include <cstdint>
#include <vector>

#include "cluster/alpha_expansion.hpp"
#include "cluster/gmm_em.hpp"

namespace vseg::cluster {

struct GridSegmentationOptions {
  int classes = 3;
  double lambda = 1.0;
  double sigma = 0;  // <= 0: automatic
  std::size_t max_samples = 200000;
  GmmOptions gmm;
  AlphaExpansionOptions expansion;
};

struct GridSegmentation {
  std::vector<std::uint32_t> labels;       // #voxels, 0..K-1 by increasing class mean
  std::vector<std::uint32_t> gmm_labels;   // maximum-probability labels (the initialisation)
  Gmm model;                               // d = 1, sorted by mean
  double sigma = 0;                        // used n-link sigma
  double energy_init = 0, energy = 0;
  int cycles = 0;
};

GridSegmentation segment_grid(std::array<std::int64_t, 3> dims, std::array<double, 3> spacing, const float* I,
                              const GridSegmentationOptions& opt);

}  // namespace vseg::cluster
