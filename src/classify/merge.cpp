// Agglomerative merging (eq. 5.2, 5.3); see merge.hpp.
#include "classify/merge.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>
#include <queue>

#include "core/error.hpp"

namespace vseg {

Moments pool(const Moments& a, const Moments& b) {
  Moments r;
  r.n = a.n + b.n;
  if (r.n <= 0) return r;
  const double d = b.mean - a.mean;
  r.mean = a.mean + d * (b.n / r.n);
  r.m2 = a.m2 + b.m2 + d * d * (a.n * b.n / r.n);
  return r;
}

double merge_criterion(const Moments& a, const Moments& b, double rho) {
  const double d = a.mean - b.mean;
  const double s_mu = std::exp(-d * d / (2 * rho * rho));
  return (a.n + b.n) / (a.n * b.n) * s_mu;
}

double s_sigma(const Moments& a, const Moments& b) {
  const double vi = a.variance(), vj = b.variance(), vij = pool(a, b).variance();
  if (vij <= 0) return 1;  // both constant and equal
  return vi * vj / (vij * vij);
}

Json MergeParams::to_json() const {
  Json j = Json::object();
  j.set("rho", rho);
  j.set("min_s_mu", min_s_mu);
  j.set("min_s_sigma", min_s_sigma);
  j.set("stop_ratio", stop_ratio);
  j.set("regions", (unsigned long long)regions);
  j.set("min_region_voxels", (unsigned long long)min_region_voxels);
  return j;
}

Json MergeResult::report() const {
  Json j = Json::object();
  j.set("initial_regions", (unsigned long long)initial_regions);
  j.set("unclassified_regions", (unsigned long long)unclassified);
  j.set("merges_unclassified", (unsigned long long)merges_unclassified);
  j.set("merges_classified", (unsigned long long)merges_classified);
  j.set("merges_ungated", (unsigned long long)merges_ungated);
  j.set("regions", (unsigned long long)num_regions());
  j.set("stop", stop);
  Json rs = Json::array();
  for (std::size_t r = 0; r < num_regions(); ++r) {
    Json o = Json::object();
    o.set("mean", mean[r]);
    o.set("std", std::sqrt(variance[r]));
    o.set("voxels", voxels[r]);
    o.set("class", majority_class[r]);
    rs.push_back(o);
  }
  j.set("region_stats", rs);
  Json c = Json::array();
  for (double v : merge_c) c.push_back(v);
  j.set("merge_c", c);
  j.set("seconds", seconds);
  return j;
}

namespace {

struct UnionFind {
  std::vector<std::uint32_t> parent;
  explicit UnionFind(std::size_t n) : parent(n) { std::iota(parent.begin(), parent.end(), 0u); }
  std::uint32_t find(std::uint32_t x) {
    while (parent[x] != x) {
      parent[x] = parent[parent[x]];
      x = parent[x];
    }
    return x;
  }
};

// A region's neighbour list after merges: ids mapped to their regions, sorted, unique, without
// the region itself.
void clean_neighbours(std::vector<std::uint32_t>& v, std::uint32_t self, UnionFind& uf) {
  for (std::uint32_t& x : v) x = uf.find(x);
  std::sort(v.begin(), v.end());
  v.erase(std::unique(v.begin(), v.end()), v.end());
  v.erase(std::remove(v.begin(), v.end(), self), v.end());
}

struct Entry {
  double c;
  std::uint32_t a, b;        // a: the region that joins (step 1) / the smaller id (step 2)
  std::uint32_t sa, sb;      // stamps when queued
  bool operator<(const Entry& o) const {  // max-heap on c; ties: smaller ids first
    if (c != o.c) return c < o.c;
    if (a != o.a) return a > o.a;
    return b > o.b;
  }
};

}  // namespace

MergeResult merge_regions(const TetFeatures& f, const cluster::PairedGraph& g, const std::vector<std::int32_t>& cls,
                          const MergeParams& p, const std::vector<std::uint8_t>* mixed, const TetValues* values) {
  const auto t0 = std::chrono::steady_clock::now();
  const std::size_t T = f.num_tets();
  if (cls.size() != T || g.n != T) throw Error("merge: classes, features and graph disagree on the number of tets");
  for (std::int32_t c : cls)
    if (c < 0) throw Error("merge: negative class");
  if (!(p.rho > 0)) throw Error("merge: rho must be > 0");
  if (mixed && mixed->size() != T) throw Error("merge: the mixed flags disagree on the number of tets");
  if (values && (values->begin.size() != T + 1 || values->begin[T] != values->value.size()))
    throw Error("merge: the voxel values disagree on the number of tets");
  // Unclassified tets: small, or (when given) mixed.
  std::vector<std::uint8_t> single(f.small.begin(), f.small.end());
  if (mixed)
    for (std::size_t t = 0; t < T; ++t) single[t] |= (*mixed)[t];
  // Components of same-class, non-small tets.
  UnionFind comp(T);
  for (std::size_t e = 0; e < g.num_edges(); ++e) {
    const std::uint32_t a = g.edge_u(e), b = g.edge_v(e);
    if (single[a] || single[b] || cls[a] != cls[b]) continue;
    const std::uint32_t ra = comp.find(a), rb = comp.find(b);
    if (ra != rb) comp.parent[std::max(ra, rb)] = std::min(ra, rb);
  }
  std::vector<std::uint32_t> rid(T);
  std::vector<std::uint32_t> root_id(T, ~0u);
  std::uint32_t R = 0;
  for (std::size_t t = 0; t < T; ++t) {
    const std::uint32_t r = comp.find(std::uint32_t(t));
    if (root_id[r] == ~0u) root_id[r] = R++;
    rid[t] = root_id[r];
  }
  std::vector<Moments> mom(R);
  std::vector<std::uint8_t> classified(R, 1);
  for (std::size_t t = 0; t < T; ++t) {
    Moments m;
    m.n = f.count[t] > 0 ? double(f.count[t]) : std::max(f.volume_voxels[t], 1e-9);
    m.mean = f.mean[t];
    m.m2 = f.count[t] > 0 ? f.variance[t] * double(f.count[t]) : 0;
    mom[rid[t]] = pool(mom[rid[t]], m);
    if (single[t]) classified[rid[t]] = 0;
  }
  MergeResult res;
  res.initial_regions = R;
  for (std::uint32_t r = 0; r < R; ++r) {
    if (mom[r].n < double(p.min_region_voxels)) classified[r] = 0;
    res.unclassified += !classified[r];
  }
  // Region adjacency lists (deduplicated).
  std::vector<std::vector<std::uint32_t>> nbr(R);
  for (std::size_t e = 0; e < g.num_edges(); ++e) {
    const std::uint32_t a = rid[g.edge_u(e)], b = rid[g.edge_v(e)];
    if (a == b) continue;
    nbr[a].push_back(b);
    nbr[b].push_back(a);
  }
  for (auto& v : nbr) {
    std::sort(v.begin(), v.end());
    v.erase(std::unique(v.begin(), v.end()), v.end());
  }
  UnionFind uf(R);
  std::vector<std::uint32_t> stamp(R, 0);
  std::size_t alive = R;
  // Merges region b into region a (a survives): statistics, adjacency, stamps.
  auto join = [&](std::uint32_t a, std::uint32_t b) {
    mom[a] = pool(mom[a], mom[b]);
    uf.parent[b] = a;
    ++stamp[a];
    std::vector<std::uint32_t>& na = nbr[a];
    na.insert(na.end(), nbr[b].begin(), nbr[b].end());
    std::vector<std::uint32_t>().swap(nbr[b]);
    clean_neighbours(na, a, uf);
    --alive;
  };

  // Step 1: unclassified regions join classified neighbours, the closest mean first (the
  // header). Not by C: its size factor (N_i + N_j) / (N_i N_j) sends a tet to its smallest
  // neighbour, and with rho large against the intensity differences (the toolkit's 500 on an
  // image of 0..1) S_mu is 1 for every pair and the size decides alone: on the clean box of
  // bench_mesher every straddling tet joined the box, F 0.82 against 0.99 by the closest mean.
  std::vector<double> core_mean(R);
  for (std::uint32_t r = 0; r < R; ++r) core_mean[r] = mom[r].mean;
  // A region that is one tet with voxel values: its tet.
  std::vector<std::uint32_t> tet_of(R, ~0u);
  if (values) {
    std::vector<std::uint32_t> n(R, 0);
    for (std::size_t t = 0; t < T; ++t) ++n[rid[t]];
    for (std::size_t t = 0; t < T; ++t)
      if (n[rid[t]] == 1 && values->begin[t + 1] > values->begin[t]) tet_of[rid[t]] = std::uint32_t(t);
  }
  const auto closeness = [&](std::uint32_t a, std::uint32_t b) {
    const std::uint32_t t = tet_of[a];
    if (t == ~0u) return -std::fabs(mom[a].mean - core_mean[b]);
    double s = 0;
    for (std::uint64_t i = values->begin[t]; i < values->begin[t + 1]; ++i) s += std::fabs(double(values->value[i]) - core_mean[b]);
    return -s / double(values->begin[t + 1] - values->begin[t]);
  };
  std::priority_queue<Entry> q;
  for (std::uint32_t u = 0; u < R; ++u) {
    if (classified[u]) continue;
    for (std::uint32_t v : nbr[u])
      if (classified[v]) q.push({closeness(u, v), u, v, stamp[u], stamp[v]});
  }
  std::vector<std::size_t> clean_size(R);
  for (std::uint32_t r = 0; r < R; ++r) clean_size[r] = nbr[r].size();
  std::vector<std::uint32_t> waiting;  // unclassified neighbours of a region that just joined
  while (!q.empty()) {
    const Entry e = q.top();
    q.pop();
    const std::uint32_t u = uf.find(e.a), v = uf.find(e.b);
    if (u == v || classified[u] || !classified[v]) continue;  // u joined some segment already
    // No re-evaluation of entries queued before a segment grew: closeness(u, v) does not change
    // in step 1 (v is judged by its mean before step 1, u is a region no other one joins), so
    // every entry still holds its value (u == e.a and v == e.b here).
    waiting.clear();
    for (std::uint32_t x : nbr[u])
      if (!classified[x]) waiting.push_back(x);
    // u joins v (v survives, stays classified).
    mom[v] = pool(mom[v], mom[u]);
    uf.parent[u] = v;
    ++stamp[v];
    std::vector<std::uint32_t>& nv = nbr[v];
    nv.insert(nv.end(), nbr[u].begin(), nbr[u].end());
    std::vector<std::uint32_t>().swap(nbr[u]);
    // Adjacency of v cleaned lazily: only when it has doubled (amortised O(1) per entry).
    if (nv.size() > 2 * clean_size[v] + 64) {
      clean_neighbours(nv, v, uf);
      clean_size[v] = nv.size();
    }
    --alive;
    ++res.merges_unclassified;
    for (std::uint32_t x : waiting) {
      const std::uint32_t rx = uf.find(x);
      if (!classified[rx]) q.push({closeness(rx, v), rx, v, stamp[rx], stamp[v]});
    }
  }
  for (std::uint32_t r = 0; r < R; ++r)
    if (uf.find(r) == r && !classified[r]) classified[r] = 1;  // no segment reachable
  for (std::uint32_t r = 0; r < R; ++r) {
    if (uf.find(r) == r) clean_neighbours(nbr[r], r, uf);
  }

  // Step 2: classified regions merge.
  auto eligible = [&](std::uint32_t a, std::uint32_t b) {
    const double d = mom[a].mean - mom[b].mean;
    return std::exp(-d * d / (2 * p.rho * p.rho)) >= p.min_s_mu && s_sigma(mom[a], mom[b]) >= p.min_s_sigma;
  };
  auto push_pair = [&](std::priority_queue<Entry>& qq, std::uint32_t a, std::uint32_t b) {
    if (a > b) std::swap(a, b);
    if (eligible(a, b)) qq.push({merge_criterion(mom[a], mom[b], p.rho), a, b, stamp[a], stamp[b]});
  };
  std::priority_queue<Entry> q2;
  for (std::uint32_t r = 0; r < R; ++r)
    if (uf.find(r) == r)
      for (std::uint32_t x : nbr[r])
        if (r < x) push_pair(q2, r, x);
  res.stop = "gates";
  double last_c = -1;
  while (true) {
    if (alive <= 1) {
      res.stop = "single region";
      break;
    }
    if (p.regions > 0 && alive <= p.regions) {
      res.stop = "count";
      break;
    }
    if (q2.empty()) break;
    const Entry e = q2.top();
    q2.pop();
    const std::uint32_t a = e.a, b = e.b;
    if (uf.find(a) != a || uf.find(b) != b || stamp[a] != e.sa || stamp[b] != e.sb) continue;  // re-queued on change
    if (p.regions == 0 && last_c > 0 && last_c / e.c > p.stop_ratio) {
      res.stop = "ratio";
      break;
    }
    const std::uint32_t keep = mom[a].n >= mom[b].n ? a : b, gone = keep == a ? b : a;
    join(keep, gone);
    ++res.merges_classified;
    res.merge_c.push_back(e.c);
    last_c = e.c;
    for (std::uint32_t x : nbr[keep]) push_pair(q2, keep, x);
  }

  // Step 3 (regions > 0 only): the gates passed no pair but more regions than requested remain.
  // The smallest region joins its adjacent region of closest mean, again until the count (the
  // header). A region with no neighbour left is skipped (it cannot be merged by adjacency).
  if (p.regions > 0 && alive > p.regions && res.stop == "gates") {
    using SizeEntry = std::pair<double, std::uint32_t>;  // (N, region): smallest first, then id
    std::priority_queue<SizeEntry, std::vector<SizeEntry>, std::greater<>> qs;
    for (std::uint32_t r = 0; r < R; ++r)
      if (uf.find(r) == r) qs.push({mom[r].n, r});
    while (alive > p.regions && !qs.empty()) {
      const auto [n, r] = qs.top();
      qs.pop();
      if (uf.find(r) != r || n != mom[r].n) continue;  // merged, or grown and queued anew
      clean_neighbours(nbr[r], r, uf);
      if (nbr[r].empty()) continue;
      std::uint32_t best = nbr[r][0];
      for (std::uint32_t x : nbr[r]) {
        const double dx = std::fabs(mom[x].mean - mom[r].mean), db = std::fabs(mom[best].mean - mom[r].mean);
        if (dx < db || (dx == db && x < best)) best = x;
      }
      const std::uint32_t keep = mom[best].n >= mom[r].n ? best : r, gone = keep == best ? r : best;
      res.merge_c.push_back(merge_criterion(mom[keep], mom[gone], p.rho));
      join(keep, gone);
      ++res.merges_classified;
      ++res.merges_ungated;
      qs.push({mom[keep].n, keep});
    }
    res.stop = alive <= p.regions ? "count" : "no adjacent pair";
  }

  // Output: regions by increasing mean.
  std::vector<std::uint32_t> roots;
  for (std::uint32_t r = 0; r < R; ++r)
    if (uf.find(r) == r) roots.push_back(r);
  std::vector<std::uint32_t> first_tet(R, ~0u);
  for (std::size_t t = 0; t < T; ++t) {
    const std::uint32_t r = uf.find(rid[t]);
    if (first_tet[r] == ~0u) first_tet[r] = std::uint32_t(t);
  }
  std::sort(roots.begin(), roots.end(), [&](std::uint32_t a, std::uint32_t b) {
    if (mom[a].mean != mom[b].mean) return mom[a].mean < mom[b].mean;
    if (mom[a].n != mom[b].n) return mom[a].n < mom[b].n;
    return first_tet[a] < first_tet[b];
  });
  std::vector<std::int32_t> out_id(R, -1);
  for (std::size_t k = 0; k < roots.size(); ++k) out_id[roots[k]] = std::int32_t(k);
  res.region.resize(T);
  int num_classes = 0;
  for (std::int32_t c : cls) num_classes = std::max(num_classes, c + 1);
  std::vector<double> class_voxels(roots.size() * std::size_t(num_classes), 0);
  for (std::size_t t = 0; t < T; ++t) {
    const std::int32_t o = out_id[uf.find(rid[t])];
    res.region[t] = o;
    class_voxels[std::size_t(o) * std::size_t(num_classes) + std::size_t(cls[t])] += std::max(double(f.count[t]), f.volume_voxels[t]);
  }
  for (std::size_t k = 0; k < roots.size(); ++k) {
    const Moments& m = mom[roots[k]];
    res.mean.push_back(m.mean);
    res.variance.push_back(m.variance());
    res.voxels.push_back(m.n);
    const double* cv = &class_voxels[k * std::size_t(num_classes)];
    res.majority_class.push_back(std::int32_t(std::max_element(cv, cv + num_classes) - cv));
  }
  res.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return res;
}

}  // namespace vseg
