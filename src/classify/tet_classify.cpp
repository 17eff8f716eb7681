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
  j.set("fit_min_voxels", (unsigned long long)fit_min_voxels);
  j.set("max_fit_std", max_fit_std);
  j.set("grouped_em", grouped_em);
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
  if (!class_sigma.empty()) j.set("gmm_reseeded", gmm_reseeded);
  j.set("fit_tets", (unsigned long long)fit_tets);
  j.set("noise_level", noise_level);
  if (!class_sigma.empty()) {
    Json cs = Json::array(), cw = Json::array();
    for (double v : class_sigma) cs.push_back(v);
    for (double v : class_weight) cw.push_back(v);
    j.set("class_sigmas", cs);
    j.set("class_weights", cw);
    j.set("pooled_sigma", pooled_sigma);
  }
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

namespace {

// The voxel-level mixture refitted by EM over the fitted tets as groups of voxels (one
// feature): tet t holds n_t voxels of mean m_t and variance v_t that share one class, so
//   log p(t | k) = n_t [ log pi_k - log sigma_k - ((m_t - mu_k)^2 + v_t) / (2 sigma_k^2) ] + const,
// and the M-step pools the voxels: pi_k = W_k / W, mu_k = sum r n m / W_k,
// sigma_k^2 = sum r n ((m - mu_k)^2 + v) / W_k. EM on the tet means alone sees each tet's mean
// with the spread sigma / sqrt(n_t), different for every tet size: a large homogeneous tissue
// (air, 80% of the head phantom's voxels) is then a heavy-tailed mixture of narrow
// Gaussians and takes two components, and none is left for a small distinct one (cortical
// bone). Here air's within-tet variance makes one component of sigma ~ the noise fit it.
// Components that still coincide (means closer than half the sum of their sigmas) are merged
// and the freed one restarts at the tet the mixture explains worst (lowest log-likelihood
// per voxel), kept when the log-likelihood rises (a split-and-merge step, after Ueda et al.
// 2000). Sums over fixed blocks of tets, added in block order: the same result for any
// thread count. Returns the EM iterations; `reseeded` counts the restarts kept.
struct GroupedFit {
  std::vector<double> pi, mu, var;
  double loglik = -1e300;
};

int grouped_em(const TetFeatures& f, const std::vector<std::size_t>& fit, GroupedFit& g, double var_floor, int max_iter) {
  const int K = int(g.mu.size());
  constexpr std::size_t kBlocks = 64;
  const std::size_t n = fit.size();
  int it = 0;
  double last = -1e300;
  std::vector<double> blk(kBlocks * std::size_t(3 * K + 1));
  for (; it < max_iter; ++it) {
    std::fill(blk.begin(), blk.end(), 0.0);
    std::vector<double> lp(static_cast<std::size_t>(K)), ls(static_cast<std::size_t>(K));
    for (int k = 0; k < K; ++k) lp[std::size_t(k)] = std::log(std::max(g.pi[std::size_t(k)], 1e-300)), ls[std::size_t(k)] = 0.5 * std::log(g.var[std::size_t(k)]);
    // E-step and the M-step's sums: block b holds (W_k, S1_k, S2_k) and the log-likelihood.
#pragma omp parallel for schedule(static)
    for (std::size_t b = 0; b < kBlocks; ++b) {
      double* acc = &blk[b * std::size_t(3 * K + 1)];
      double a[64];
      for (std::size_t i = b * n / kBlocks; i < (b + 1) * n / kBlocks; ++i) {
        const std::size_t t = fit[i];
        const double nt = double(f.count[t]), m = f.mean[t], v = f.variance[t];
        double mx = -1e300;
        for (int k = 0; k < K; ++k) {
          const double d = m - g.mu[std::size_t(k)];
          a[k] = nt * (lp[std::size_t(k)] - ls[std::size_t(k)] - (d * d + v) / (2 * g.var[std::size_t(k)]));
          mx = std::max(mx, a[k]);
        }
        double z = 0;
        for (int k = 0; k < K; ++k) z += std::exp(a[k] - mx);
        acc[3 * K] += mx + std::log(z);
        for (int k = 0; k < K; ++k) {
          const double rn = std::exp(a[k] - mx) / z * nt;
          acc[3 * k] += rn, acc[3 * k + 1] += rn * m, acc[3 * k + 2] += rn * (m * m + v);
        }
      }
    }
    std::vector<double> sum(std::size_t(3 * K + 1), 0.0);
    for (std::size_t b = 0; b < kBlocks; ++b)
      for (std::size_t c = 0; c < sum.size(); ++c) sum[c] += blk[b * sum.size() + c];
    g.loglik = sum[std::size_t(3 * K)];
    double Wsum = 0;
    for (int k = 0; k < K; ++k) Wsum += sum[std::size_t(3 * k)];
    for (int k = 0; k < K; ++k) {
      const double W = sum[std::size_t(3 * k)];
      if (!(W > 0)) continue;  // an empty component keeps its parameters
      const double mu = sum[std::size_t(3 * k + 1)] / W;
      g.mu[std::size_t(k)] = mu;
      g.var[std::size_t(k)] = std::max(var_floor, sum[std::size_t(3 * k + 2)] / W - mu * mu);
      g.pi[std::size_t(k)] = W / Wsum;
    }
    if (it > 0 && std::fabs(g.loglik - last) <= 1e-10 * std::fabs(last)) break;
    last = g.loglik;
  }
  return it + 1;
}

int refit_grouped(const TetFeatures& f, const std::vector<std::size_t>& fit, std::vector<double>& weight,
                  std::vector<double>& mean, std::vector<double>& sigma, double var_floor, int& reseeded) {
  const int K = int(mean.size());
  GroupedFit g;
  g.pi = weight, g.mu = mean, g.var.resize(std::size_t(K));
  for (int k = 0; k < K; ++k) g.var[std::size_t(k)] = std::max(var_floor, sigma[std::size_t(k)] * sigma[std::size_t(k)]);
  int iterations = grouped_em(f, fit, g, var_floor, 200);
  reseeded = 0;
  for (int attempt = 0; attempt < K; ++attempt) {
    int a = -1, b = -1;
    for (int i = 0; i < K && a < 0; ++i)  // an empty component (weight below 1e-6): b, merged into nothing
      if (g.pi[std::size_t(i)] < 1e-6) a = b = i;
    for (int i = 0; i < K && a < 0; ++i)
      for (int j = i + 1; j < K && a < 0; ++j)
        if (std::fabs(g.mu[std::size_t(i)] - g.mu[std::size_t(j)]) <
            0.5 * (std::sqrt(g.var[std::size_t(i)]) + std::sqrt(g.var[std::size_t(j)])))
          a = i, b = j;
    if (a < 0) break;
    // The tet of the lowest log-likelihood per voxel under the mixture.
    std::size_t worst = fit.front();
    double worst_ll = 1e300;
    for (std::size_t t : fit) {
      double mx = -1e300, z = 0, lv[64];
      for (int k = 0; k < K; ++k) {
        const double d = f.mean[t] - g.mu[std::size_t(k)];
        lv[k] = std::log(std::max(g.pi[std::size_t(k)], 1e-300)) - 0.5 * std::log(g.var[std::size_t(k)]) -
                (d * d + f.variance[t]) / (2 * g.var[std::size_t(k)]);
        mx = std::max(mx, lv[k]);
      }
      for (int k = 0; k < K; ++k) z += std::exp(lv[k] - mx);
      const double ll = mx + std::log(z);
      if (ll < worst_ll) worst_ll = ll, worst = t;
    }
    GroupedFit next = g;
    const std::size_t A = std::size_t(a), B = std::size_t(b);
    double pooled = 0;
    for (int k = 0; k < K; ++k) pooled += g.pi[std::size_t(k)] * g.var[std::size_t(k)];
    if (A != B) {
      const double wa = g.pi[A], wb = g.pi[B], w = wa + wb;
      const double mu = (wa * g.mu[A] + wb * g.mu[B]) / w;
      next.mu[A] = mu;
      next.var[A] = (wa * (g.var[A] + (g.mu[A] - mu) * (g.mu[A] - mu)) + wb * (g.var[B] + (g.mu[B] - mu) * (g.mu[B] - mu))) / w;
      next.pi[B] = 0.5 * std::min(wa, wb);
      next.pi[A] = w - next.pi[B];
    } else {
      next.pi[B] = 1e-3;  // the others keep theirs (the M-step renormalises)
    }
    next.mu[B] = f.mean[worst];
    next.var[B] = std::max(var_floor, pooled);
    iterations += grouped_em(f, fit, next, var_floor, 200);
    if (!(next.loglik > g.loglik + 1e-9 * std::fabs(g.loglik))) break;
    g = std::move(next);
    ++reseeded;
  }
  // Back in increasing order of the means.
  std::vector<int> order(static_cast<std::size_t>(K));
  for (int k = 0; k < K; ++k) order[std::size_t(k)] = k;
  std::stable_sort(order.begin(), order.end(), [&](int x, int y) { return g.mu[std::size_t(x)] < g.mu[std::size_t(y)]; });
  for (int k = 0; k < K; ++k) {
    const std::size_t o = std::size_t(order[std::size_t(k)]);
    mean[std::size_t(k)] = g.mu[o], sigma[std::size_t(k)] = std::sqrt(g.var[o]), weight[std::size_t(k)] = std::max(g.pi[o], 1e-12);
  }
  return iterations;
}

}  // namespace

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

TetClassification classify_tets(const TetFeatures& f, const TetGraph* graph, const TetClassifyParams& p,
                                const TetTexture* extra) {
  const std::size_t T = f.num_tets();
  const int K = p.classes;
  if (K < 1) throw Error("tet classification: classes must be >= 1");
  std::size_t with_voxels = 0;
  for (std::uint32_t c : f.count) with_voxels += c > 0;
  if (with_voxels < std::size_t(K))
    throw Error("tet classification: " + std::to_string(with_voxels) + " tets hold voxels, fewer than the " +
                std::to_string(K) + " classes");
  if (extra && extra->d > 0 && extra->x.size() != T * std::size_t(extra->d))
    throw Error("tet classification: the extra features are not #T rows");
  const int d0 = p.use_std ? 2 : 1;
  const int d = d0 + (extra ? extra->d : 0);
  // The fit sees the tets of at least fit_min_voxels voxels (all tets with voxels when fewer
  // than K of them, or less than a tenth of the voxels, pass).
  TetClassification r;
  r.noise_level = tet_noise_level(f);
  // Pure tets only: a tet straddling two tissues has a mean between theirs and a standard
  // deviation of a good part of their difference; the gate is max_fit_std of the range of
  // the tet means (1st to 99th count-weighted percentile).
  double range = 0;
  {
    std::vector<std::pair<double, double>> mv;
    double tot = 0;
    for (std::size_t t = 0; t < T; ++t)
      if (f.count[t] > 0) mv.emplace_back(f.mean[t], double(f.count[t])), tot += f.count[t];
    std::sort(mv.begin(), mv.end());
    double acc = 0, q01 = mv.front().first, q99 = mv.back().first;
    bool got01 = false;
    for (const auto& [m, c] : mv) {
      acc += c;
      if (!got01 && acc >= 0.01 * tot) q01 = m, got01 = true;
      if (acc >= 0.99 * tot) {
        q99 = m;
        break;
      }
    }
    range = q99 - q01;
  }
  const double max_std = p.max_fit_std * range;
  auto pure = [&](std::size_t t, std::uint32_t min_count) {
    return f.count[t] >= min_count && std::sqrt(f.variance[t]) <= max_std;
  };
  r.mixed.resize(T);
  for (std::size_t t = 0; t < T; ++t) r.mixed[t] = std::sqrt(f.variance[t]) > max_std;
  std::size_t pass = 0;
  double pass_voxels = 0, all_voxels = 0;
  for (std::size_t t = 0; t < T; ++t) {
    all_voxels += f.count[t];
    if (pure(t, p.fit_min_voxels)) ++pass, pass_voxels += f.count[t];
  }
  const bool gate = pass >= std::size_t(K) && pass_voxels >= 0.1 * all_voxels;
  std::vector<double> x(T * std::size_t(d)), w(T);
  // Scale of the extra columns: the count-weighted standard deviation of the means over theirs.
  std::vector<double> scale(extra ? std::size_t(extra->d) : 0, 0.0);
  if (extra && extra->d > 0) {
    auto wstd = [&](auto value) {
      double n = 0, m = 0, m2 = 0;
      for (std::size_t t = 0; t < T; ++t) {
        if (f.count[t] == 0) continue;
        const double wt = f.count[t], v = value(t), dlt = v - m;
        n += wt;
        m += dlt * wt / n;
        m2 += wt * dlt * (v - m);
      }
      return n > 0 ? std::sqrt(std::max(0.0, m2 / n)) : 0.0;
    };
    const double s0 = wstd([&](std::size_t t) { return f.mean[t]; });
    for (int c = 0; c < extra->d; ++c) {
      const double sc = wstd([&](std::size_t t) { return extra->x[t * std::size_t(extra->d) + std::size_t(c)]; });
      scale[std::size_t(c)] = sc > 0 ? s0 / sc : 0.0;
    }
  }
  for (std::size_t t = 0; t < T; ++t) {
    x[t * std::size_t(d)] = f.mean[t];
    if (d0 == 2) x[t * std::size_t(d) + 1] = std::sqrt(f.variance[t]);
    for (std::size_t c = 0; c < scale.size(); ++c)
      x[t * std::size_t(d) + std::size_t(d0) + c] = scale[c] * extra->x[t * std::size_t(extra->d) + c];
    w[t] = (gate ? pure(t, p.fit_min_voxels) : f.count[t] > 0) ? double(f.count[t]) : 0.0;
    r.fit_tets += w[t] > 0;
  }
  const cluster::SampleView s{x.data(), w.data(), T, d};
  // The fitted tets alone, packed: the fits iterate over these only.
  std::vector<double> xf, wf;
  xf.reserve(r.fit_tets * std::size_t(d));
  wf.reserve(r.fit_tets);
  for (std::size_t t = 0; t < T; ++t)
    if (w[t] > 0) {
      xf.insert(xf.end(), x.begin() + std::ptrdiff_t(t * std::size_t(d)), x.begin() + std::ptrdiff_t((t + 1) * std::size_t(d)));
      wf.push_back(w[t]);
    }
  const cluster::SampleView sf{xf.data(), wf.data(), wf.size(), d};
  if (wf.size() < std::size_t(K))
    throw Error("mesh segmentation: " + std::to_string(wf.size()) + " tet(s) to fit " + std::to_string(K) +
                " classes on (--classes): the mesh is too small, or its tets hold too few voxels, for that many");
  r.cls.resize(T);
  auto t0 = std::chrono::steady_clock::now();
  if (p.method == TetMethod::fcm) {
    cluster::FcmOptions fo;
    fo.seed = p.seed;
    const cluster::FcmResult fr = cluster::fcm(sf, K, fo);
    std::vector<double> centre(static_cast<std::size_t>(K));
    for (int k = 0; k < K; ++k) centre[std::size_t(k)] = fr.centers[std::size_t(k) * std::size_t(d)];
    const std::vector<std::int32_t> rank = rank_by_mean(centre);
    // The largest membership is the nearest centre (u_ik falls with |x_i - c_k|); ties: lowest k.
#pragma omp parallel for schedule(static)
    for (std::size_t t = 0; t < T; ++t) {
      int best = 0;
      double bd = 1e300;
      for (int k = 0; k < K; ++k) {
        double d2 = 0;
        for (int c = 0; c < d; ++c) {
          const double u = x[t * std::size_t(d) + std::size_t(c)] - fr.centers[std::size_t(k) * std::size_t(d) + std::size_t(c)];
          d2 += u * u;
        }
        if (d2 < bd) bd = d2, best = k;
      }
      r.cls[t] = rank[std::size_t(best)];
    }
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
  const cluster::GmmResult gr = cluster::gmm_fit(sf, K, go);
  std::vector<double> centre(static_cast<std::size_t>(K));
  for (int k = 0; k < K; ++k) centre[std::size_t(k)] = gr.model.means[std::size_t(k) * std::size_t(d)];
  const std::vector<std::int32_t> rank = rank_by_mean(centre);
  r.iterations = gr.iterations;
  std::vector<double> lj(T * std::size_t(K));
  cluster::gmm_log_joint(s, gr.model, lj.data());
  // Voxel-level class model from the responsibilities of the fitted tets: weight W_l, mean
  // mu_l and variance sigma_l^2 of the voxels (within-tet variance plus the spread of the
  // means), in sorted class order.
  std::vector<double> W(static_cast<std::size_t>(K), 0), S1(static_cast<std::size_t>(K), 0),
      S2(static_cast<std::size_t>(K), 0);
  for (std::size_t t = 0; t < T; ++t) {
    if (w[t] <= 0) continue;
    const double* l = &lj[t * std::size_t(K)];
    const double mx = *std::max_element(l, l + K);
    double z = 0;
    for (int k = 0; k < K; ++k) z += std::exp(l[k] - mx);
    for (int k = 0; k < K; ++k) {
      const double rw = std::exp(l[k] - mx) / z * w[t];
      const std::size_t c = std::size_t(rank[std::size_t(k)]);
      W[c] += rw;
      S1[c] += rw * f.mean[t];
      S2[c] += rw * (f.variance[t] + f.mean[t] * f.mean[t]);
    }
  }
  double Wsum = 0;
  for (double v : W) Wsum += v;
  r.class_mean.assign(std::size_t(K), 0);
  r.class_sigma.assign(std::size_t(K), 0);
  r.class_weight.assign(std::size_t(K), 0);
  const double var_floor = std::max(1e-12, std::pow(1e-3 * (hi - lo), 2));
  for (std::size_t c = 0; c < std::size_t(K); ++c) {
    const double m = W[c] > 0 ? S1[c] / W[c] : centre[std::size_t(std::find(rank.begin(), rank.end(), std::int32_t(c)) - rank.begin())];
    const double v = W[c] > 0 ? std::max(var_floor, S2[c] / W[c] - m * m) : var_floor;
    r.class_mean[c] = m;
    r.class_sigma[c] = std::sqrt(v);
    r.class_weight[c] = std::max(W[c] / Wsum, 1e-12);
  }
  if (p.grouped_em && d == 1 && K <= 64) {
    std::vector<std::size_t> fit;
    for (std::size_t t = 0; t < T; ++t)
      if (w[t] > 0 && f.count[t] > 0) fit.push_back(t);
    if (!fit.empty()) r.iterations += refit_grouped(f, fit, r.class_weight, r.class_mean, r.class_sigma, var_floor, r.gmm_reseeded);
  }
  // D_t(l) = n_t [ (mu_t - mu_l)^2 / (2 sigma^2) - log pi_l ]: the likelihood of the tet's mean
  // under class l with one pooled voxel variance sigma^2 (the classes' weighted mean), n_t the
  // voxel count (the volume in voxels for a tet without voxel centre). Equal variances because
  // the mean of a tet straddling two tissues is the mixture of theirs: the rule then puts the
  // boundary between two classes at the midpoint of their means, where each tissue fills half
  // of the tet, instead of deep inside the class of smaller variance.
  double pooled = 0;
  for (std::size_t c = 0; c < std::size_t(K); ++c) pooled += r.class_weight[c] * r.class_sigma[c] * r.class_sigma[c];
  const double inv2s2 = 1.0 / (2 * std::max(pooled, var_floor));
  r.pooled_sigma = std::sqrt(std::max(pooled, var_floor));
  std::vector<double> D(T * std::size_t(K));
#pragma omp parallel for schedule(static)
  for (std::size_t t = 0; t < T; ++t) {
    const double n = f.count[t] > 0 ? double(f.count[t]) : f.volume_voxels[t];
    int best = 0;
    double best_cost = 1e300;
    for (int c = 0; c < K; ++c) {
      const double dm = f.mean[t] - r.class_mean[std::size_t(c)];
      const double cost = dm * dm * inv2s2 - std::log(r.class_weight[std::size_t(c)]);
      D[t * std::size_t(K) + std::size_t(c)] = n * cost;
      if (cost < best_cost) best_cost = cost, best = c;
    }
    r.cls[t] = best;
  }
  r.seconds_fit = seconds_since(t0);
  if (p.method == TetMethod::gmm) return r;

  // Max-flow: data and smoothness on the tet graph, labels in sorted order.
  if (!graph || graph->graph.n != T) throw Error("tet classification: max-flow needs the tet graph of the mesh");
  t0 = std::chrono::steady_clock::now();
  r.rho = p.rho > 0 ? p.rho : r.pooled_sigma;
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
