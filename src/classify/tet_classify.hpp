// Classification of the tets of an adapted mesh into K classes [thesis §5.3]: FCM, GMM+EM or
// min-cut / max-flow (α-expansion) on the tet face graph, over the per-tet features of
// classify/tet_features.hpp.
//
// Features. Each tet is one sample: its mean intensity mu_t and, with use_std, the standard
// deviation s_t of its voxels (the first two features of §5.3), weighted by its voxel count
// n_t, so a tet of n voxels counts as n identical samples. The clusters are fitted to the pure
// tets only: at least fit_min_voxels voxels and a standard deviation of at most max_fit_std
// times the range of the tet means (1st to 99th count-weighted percentile). A tet straddling
// two tissues has a mean between theirs and a large spread; fitted, such tets form a class of
// their own that belongs to no tissue. (When fewer than K tets, or less than a tenth of the
// voxels, pass, every tet with a voxel is fitted.) Every tet is then labelled.
//
//   fcm      fuzzy C-means (cluster/fcm.hpp, m = 1.5), label = the largest membership;
//   gmm      Gaussian mixture by EM (cluster/gmm_em.hpp) on the fitted tets; from its
//            responsibilities a voxel-level model of each class l: weight pi_l, mean mu_l and
//            voxel variance sigma_l^2 (within-tet variance plus the spread of the tet means),
//            with one feature refitted by EM over the tets as groups of voxels sharing a class
//            (grouped_em; tet_classify.cpp: EM on tet means splits a large tissue whose tets'
//            means spread as sigma / sqrt(n_t), and misses a small one);
//            label = argmin_l D_t(l) with
//              D_t(l) = n_t [ (mu_t - mu_l)^2 / (2 sigma^2) - log pi_l ],
//            sigma^2 = sum_l pi_l sigma_l^2 pooled (n_t: the volume in voxels for a tet that
//            holds no voxel centre). One pooled variance because the mean of a tet straddling
//            two tissues is the mixture of theirs: the boundary between two classes then lies
//            at the midpoint of their means, where each fills half of the tet, and not deep in
//            the class of smaller variance;
//   maxflow  the same D, and a labelling of the tet graph minimising
//              E(f) = sum_t D_t(f_t) + sum_{faces (t,u)} w_tu [f_t != f_u]
//            by α-expansion (cluster/alpha_expansion.hpp) from the GMM labels, with
//              w_tu = lambda (A_tu / a_vox) S(t, u)    A_tu = face area, a_vox = voxel volume^(2/3)
//            The data term counts a tet as n_t voxels, the smoothness as A_tu / a_vox voxel
//            faces (as a voxel grid cut would count the same surface), and S is the similarity
//            of the two tets (§5.3): eq. 5.3's S_mu = exp(-|mu_t - mu_u|^2 / (2 rho^2)), or from
//            the Manhattan distance of the feature vectors, exp(-|x_t - x_u|_1 / rho), or their
//            cosine similarity, max(0, cos(x_t, x_u)). rho <= 0 takes the pooled sigma.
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
  int classes = 6;
  bool use_std = false;  // second feature: the tets' standard deviation
  double lambda = 1.0;   // max-flow: smoothness per voxel face of similar tets
  TetSimilarity similarity = TetSimilarity::s_mu;
  double rho = 0;        // max-flow similarity scale (intensity units); <= 0: the pooled class sigma
  std::uint32_t fit_min_voxels = 8;  // the clusters are fitted to the tets of at least this many voxels
  double max_fit_std = 0.05;         // ... whose standard deviation is at most this fraction of the range of means
  bool grouped_em = true;            // GMM, max-flow, one feature: refit the voxel-level model by the grouped EM (tet_classify.cpp)
  std::uint64_t seed = 1;
  Json to_json() const;
};

struct TetClassification {
  std::vector<std::int32_t> cls;     // #T: 0..K-1 by increasing class mean
  std::vector<std::uint8_t> mixed;   // #T: 1 where the tet's spread fails the purity gate (straddles a boundary)
  std::vector<double> class_mean;    // K: of the first feature (GMM, max-flow: of the voxels)
  std::vector<double> class_sigma, class_weight;  // GMM, max-flow: the voxel-level class model
  std::vector<std::int32_t> initial; // max-flow: the GMM labels it started from (empty otherwise)
  double rho = 0;                    // max-flow: the similarity scale used
  double energy_initial = 0, energy = 0;  // max-flow energies (GMM labels, final)
  double pooled_sigma = 0;           // GMM, max-flow: the data term's voxel standard deviation
  std::size_t fit_tets = 0;          // tets the clusters were fitted to
  double noise_level = 0;            // tet_noise_level of the features
  int iterations = 0;                // FCM / EM iterations
  int gmm_reseeded = 0;              // GMM, max-flow: components restarted off a duplicate (tet_classify.cpp)
  int cycles = 0, moves = 0;         // α-expansion
  double seconds_fit = 0, seconds_graph = 0, seconds_cut = 0;
  Json report() const;
};

// graph: the tet face graph (needed by max-flow only; may be null for fcm and gmm). extra
// (optional): more features per tet (tet_texture), appended to the feature vector of the fit,
// each column scaled to the count-weighted standard deviation of the tet means (FCM's
// distances then weigh every feature alike; the GMM is invariant to the scaling); the class
// means, the data term and the similarity stay on the intensity. Throws Error when
// classes < 1, there are fewer tets with voxels than classes, or extra has another #T.
TetClassification classify_tets(const TetFeatures& features, const TetGraph* graph, const TetClassifyParams& params,
                                const TetTexture* extra = nullptr);

// The noise level of the voxels: the square root of the count-weighted median variance of the
// tets of at least 8 voxels (0 if there is none). Reported, not used by the classification.
double tet_noise_level(const TetFeatures& features);

}  // namespace vseg
