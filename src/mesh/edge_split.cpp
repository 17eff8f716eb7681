// Isotropic edge splitting: eq. 4.2-4.3 along one edge, crossings with the edge surface,
// the batch over all edges and the filter of new points; see edge_split.hpp.
#include "mesh/edge_split.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>

#include "core/error.hpp"

namespace vseg {

namespace {

void check_split(const SplitParams& p) {
  if (!(p.T > 0 && p.T < 1)) throw Error("edge split: T must be in (0, 1), got " + std::to_string(p.T));
  if (!(p.min_tail >= 0)) throw Error("edge split: min_tail must be >= 0");
  if (p.max_depth < 1 || p.max_depth > 30) throw Error("edge split: max_depth must be in 1..30");
}

void check_crossing(const CrossingParams& p) {
  if (!(p.alpha_deg >= 0 && p.alpha_deg <= 90)) throw Error("edge split: alpha must be in [0, 90] degrees");
  if (!(p.same_surface_deg >= 0 && p.same_surface_deg <= 180))
    throw Error("edge split: same_surface_deg must be in [0, 180]");
  if (!(p.min_gap_mm >= 0)) throw Error("edge split: min_gap_mm must be >= 0");
}

int thread_count(int threads) { return threads > 0 ? threads : omp_get_max_threads(); }

// Eq. 4.2: appends Q_1 .. Q_n (= b) of the sub-edge (a, b) at recursion depth `depth` and the
// control lengths of its pieces, left to right.
void subdivide(const SizingSampler& h, Vec3 a, double ha, Vec3 b, double hb, double T, int depth, int max_depth,
               std::vector<Vec3>& q, std::vector<double>& len) {
  const double l = control_length(a, b, ha, hb);
  if (l < T || depth >= max_depth) {
    q.push_back(b);
    len.push_back(l);
    return;
  }
  const Vec3 m = 0.5 * (a + b);
  const double hm = h(m);
  subdivide(h, a, ha, m, hm, T, depth + 1, max_depth, q, len);
  subdivide(h, m, hm, b, hb, T, depth + 1, max_depth, q, len);
}

// Scratch of split_edge, reused across the edges of one thread.
struct SplitScratch {
  std::vector<Vec3> q;
  std::vector<double> len;
};

// Eq. 4.2-4.3 without the parameter check (split_edge's header comment has the rule).
void split_edge_impl(const SizingSampler& h, Vec3 a, Vec3 b, const SplitParams& p, SplitScratch& s,
                     std::vector<Vec3>& out) {
  s.q.clear();
  s.len.clear();
  s.q.push_back(a);
  subdivide(h, a, h(a), b, h(b), p.T, 0, p.max_depth, s.q, s.len);
  double total = 0;
  for (double l : s.len) total += l;  // S_{n-1}, accumulated in the same order as below
  double sum = 0, k = 1;
  for (std::size_t j = 0; j < s.len.size(); ++j) {
    const double before = sum;  // S_{j-1}: control length from A to Q_j
    sum += s.len[j];            // S_j
    if (!(sum > k)) continue;   // eq. 4.3 for the threshold k
    if (j > 0) {                // Q_0 = A is never a new point
      if (total - before < p.min_tail) break;  // the rest of the edge is too short
      out.push_back(s.q[j]);
    }
    k = std::floor(sum) + 1;  // the next threshold above the sum (one point per sub-edge)
  }
}

}  // namespace

void split_edge(const SizingSampler& h, Vec3 a, Vec3 b, const SplitParams& params, std::vector<Vec3>& out) {
  check_split(params);
  SplitScratch s;
  split_edge_impl(h, a, b, params, s, out);
}

std::vector<Vec3> split_edge(const SizingSampler& h, Vec3 a, Vec3 b, const SplitParams& params) {
  std::vector<Vec3> out;
  split_edge(h, a, b, params, out);
  return out;
}

// ---- the edge surface --------------------------------------------------------------

ImageEdges::ImageEdges(const CannyResult& edges) : edges_(&edges) {
  const std::size_t n = edges.voxel.size();
  if (edges.position.size() != n || edges.normal.size() != n)
    throw Error("edge split: CannyResult arrays disagree (voxel, position, normal)");
  if (edges.edges.data.size() != edges.edges.num_voxels())
    throw Error("edge split: CannyResult edge mask does not match its grid");
  if (!std::is_sorted(edges.voxel.begin(), edges.voxel.end()))
    throw Error("edge split: CannyResult voxel list is not sorted");
  size_ = edges.edges.data.size();
  // The crease points by voxel (the walk's second lookup: crossings_impl).
  if (edges.creases.size() > 0) {
    const Grid& g = edges.edges;
    crease_bits_.assign((size_ + 63) / 64, 0);
    for (std::size_t c = 0; c < edges.creases.size(); ++c) {
      const Vec3 q = g.world_to_index(edges.creases[c]);
      const std::int64_t i = std::llround(q.x), j = std::llround(q.y), k = std::llround(q.z);
      if (i < 0 || j < 0 || k < 0 || i >= g.nx() || j >= g.ny() || k >= g.nz()) continue;
      const std::size_t v = g.index(i, j, k);
      crease_voxel_.push_back({v, std::uint32_t(c)});
      crease_bits_[v >> 6] |= std::uint64_t(1) << (v & 63);
    }
    std::sort(crease_voxel_.begin(), crease_voxel_.end());
  }
  if (n >= (std::size_t(1) << 32)) return;  // ranks in 32 bits; the search serves beyond
  if (std::adjacent_find(edges.voxel.begin(), edges.voxel.end()) != edges.voxel.end()) return;  // repeated voxels
  const std::size_t words = (size_ + 63) / 64;
  bits_.assign(words, 0);
  rank_.assign(words, 0);
  std::size_t e = 0;
  for (std::size_t w = 0; w < words; ++w) {
    rank_[w] = std::uint32_t(e);
    const std::size_t end = std::min(size_, 64 * (w + 1));
    for (; e < n && edges.voxel[e] < end; ++e) bits_[w] |= std::uint64_t(1) << (edges.voxel[e] & 63);
  }
  // Voxels of the list outside the mask are never found (edge_of_voxel checks n < size_).
}

std::int64_t ImageEdges::edge_of_voxel_search(std::size_t n) const {
  if (n >= edges_->edges.data.size() || edges_->edges.data[n] == 0) return -1;
  const auto& v = edges_->voxel;
  const auto it = std::lower_bound(v.begin(), v.end(), std::uint32_t(n));
  if (it == v.end() || *it != n) return -1;  // marked in the mask only
  return std::int64_t(it - v.begin());
}

namespace {

// The 3-D DDA: visit(voxel, t0, t1) for every voxel AB passes through, in order from A
// (a callback, so the crossing search walks without allocating).
template <class Visit>
void walk(const Grid& g, Vec3 a, Vec3 b, Visit&& visit) {
  const Vec3 qa = g.world_to_index(a), qb = g.world_to_index(b), d = qb - qa;
  // Clip t in [0, 1] to the grid box [-1/2, n - 1/2] on every axis.
  double t_lo = 0, t_hi = 1;
  for (int ax = 0; ax < 3; ++ax) {
    const double lo = -0.5, hi = double(g.dims[std::size_t(ax)]) - 0.5;
    if (d[ax] == 0) {
      if (!(qa[ax] >= lo && qa[ax] <= hi)) return;
      continue;
    }
    double t1 = (lo - qa[ax]) / d[ax], t2 = (hi - qa[ax]) / d[ax];
    if (t1 > t2) std::swap(t1, t2);
    t_lo = std::max(t_lo, t1);
    t_hi = std::min(t_hi, t2);
  }
  if (!(t_lo <= t_hi)) return;
  std::int64_t idx[3], step[3];
  for (int ax = 0; ax < 3; ++ax) {
    const double c = qa[ax] + t_lo * d[ax];
    idx[ax] = std::clamp<std::int64_t>(std::int64_t(std::floor(c + 0.5)), 0, g.dims[std::size_t(ax)] - 1);
    step[ax] = d[ax] > 0 ? 1 : (d[ax] < 0 ? -1 : 0);
  }
  // Parameter at which the segment leaves the current voxel through its face on axis ax.
  auto t_exit = [&](int ax) {
    if (step[ax] == 0) return std::numeric_limits<double>::infinity();
    return (double(idx[ax]) + 0.5 * double(step[ax]) - qa[ax]) / d[ax];
  };
  double t = t_lo;
  // Each step moves one index monotonically; the walk cannot exceed the grid's extent.
  const std::int64_t max_steps = g.dims[0] + g.dims[1] + g.dims[2] + 3;
  for (std::int64_t s = 0; s < max_steps; ++s) {
    const double tx = t_exit(0), ty = t_exit(1), tz = t_exit(2);
    int ax = 0;
    double t_next = tx;
    if (ty < t_next) { ax = 1; t_next = ty; }
    if (tz < t_next) { ax = 2; t_next = tz; }
    visit(g.index(idx[0], idx[1], idx[2]), t, std::min(std::max(t_next, t), t_hi));
    if (!(t_next < t_hi)) break;
    idx[ax] += step[ax];
    if (idx[ax] < 0 || idx[ax] >= g.dims[std::size_t(ax)]) break;
    t = std::max(t, t_next);
  }
}

}  // namespace

std::vector<WalkVoxel> walk_voxels(const Grid& g, Vec3 a, Vec3 b) {
  std::vector<WalkVoxel> out;
  walk(g, a, b, [&](std::size_t voxel, double t0, double t1) { out.push_back({voxel, t0, t1}); });
  return out;
}

namespace {

// Crossing search without the parameter check; appends to `out` in order from A.
void crossings_impl(const ImageEdges& edges, Vec3 a, Vec3 b, const CrossingParams& p, std::vector<Vec3>& out) {
  const Vec3 ab = b - a;
  const double L = norm(ab);
  if (!(L > 0)) return;
  const Vec3 u = ab / L;
  const double deg = std::numbers::pi / 180;
  const double sin_alpha = std::sin(p.alpha_deg * deg), cos_same = std::cos(p.same_surface_deg * deg);
  const Grid& g = edges.grid();
  const double widen = 0.5 * std::min({g.spacing.x, g.spacing.y, g.spacing.z}) / L;  // in t units

  bool have_prev = false;
  double t_prev = 0;
  Vec3 x_prev{};
  // One run: its representative edge, the distance of its position to the line, the part
  // [t_in, t_out] of AB inside the run's voxels and the normal of its last voxel.
  struct Run {
    std::int64_t rep = -1;
    double dist = 0, t_in = 0, t_out = 0;
    Vec3 last_normal{};
  } run;
  // A crossing x at parameter t of AB is kept when it is min_gap from A, B and the previous
  // crossing, and beyond it.
  auto accept = [&](Vec3 x, double t) {
    if (t * L < p.min_gap_mm || (1 - t) * L < p.min_gap_mm) return;
    if (have_prev && (t <= t_prev || norm(x - x_prev) < p.min_gap_mm)) return;
    out.push_back(x);
    have_prev = true;
    t_prev = t;
    x_prev = x;
  };
  auto close_run = [&] {
    if (run.rep < 0) return;
    const std::size_t e = std::size_t(run.rep);
    run.rep = -1;
    const Vec3 pe = edges.position(e), n = edges.normal(e);
    if (std::abs(dot(u, n)) < sin_alpha || !(norm2(n) > 0)) return;  // angle to the tangent plane < alpha
    const double lo = std::max(run.t_in - widen, 0.0), hi = std::min(run.t_out + widen, 1.0);
    double t = dot(n, pe - a) / dot(n, ab);  // AB meets the plane through pe, normal n
    if (!(t >= lo && t <= hi))                // outside the run's reach: project pe instead
      t = std::clamp(dot(pe - a, ab) / (L * L), std::max(run.t_in, 0.0), std::min(run.t_out, 1.0));
    accept(a + t * ab, t);
  };
  walk(g, a, b, [&](std::size_t voxel, double t0, double t1) {
    // A crease point's voxel (volume/creases.hpp): the crossing is the crease point itself,
    // on the crease line, whichever way AB passes it (near a crease the edge voxels leave a
    // gap, and AB could go from one side of the surface to the other unsplit).
    if (const std::int64_t c = edges.crease_of_voxel(voxel); c >= 0) {
      close_run();
      const Vec3 x = edges.crease(std::size_t(c));
      accept(x, std::clamp(dot(x - a, ab) / (L * L), 0.0, 1.0));
      return;
    }
    const std::int64_t e = edges.edge_of_voxel(voxel);
    if (e < 0) {
      close_run();
      return;
    }
    const Vec3 n = edges.normal(std::size_t(e));
    if (run.rep >= 0 && dot(n, run.last_normal) < cos_same) close_run();  // another surface
    const double dist = norm(cross(edges.position(std::size_t(e)) - a, u));
    if (run.rep < 0) {
      run.rep = e;
      run.dist = dist;
      run.t_in = t0;
    } else if (dist < run.dist) {
      run.rep = e;
      run.dist = dist;
    }
    run.t_out = t1;
    run.last_normal = n;
  });
  close_run();
}

// Step 1 for one edge without the parameter checks; appends to the SplitPoints.
void split_mesh_edge_impl(const SizingSampler& h, const ImageEdges* edges, Vec3 a, Vec3 b,
                          const EdgeSplitParams& p, std::uint32_t edge_id, SplitScratch& s,
                          std::vector<Vec3>& crossings, std::vector<Vec3>& pieces, SplitPoints& out) {
  crossings.clear();
  if (edges) crossings_impl(*edges, a, b, p.crossing, crossings);
  Vec3 from = a;
  auto emit = [&](Vec3 x, std::uint8_t is_crossing) {
    out.points.push_back(x);
    out.crossing.push_back(is_crossing);
    out.edge.push_back(edge_id);
  };
  for (std::size_t c = 0; c <= crossings.size(); ++c) {
    const Vec3 to = c < crossings.size() ? crossings[c] : b;
    pieces.clear();
    split_edge_impl(h, from, to, p.split, s, pieces);
    for (Vec3 x : pieces) emit(x, 0);
    if (c < crossings.size()) emit(to, 1);
    from = to;
  }
}

void append(SplitPoints& dst, const SplitPoints& src) {
  for (std::size_t i = 0; i < src.points.size(); ++i) dst.points.push_back(src.points[i]);
  dst.crossing.insert(dst.crossing.end(), src.crossing.begin(), src.crossing.end());
  dst.edge.insert(dst.edge.end(), src.edge.begin(), src.edge.end());
}

}  // namespace

std::vector<Vec3> edge_crossings(const ImageEdges& edges, Vec3 a, Vec3 b, const CrossingParams& params) {
  check_crossing(params);
  std::vector<Vec3> out;
  crossings_impl(edges, a, b, params, out);
  return out;
}

SplitPoints split_mesh_edge(const SizingSampler& h, const ImageEdges* edges, Vec3 a, Vec3 b,
                            const EdgeSplitParams& params) {
  check_split(params.split);
  check_crossing(params.crossing);
  SplitPoints out;
  SplitScratch s;
  std::vector<Vec3> crossings, pieces;
  split_mesh_edge_impl(h, edges, a, b, params, 0, s, crossings, pieces, out);
  return out;
}

SplitPoints split_mesh_edges(const double* xyz, const std::vector<std::pair<VertexId, VertexId>>& edge_list,
                             const SizingSampler& h, const ImageEdges* edges, const EdgeSplitParams& params,
                             int threads) {
  check_split(params.split);
  check_crossing(params.crossing);
  if (edge_list.size() > std::numeric_limits<std::uint32_t>::max())
    throw Error("edge split: more than 2^32 - 1 edges");
  // Fixed chunks of edges, each with its own output, concatenated in chunk order: the
  // result is the sequential one for any thread count and schedule.
  constexpr std::size_t kChunk = 512;
  const std::size_t m = edge_list.size(), chunks = (m + kChunk - 1) / kChunk;
  std::vector<SplitPoints> part(chunks);
  auto vertex = [&](VertexId v) { return Vec3{xyz[3 * std::size_t(v)], xyz[3 * std::size_t(v) + 1], xyz[3 * std::size_t(v) + 2]}; };
#pragma omp parallel num_threads(thread_count(threads))
  {
    SplitScratch s;
    std::vector<Vec3> crossings, pieces;
#pragma omp for schedule(dynamic, 1)
    for (std::size_t c = 0; c < chunks; ++c)
      for (std::size_t i = c * kChunk; i < std::min(m, (c + 1) * kChunk); ++i)
        split_mesh_edge_impl(h, edges, vertex(edge_list[i].first), vertex(edge_list[i].second), params,
                             std::uint32_t(i), s, crossings, pieces, part[c]);
  }
  SplitPoints out;
  std::size_t total = 0;
  for (const SplitPoints& p : part) total += p.points.size();
  out.points.reserve(total);
  out.crossing.reserve(total);
  out.edge.reserve(total);
  for (const SplitPoints& p : part) append(out, p);
  return out;
}

// ---- step 2: the filter ----------------------------------------------------------------

std::vector<std::uint32_t> filter_new_points(const Points& candidates, const KdTree& existing,
                                             const SizingSampler& h, const FilterParams& params, int threads) {
  if (!(params.min_control >= 0)) throw Error("edge split: filter min_control must be >= 0");
  if (!(params.L_min >= 0)) throw Error("edge split: filter L_min must be >= 0");
  const std::size_t n = candidates.size();
  if (n > std::numeric_limits<std::uint32_t>::max() - 1) throw Error("edge split: too many candidate points");
  std::vector<double> hc(n);
  std::vector<std::uint8_t> rejected(n, 0);
  const double c = params.min_control, inv_hmax = 1.0 / h.max_h();
  // Every q with l_H(pq) < c or ||pq|| < L_min lies within this radius of p (header); the
  // factor covers the rounding of the bound.
  auto reach = [&](double hp) { return std::max(params.L_min, 2 * c / (1.0 / hp + inv_hmax)) * (1 + 1e-9); };
  auto too_close = [&](Vec3 p, double hp, Vec3 q, double hq) {
    const double d = norm(q - p);
    return d < params.L_min || control_length(p, q, hp, hq) < c;
  };
#pragma omp parallel num_threads(thread_count(threads))
  {
    std::vector<Neighbor> near;
#pragma omp for schedule(static)
    for (std::size_t i = 0; i < n; ++i) hc[i] = h(candidates[i]);
#pragma omp for schedule(dynamic, 256)
    for (std::size_t i = 0; i < n; ++i) {
      if (existing.empty()) continue;
      const Vec3 p = candidates[i];
      existing.radius(p, reach(hc[i]), near);
      for (const Neighbor& nb : near) {
        const Vec3 q = existing.point(nb.id);
        if (too_close(p, hc[i], q, h(q))) {
          rejected[i] = 1;
          break;
        }
      }
    }
  }
  // Greedy pass in candidate order; a candidate is tested against the kept ones only
  // (kept[j] is set for j < i at most).
  std::vector<std::uint32_t> kept_ids;
  if (n == 0) return kept_ids;
  const KdTree tree(candidates);
  std::vector<std::uint8_t> kept(n, 0);
  std::vector<Neighbor> near;
  for (std::size_t i = 0; i < n; ++i) {
    if (rejected[i]) continue;
    const Vec3 p = candidates[i];
    tree.radius(p, reach(hc[i]), near);
    bool ok = true;
    for (const Neighbor& nb : near)
      if (kept[nb.id] && too_close(p, hc[i], candidates[nb.id], hc[nb.id])) {
        ok = false;
        break;
      }
    if (ok) {
      kept[i] = 1;
      kept_ids.push_back(std::uint32_t(i));
    }
  }
  return kept_ids;
}

}  // namespace vseg
