// Classification of the tets of an adapted mesh into K classes [thesis §5.3]: FCM, GMM+EM or
// min-cut / max-flow (α-expansion) on the tet face graph, over the per-tet features of
// classify/tet_features.hpp.
//
// Features. Each tet is one sample: its mean intensity mu_t and, with use_std, the standard
// deviation s_t of its voxels (the first two features of §5.3), weighted by its voxel count
// n_t, so a tet of n voxels counts as n identical samples and the clusters are those of the
// voxels the tets hold (tets with no voxel centre weigh 0 and only take a label).
//
//   fcm      fuzzy C-means (cluster/fcm.hpp, m = 1.5), label = the largest membership;
//   gmm      Gaussian mixture by EM (cluster/gmm_em.hpp), label = the most probable
//            component;
//   maxflow  the GMM, then a labelling of the tet graph minimising
//              E(f) = sum_t D_t(f_t) + sum_{faces (t,u)} w_tu [f_t != f_u]
//            by α-expansion (cluster/alpha_expansion.hpp) from the GMM labels, with
//              D_t(l) = v_t (-log(pi_l N(x_t | mu_l, Sigma_l)))       v_t = tet volume in voxels
//              w_tu  = lambda (A_tu / a_vox) S(t, u)                   A_tu = face area, a_vox = voxel
//                                                                       volume^(2/3)
//            The data term counts the tet as v_t voxels (its volume, so that a tet without a
//            voxel centre is decided by its neighbours but not free), the smoothness as
//            A_tu / a_vox voxel faces (as a voxel grid cut would count the same surface), and
//            S is the similarity of the two tets (§5.3): eq. 5.3's
//              S_mu = exp(-|mu_t - mu_u|^2 / (2 rho^2)),
//            or from the Manhattan distance of the feature vectors, exp(-|x_t - x_u|_1 / rho),
//            or their cosine similarity, max(0, cos(x_t, x_u)). rho <= 0 picks the noise
//            level of the voxels: the square root of the count-weighted median variance of the
//            tets of at least 8 voxels, so that S is ~1 between tets of one tissue (their means
//            differ by ~rho / sqrt(n)) and ~0 across a boundary of higher contrast.
//
// Classes are numbered 0..K-1 by increasing mean intensity (of the fitted centre or
// component). Deterministic: fixed seeds, and every kernel gives the same result for any
// thread count.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "classify/tet_features.hpp"
#include "classify/tet_graph.hpp"
#include "io/json.hpp"

namespace vseg {

enum class TetMethod { fcm, gmm, maxflow };
enum class TetSimilarity { s_mu, manhattan, cosine };
const char* tet_method_name(TetMethod m);
TetMethod parse_tet_method(const std::string& s);  // "fcm" | "gmm" | "maxflow"; throws Error
const char* tet_similarity_name(TetSimilarity s);
TetSimilarity parse_tet_similarity(const std::string& s);  // "s_mu" | "manhattan" | "cosine"

struct TetClassifyParams {
  TetMethod method = TetMethod::maxflow;
  int classes = 5;
  bool use_std = false;  // second feature: the tets' standard deviation
  double lambda = 1.0;   // max-flow: smoothness per voxel face of similar tets
  TetSimilarity similarity = TetSimilarity::s_mu;
  double rho = 0;        // max-flow similarity scale (intensity units); <= 0: the voxels' noise level
  std::uint64_t seed = 1;
  Json to_json() const;
};

struct TetClassification {
  std::vector<std::int32_t> cls;     // #T: 0..K-1 by increasing class mean
  std::vector<double> class_mean;    // K: of the first feature
  std::vector<std::int32_t> initial; // max-flow: the GMM labels it started from (empty otherwise)
  double rho = 0;                    // max-flow: the similarity scale used
  double energy_initial = 0, energy = 0;  // max-flow energies (GMM labels, final)
  int iterations = 0;                // FCM / EM iterations
  int cycles = 0, moves = 0;         // α-expansion
  double seconds_fit = 0, seconds_graph = 0, seconds_cut = 0;
  Json report() const;
};

// graph: the tet face graph (needed by max-flow only; may be null for fcm and gmm). Throws
// Error when classes < 1 or there are fewer tets with voxels than classes.
TetClassification classify_tets(const TetFeatures& features, const TetGraph* graph, const TetClassifyParams& params);

// The noise level used when rho <= 0 (see above); 0 if no tet has 8 voxels.
double tet_noise_level(const TetFeatures& features);

}  // namespace vseg
