// FCM, GMM+EM and max-flow over tets; see tet_classify.hpp.
#include "classify/tet_classify.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>

#include "cluster/alpha_expansion.hpp"
#include "cluster/fcm.hpp"
#include "cluster/gmm_em.hpp"
#include "core/error.hpp"

namespace vseg {

namespace {

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// rank[k] = position of class k when the classes are sorted by mean (ties by index).
std::vector<std::int32_t> rank_by_mean(const std::vector<double>& mean) {
  std::vector<std::int32_t> order(mean.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](std::int32_t a, std::int32_t b) { return mean[std::size_t(a)] < mean[std::size_t(b)]; });
  std::vector<std::int32_t> rank(mean.size());
  for (std::size_t r = 0; r < order.size(); ++r) rank[std::size_t(order[r])] = std::int32_t(r);
  return rank;
}

}  // namespace

const char* tet_method_name(TetMethod m) {
  switch (m) {
    case TetMethod::fcm: return "fcm";
    case TetMethod::gmm: return "gmm";
    case TetMethod::maxflow: return "maxflow";
  }
  return "?";
}

TetMethod parse_tet_method(const std::string& s) {
  if (s == "fcm") return TetMethod::fcm;
  if (s == "gmm") return TetMethod::gmm;
  if (s == "maxflow") return TetMethod::maxflow;
  throw Error("unknown classification method '" + s + "' (fcm, gmm or maxflow)");
}

const char* tet_similarity_name(TetSimilarity s) {
  switch (s) {
    case TetSimilarity::s_mu: return "s_mu";
    case TetSimilarity::manhattan: return "manhattan";
    case TetSimilarity::cosine: return "cosine";
  }
  return "?";
}

TetSimilarity parse_tet_similarity(const std::string& s) {
  if (s == "s_mu") return TetSimilarity::s_mu;
  if (s == "manhattan") return TetSimilarity::manhattan;
  if (s == "cosine") return TetSimilarity::cosine;
  throw Error("unknown similarity '" + s + "' (s_mu, manhattan or cosine)");
}

Json TetClassifyParams::to_json() const {
  Json j = Json::object();
  j.set("method", tet_method_name(method));
  j.set("classes", classes);
  j.set("use_std", use_std);
  j.set("lambda", lambda);
  j.set("similarity", tet_similarity_name(similarity));
  j.set("rho", rho);
  j.set("seed", (unsigned long long)seed);
  return j;
}

Json TetClassification::report() const {
  Json j = Json::object();
  Json m = Json::array();
  for (double v : class_mean) m.push_back(v);
  j.set("class_means", m);
  std::vector<unsigned long long> counts(class_mean.size(), 0);
  for (std::int32_t c : cls) ++counts[std::size_t(c)];
  Json c = Json::array();
  for (unsigned long long v : counts) c.push_back(v);
  j.set("tets_per_class", c);
  j.set("iterations", iterations);
  if (!initial.empty()) {
    std::size_t changed = 0;
    for (std::size_t t = 0; t < cls.size(); ++t) changed += cls[t] != initial[t];
    j.set("rho", rho);
    j.set("energy_initial", energy_initial);
    j.set("energy", energy);
    j.set("expansion_cycles", cycles);
    j.set("expansion_moves", moves);
    j.set("tets_changed_by_cut", (unsigned long long)changed);
    j.set("seconds_graph", seconds_graph);
    j.set("seconds_cut", seconds_cut);
  }
  j.set("seconds_fit", seconds_fit);
  return j;
}

double tet_noise_level(const TetFeatures& f) {
  std::vector<std::pair<double, double>> v;  // (variance, weight)
  double total = 0;
  for (std::size_t t = 0; t < f.num_tets(); ++t)
    if (f.count[t] >= 8) {
      v.emplace_back(f.variance[t], double(f.count[t]));
      total += f.count[t];
    }
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  double acc = 0;
  for (const auto& [var, w] : v) {
    acc += w;
    if (acc >= 0.5 * total) return std::sqrt(var);
  }
  return std::sqrt(v.back().first);
}

TetClassification classify_tets(const TetFeatures& f, const TetGraph* graph, const TetClassifyParams& p) {
  const std::size_t T = f.num_tets();
  const int K = p.classes;
  if (K < 1) throw Error("tet classification: classes must be >= 1");
  std::size_t with_voxels = 0;
  for (std::uint32_t c : f.count) with_voxels += c > 0;
  if (with_voxels < std::size_t(K))
    throw Error("tet classification: " + std::to_string(with_voxels) + " tets hold voxels, fewer than the " +
                std::to_string(K) + " classes");
  const int d = p.use_std ? 2 : 1;
  std::vector<double> x(T * std::size_t(d)), w(T);
  for (std::size_t t = 0; t < T; ++t) {
    x[t * std::size_t(d)] = f.mean[t];
    if (d == 2) x[t * 2 + 1] = std::sqrt(f.variance[t]);
    w[t] = double(f.count[t]);
  }
  const cluster::SampleView s{x.data(), w.data(), T, d};
  TetClassification r;
  r.cls.resize(T);
  auto t0 = std::chrono::steady_clock::now();
  if (p.method == TetMethod::fcm) {
    cluster::FcmOptions fo;
    fo.seed = p.seed;
    const cluster::FcmResult fr = cluster::fcm(s, K, fo);
    std::vector<double> centre(static_cast<std::size_t>(K));
    for (int k = 0; k < K; ++k) centre[std::size_t(k)] = fr.centers[std::size_t(k) * std::size_t(d)];
    const std::vector<std::int32_t> rank = rank_by_mean(centre);
    for (std::size_t t = 0; t < T; ++t) r.cls[t] = rank[fr.labels[t]];
    r.class_mean.resize(std::size_t(K));
    for (int k = 0; k < K; ++k) r.class_mean[std::size_t(rank[std::size_t(k)])] = centre[std::size_t(k)];
    r.iterations = fr.iterations;
    r.seconds_fit = seconds_since(t0);
    return r;
  }
  cluster::GmmOptions go;
  go.seed = p.seed;
  // Tet means of one tissue can be nearly equal (large homogeneous tets): a covariance floor
  // of (1e-3 of the data's spread)^2 keeps every component a density.
  double lo = 1e300, hi = -1e300;
  for (std::size_t t = 0; t < T; ++t) lo = std::min(lo, f.mean[t]), hi = std::max(hi, f.mean[t]);
  go.reg_covar = std::max(go.reg_covar, std::pow(1e-3 * (hi - lo), 2));
  const cluster::GmmResult gr = cluster::gmm_fit(s, K, go);
  std::vector<double> centre(static_cast<std::size_t>(K));
  for (int k = 0; k < K; ++k) centre[std::size_t(k)] = gr.model.means[std::size_t(k) * std::size_t(d)];
  const std::vector<std::int32_t> rank = rank_by_mean(centre);
  r.class_mean.resize(std::size_t(K));
  for (int k = 0; k < K; ++k) r.class_mean[std::size_t(rank[std::size_t(k)])] = centre[std::size_t(k)];
  r.iterations = gr.iterations;
  std::vector<double> lj(T * std::size_t(K));
  cluster::gmm_log_joint(s, gr.model, lj.data());
  for (std::size_t t = 0; t < T; ++t) {
    int best = 0;
    for (int k = 1; k < K; ++k)
      if (lj[t * std::size_t(K) + std::size_t(k)] > lj[t * std::size_t(K) + std::size_t(best)]) best = k;
    r.cls[t] = rank[std::size_t(best)];
  }
  r.seconds_fit = seconds_since(t0);
  if (p.method == TetMethod::gmm) return r;

  // Max-flow: data and smoothness on the tet graph, labels in sorted order.
  if (!graph || graph->graph.n != T) throw Error("tet classification: max-flow needs the tet graph of the mesh");
  t0 = std::chrono::steady_clock::now();
  std::vector<double> D(T * std::size_t(K));
#pragma omp parallel for schedule(static)
  for (std::size_t t = 0; t < T; ++t)
    for (int k = 0; k < K; ++k)
      D[t * std::size_t(K) + std::size_t(rank[std::size_t(k)])] = -f.volume_voxels[t] * lj[t * std::size_t(K) + std::size_t(k)];
  r.rho = p.rho > 0 ? p.rho : tet_noise_level(f);
  if (!(r.rho > 0)) r.rho = 1;  // a noiseless image: any positive scale
  cluster::PairedGraph g = graph->graph;  // topology copied, weights set here
  const double a_vox = std::cbrt(f.voxel_volume_mm3) * std::cbrt(f.voxel_volume_mm3);
  const double inv_rho2 = 1.0 / (2.0 * r.rho * r.rho), inv_rho = 1.0 / r.rho;
#pragma omp parallel for schedule(static)
  for (std::size_t e = 0; e < g.num_edges(); ++e) {
    const std::uint32_t a = g.edge_u(e), b = g.edge_v(e);
    double sim = 1;
    switch (p.similarity) {
      case TetSimilarity::s_mu: {
        const double dm = f.mean[a] - f.mean[b];
        sim = std::exp(-dm * dm * inv_rho2);
        break;
      }
      case TetSimilarity::manhattan: {
        double dist = 0;
        for (int c = 0; c < d; ++c) dist += std::abs(x[a * std::size_t(d) + std::size_t(c)] - x[b * std::size_t(d) + std::size_t(c)]);
        sim = std::exp(-dist * inv_rho);
        break;
      }
      case TetSimilarity::cosine: {
        double ab = 0, aa = 0, bb = 0;
        for (int c = 0; c < d; ++c) {
          const double u = x[a * std::size_t(d) + std::size_t(c)], v = x[b * std::size_t(d) + std::size_t(c)];
          ab += u * v, aa += u * u, bb += v * v;
        }
        sim = aa > 0 && bb > 0 ? std::max(0.0, ab / std::sqrt(aa * bb)) : 1.0;
        break;
      }
    }
    g.w[e] = p.lambda * (graph->area[e] / a_vox) * sim;
  }
  r.seconds_graph = seconds_since(t0);
  t0 = std::chrono::steady_clock::now();
  std::vector<std::uint32_t> init(T);
  for (std::size_t t = 0; t < T; ++t) init[t] = std::uint32_t(r.cls[t]);
  r.initial = r.cls;
  r.energy_initial = cluster::labelling_energy(g, K, D.data(), nullptr, init.data());
  const cluster::AlphaExpansionResult ae = cluster::alpha_expansion(g, K, D.data(), nullptr, std::move(init));
  for (std::size_t t = 0; t < T; ++t) r.cls[t] = std::int32_t(ae.labels[t]);
  r.energy = ae.energy;
  r.cycles = ae.cycles;
  r.moves = ae.moves;
  r.seconds_cut = seconds_since(t0);
  return r;
}

}  // namespace vseg
