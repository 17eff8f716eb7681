#include "mesh/adapt.hpp"

#include <omp.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <optional>

#include "core/error.hpp"
#include "core/memory.hpp"
#include "core/report.hpp"
#include "delaunay/quality.hpp"
#include "mesh/candidates.hpp"
#include "mesh/depth_refine.hpp"
#include "mesh/edge_split.hpp"
#include "mesh/sizing_sampler.hpp"
#include "mesh/variational.hpp"
#include "spatial/kdtree.hpp"

namespace vseg {

namespace {

// The edge points the candidates are thinned from: the crease points first (ahead of the
// faces' points, so that a crease keeps its own vertices: volume/creases.hpp), then the edge
// points. Without creases, edges.position itself (no copy).
const Points& edge_candidates(const CannyResult& edges, Points& scratch) {
  if (edges.creases.size() == 0) return edges.position;
  scratch = edges.creases;
  for (std::size_t i = 0; i < edges.position.size(); ++i) scratch.push_back(edges.position[i]);
  return scratch;
}

// A vertex exactly at a crease point stays there (volume/creases.hpp: the crease points lie on
// the crease lines; moved by the surface attraction it would slide onto one face): its target
// becomes its position.
void hold_crease_vertices(const Triangulation& tri, const KdTree& creases, VariationalTargets& targets,
                          int threads) {
  const std::int64_t n = std::int64_t(tri.num_vertices());
#pragma omp parallel for schedule(static) num_threads(threads > 0 ? threads : omp_get_max_threads())
  for (std::int64_t v = 0; v < n; ++v) {
    double* t = &targets.xyz[3 * std::size_t(v)];
    const double* x = tri.point(VertexId(v));
    if (t[0] == x[0] && t[1] == x[1] && t[2] == x[2]) continue;
    if (creases.nearest(Vec3{x[0], x[1], x[2]}).d2 == 0) t[0] = x[0], t[1] = x[1], t[2] = x[2];
  }
}

// Steps 1, 3 and 4 end the same way: candidates filtered against each other and the current
// vertices (control metric and L_min), then by the alpha_min guard, at most `room` of them
// kept, inserted. rejected: the filtered points the guard dropped. min_control: the
// control-metric bound (steps 1 and 3: p.min_metric_spacing; step 4: 0, L_min only).
std::size_t insert_filtered(Triangulation& tri, const Points& candidates, const SizingSampler& h,
                            const MeshParams& p, double min_control, std::size_t room, int threads,
                            std::size_t& rejected) {
  rejected = 0;
  if (candidates.size() == 0 || room == 0) return 0;
  std::vector<VertexId> ids;
  const KdTree existing(inserted_points(tri, ids));
  FilterParams fp;
  fp.min_control = min_control;
  fp.L_min = p.L_min;
  std::vector<std::uint32_t> keep = filter_new_points(candidates, existing, h, fp, threads);
  if (p.alpha_min > 0 && !keep.empty()) {
    const std::vector<std::uint8_t> reject = alpha_min_rejects(tri, existing, ids, candidates, keep, p.alpha_min, threads);
    std::size_t n = 0;
    for (std::size_t k = 0; k < keep.size(); ++k)
      if (!reject[k]) keep[n++] = keep[k];
    rejected = keep.size() - n;
    keep.resize(n);
  }
  if (keep.size() > room) keep.resize(room);
  Points batch;
  for (std::uint32_t i : keep) batch.push_back(candidates[i]);
  const std::size_t before = tri.num_inserted();
  tri.insert_points(batch);
  return tri.num_inserted() - before;
}

// Mean distance from the vertices nearest to some edge point to their nearest edge point;
// en: the edge points' nearest vertices, current.
double boundary_distance(const Triangulation& tri, const KdTree& edge_tree, const EdgeNearest& en, int threads) {
  if (edge_tree.empty() || !en.valid) return 0;
  std::vector<std::uint8_t> boundary(tri.num_vertices(), 0);
  for (const Neighbor& n : en.near) boundary[n.id] = 1;
  // Their nearest edge points in one parallel batch, summed in vertex order.
  Points b;
  for (VertexId v = 0; v < tri.num_vertices(); ++v)
    if (boundary[v]) {
      const double* p = tri.point(v);
      b.push_back({p[0], p[1], p[2]});
    }
  std::vector<Neighbor> to_edge(b.size());
  edge_tree.nearest_batch(b.x.data(), b.y.data(), b.z.data(), b.size(), to_edge.data(), nullptr, threads);
  double sum = 0;
  for (const Neighbor& n : to_edge) sum += std::sqrt(n.d2);
  return b.size() ? sum / double(b.size()) : 0;
}

// Targets outside the image box are pulled back onto it (in index space, so oblique grids
// too): eq. 4.4 averages circumcentres, and those of the flat tets along the box faces lie
// outside it; a vertex moved out would become a hull vertex and grow the domain.
void clamp_to_box(const Grid& g, std::vector<double>& xyz) {
  for (std::size_t i = 0; i + 2 < xyz.size(); i += 3) {
    Vec3 q = g.world_to_index({xyz[i], xyz[i + 1], xyz[i + 2]});
    bool outside = false;
    for (int a = 0; a < 3; ++a) {
      const double hi = double(g.dims[std::size_t(a)] - 1);
      if (q[a] < 0) q[a] = 0, outside = true;
      if (q[a] > hi) q[a] = hi, outside = true;
    }
    if (!outside) continue;
    const Vec3 w = g.index_to_world(q);
    xyz[i] = w.x, xyz[i + 1] = w.y, xyz[i + 2] = w.z;
  }
}

// The smallest of the six dihedral angles of (a, b, c, p), degrees.
double min_dihedral_deg(const double* a, const double* b, const double* c, const double* p) {
  auto v = [](const double* q) { return Vec3{q[0], q[1], q[2]}; };
  const std::array<double, 6> d = tet_dihedral_angles(v(a), v(b), v(c), v(p));
  return *std::min_element(d.begin(), d.end());
}

// The smallest min dihedral angle over the finite tets of tri (degrees; 0 without tets):
// tet_mesh_quality(tri.to_tet_mesh())'s minimum, the same angles (same corner order),
// without the copy and the other measures.
double min_dihedral_of(const Triangulation& tri, int threads) {
  const std::int64_t slots = std::int64_t(tri.num_slots());
  double best = std::numeric_limits<double>::infinity();
  const int nt = threads > 0 ? threads : omp_get_max_threads();
#pragma omp parallel for schedule(static) reduction(min : best) num_threads(nt)
  for (std::int64_t t = 0; t < slots; ++t) {
    if (!tri.is_live(TetId(t)) || tri.is_ghost(TetId(t))) continue;
    const VertexId* v = &tri.tet_v[4 * std::size_t(t)];
    best = std::min(best, min_dihedral_deg(tri.point(v[0]), tri.point(v[1]), tri.point(v[2]), tri.point(v[3])));
  }
  return std::isfinite(best) ? best : 0;
}

// The loop of the header for one sizing field, from `initial`; it stops at `cap` vertices
// (stop "trial_cap").
AdaptResult run_loop(Triangulation initial, const Volume<float>& h, const CannyResult& edges, const Points& corners,
                     const MeshParams& p, std::size_t cap, int threads, const KdTree* edge_tree = nullptr);

// ---- growth ---------------------------------------------------------------------------

// I(s) = sum over the voxels of max(s h_v, L_min)^-3 (times the voxel volume, which only
// scales c) from a histogram of log2 h: per bin the count and the sum of h^-3, so that a bin
// wholly above L_min / s contributes s^-3 sum h^-3 and one wholly below count L_min^-3
// exactly; the bin holding L_min / s is split by its values' share, approximately.
class DensityIntegral {
 public:
  DensityIntegral(const Volume<float>& h, double L_min) : L_(L_min) {
    double lo = std::numeric_limits<double>::infinity(), hi = 0;
    for (float v : h.data)
      if (std::isfinite(v) && v > 0) lo = std::min(lo, double(v)), hi = std::max(hi, double(v));
    if (!(hi > 0)) return;
    h_min_ = lo, h_max_ = hi;
    lo_ = std::log2(lo);
    width_ = std::max(std::log2(hi) - lo_, 1e-9) / kBins;
    count_.assign(kBins, 0);
    inv3_.assign(kBins, 0);
    for (float v : h.data) {
      if (!(std::isfinite(v) && v > 0)) continue;
      const int b = std::min(kBins - 1, std::max(0, int((std::log2(double(v)) - lo_) / width_)));
      count_[std::size_t(b)] += 1;
      inv3_[std::size_t(b)] += 1.0 / (double(v) * double(v) * double(v));
    }
  }
  bool empty() const { return count_.empty(); }
  double h_min() const { return h_min_; }
  double h_max() const { return h_max_; }
  double operator()(double s) const {
    double sum = 0;
    const double cut = std::log2(L_ / s);  // s h < L_min below it
    const double Lm3 = 1.0 / (L_ * L_ * L_), s3 = 1.0 / (s * s * s);
    for (int b = 0; b < kBins; ++b) {
      const double b0 = lo_ + b * width_, b1 = b0 + width_;
      if (b1 <= cut) sum += count_[std::size_t(b)] * Lm3;
      else if (b0 >= cut) sum += s3 * inv3_[std::size_t(b)];
      else {
        const double f = (cut - b0) / width_;  // share of the bin below the cut
        sum += f * count_[std::size_t(b)] * Lm3 + (1 - f) * s3 * inv3_[std::size_t(b)];
      }
    }
    return sum;
  }
  // The s in [s_lo, s_hi] with I(s) = target (I decreases with s), by bisection in log s.
  double solve(double target, double s_lo, double s_hi) const {
    double a = std::log(s_lo), b = std::log(s_hi);
    for (int i = 0; i < 100 && b - a > 1e-12; ++i) {
      const double m = 0.5 * (a + b);
      if ((*this)(std::exp(m)) > target) a = m;
      else b = m;
    }
    return std::exp(0.5 * (a + b));
  }

 private:
  static constexpr int kBins = 4096;
  double L_;
  double lo_ = 0, width_ = 1, h_min_ = 0, h_max_ = 0;
  std::vector<double> count_, inv3_;
};

// The next scale of a search for `target` counts by the model count ~ c I(s)^b (header): c
// from (s, n); b = 1, or the secant slope in log-log through (s, n) and prev = (scale,
// count) when prev.first > 0. Clamped to [s_lo, s_hi]; 0 when the model has no answer (no
// finite field or no count).
double model_scale(const DensityIntegral& I, double target, double s, double n, std::pair<double, double> prev,
                   double s_lo, double s_hi) {
  const double Is = I.empty() ? 0 : I(s);
  if (!(Is > 0) || !(n > 0)) return 0;
  double b = 1;
  if (prev.first > 0 && prev.first != s) {
    const double I0 = I(prev.first), n0 = prev.second;
    if (I0 > 0 && n0 > 0 && I0 != Is) b = std::clamp(std::log(n / n0) / std::log(Is / I0), 0.25, 4.0);
  }
  const double want = Is * std::pow(target / n, 1 / b);  // c I(s)^b = target
  if (I(s_lo) <= want) return s_lo;                      // beyond the finest field: the finest
  if (I(s_hi) >= want) return s_hi;
  return I.solve(want, s_lo, s_hi);
}

// The loop multiplies its initial vertex count by a factor r of about 1.1-1.6 with the
// default parameters: on bench_mesher_labels' image (28M voxels, three labels) 1.28 at 8k
// initial vertices, 1.49 at 37k, 1.56 at 44k; on the 40^3 CT head phantom about 1.1-1.15.
// Before the first trial r is only assumed to lie in [kGrowthLow, kGrowthHigh]. The upper
// end is 1.5, not 1.6: aiming a little high costs nothing (the count is judged within
// +-10%, and the sliver removal after the loop removes a few percent), while a mesh below
// N loses fidelity (bench_mesher_labels with 1.6: 64.1k vertices for N = 69.5k, F 0.9974
// instead of 0.9977).
constexpr double kGrowthLow = 1.1, kGrowthHigh = 1.5;

// The scale whose initial candidates number `aim` (header): probes of the candidates alone,
// from (s, count) known or, when count < 0, probed first; each count steers the next probe
// by model_scale (its c I(s)^b applied to candidate counts), until one is within 3% of aim
// (or kProbes probes, or the same scale again, or counts that do not fall as s grows). Returns the scale of the probe nearest the
// aim, with its candidates in `kept` (empty when that is the given point, not a probe).
double probe_scale(const DensityIntegral& I, const Volume<float>& h, const CandidateIndex& index, double L_min,
                   double aim, double s, double count, double s_lo, double s_hi, std::vector<GrowthProbe>& probes,
                   CandidatePoints& kept) {
  constexpr int kProbes = 4;
  double best_s = s, best_miss = std::numeric_limits<double>::infinity();
  std::pair<double, double> prev = {0, 0};
  kept = CandidatePoints{};
  StageTimer t("growth probes");
  for (int k = 0; k <= kProbes; ++k) {
    double n = count;
    if (k > 0 || count < 0) {
      CandidatePoints c = s == 1 ? index.thin(h, L_min) : index.thin(h, s, L_min);
      n = double(c.points.size());
      probes.push_back({s, c.points.size()});
      const double miss = std::fabs(std::log(std::max(n, 1.0) / aim));
      if (miss < best_miss) best_miss = miss, best_s = s, kept = std::move(c);
      // The counts must fall as s grows for the model to steer; they need not (the box
      // lattice changes level with s, and at small sizes its points are most of the
      // candidates): the search ends at the first pair that says otherwise.
      if (prev.first > 0 && (s - prev.first) * (n - prev.second) > 0) break;
    } else {
      best_miss = std::fabs(std::log(std::max(n, 1.0) / aim));
    }
    if (best_miss < std::log(1.03) || k == kProbes) break;
    const double next = model_scale(I, aim, s, n, prev, s_lo, s_hi);
    if (!(next > 0) || next == s) break;
    prev = {s, n};
    s = next;
  }
  return best_s;
}

InitialMesh triangulate_candidates(CandidatePoints cand, int threads);

AdaptResult grow(Triangulation* initial, const Volume<float>& h, const CannyResult& edges, const Points& corners,
                 const MeshParams& p, int threads) {
  const std::size_t target = std::size_t(p.max_vertices);
  check_mesh_budget(double(target), "max_vertices", "ask for fewer vertices");
  const double lo_count = 0.9 * double(target), hi_count = 1.1 * double(target);
  const std::size_t cap = std::max<std::size_t>(2 * target, 16);
  constexpr int kTrials = 8;
  const DensityIntegral I(h, p.L_min);
  // s_sat: h_s = L_min everywhere; s_max: s h beyond the box diagonal everywhere.
  const Grid& g = h.grid();
  const Vec3 corner = g.index_to_world({double(g.nx() - 1), double(g.ny() - 1), double(g.nz() - 1)});
  const double diagonal = std::max(norm(corner - g.index_to_world({0, 0, 0})), p.L_min);
  const double s_sat = I.empty() ? 1 : std::min(1.0, p.L_min / I.h_max());
  const double s_max = I.empty() ? 1 : std::max(1.0, diagonal / I.h_min());

  // One KdTree over the corners and edge points for every probe and trial (candidates.hpp).
  Points scratch;
  const CandidateIndex index(corners, edge_candidates(edges, scratch));
  // The loop's tree over the edge points (its distances only: boundary_distance), built
  // once for every trial; without corners and creases the index's tree holds exactly the
  // edge points.
  const bool other_points = corners.size() > 0 || edges.creases.size() > 0;
  std::optional<KdTree> own_edge_tree;
  if (other_points) own_edge_tree.emplace(edges.position);
  const KdTree& edge_tree = other_points ? *own_edge_tree : index.tree();
  std::vector<GrowthProbe> probes;
  CandidatePoints probed;  // the candidates of the probe at probed_scale
  double probed_scale = 1;
  // The first trial: s = 1 (the field as it is) when its candidates times some r of
  // [kGrowthLow, kGrowthHigh] give N, else the scale whose candidates times the nearer end
  // of that range do.
  probed = index.thin(h, p.L_min);
  probes.push_back({1, probed.points.size()});
  const double c1 = double(probed.points.size());
  double s = 1;
  if (c1 > 0) {
    const double aim = double(target) / std::clamp(double(target) / c1, kGrowthLow, kGrowthHigh);
    CandidatePoints c;
    s = probe_scale(I, h, index, p.L_min, aim, 1, c1, s_sat, s_max, probes, c);
    if (s != 1) probed = std::move(c), probed_scale = s;
  }

  AdaptResult best;
  bool have_best = false;
  double best_miss = std::numeric_limits<double>::infinity();
  std::vector<GrowthTrial> trials;
  double small = 0, large = std::numeric_limits<double>::infinity();  // bracket: too many at small, too few at large
  std::pair<double, double> last_uncapped = {0, 0};  // (scale, vertices)
  std::string stop = "growth_trials";
  for (int k = 0; k < kTrials; ++k) {
    const double t0 = wall_seconds();
    AdaptResult r;
    if (s == 1 && initial) {
      r = run_loop(std::move(*initial), h, edges, corners, p, cap, threads, &edge_tree);
      initial = nullptr;
    } else {
      // initial_mesh for the scaled field, with the shared index; the first trial's
      // candidates are its probe's.
      const Volume<float> hs = s == 1 ? Volume<float>() : scaled_sizing(h, s, p.L_min);
      const Volume<float>& hv = s == 1 ? h : hs;
      CandidatePoints cand;
      if (s == probed_scale && probed.points.size() > 0) {
        cand = std::move(probed);
        probed = CandidatePoints{};
      } else {
        StageTimer t("candidate points");
        cand = index.thin(hv, p.L_min);
      }
      r = run_loop(triangulate_candidates(std::move(cand), threads).tri, hv, edges, corners, p, cap, threads,
                   &edge_tree);
    }
    GrowthTrial t;
    t.scale = s;
    t.initial_vertices = r.initial_vertices;
    t.vertices = r.tri.num_inserted();
    t.iterations = r.iterations.size();
    t.stop = r.stop;
    t.seconds = wall_seconds() - t0;
    trials.push_back(t);
    const double n = double(t.vertices);
    const bool capped = r.stop == "trial_cap";
    const double miss = std::fabs(std::log(std::max(n, 1.0) / double(target))) + (capped ? 1e6 : 0);
    const bool inside = !capped && n >= lo_count && n <= hi_count;
    if (!have_best || miss < best_miss) {
      best = std::move(r);
      best.growth.scale = s;
      best_miss = miss;
      have_best = true;
    }
    if (inside) {
      stop = "max_vertices";
      break;
    }
    const bool too_few = n < lo_count;
    if (too_few && s <= s_sat) {
      stop = "l_min_bound";
      break;
    }
    if (!too_few && s >= s_max) {
      stop = "coarsest_field";
      break;
    }
    if (too_few) large = std::min(large, s);
    else small = std::max(small, s);
    // The model #V ~ c I(s)^b: c from this trial; b = 1, or the secant slope in log-log
    // through this trial and the previous uncapped one (the vertices near the edges, where
    // h is at L_min, do not scale). A capped trial's c is a lower bound: the bracket then
    // carries the search.
    double next = model_scale(I, double(target), s, n, capped ? std::pair<double, double>{0, 0} : last_uncapped,
                              s_sat, s_max);
    if (!capped && next > 0) last_uncapped = {s, n};
    if (!(next > 0)) next = s;
    const double lo_s = small > 0 ? small : s_sat, hi_s = std::isfinite(large) ? large : s_max;
    if (!(next >= lo_s && next <= hi_s) || next == small || next == large) {
      if (small > 0 && std::isfinite(large)) next = std::sqrt(small * large);
      else next = too_few ? std::max(s_sat, s / 2) : std::min(s_max, s * 2);
    }
    s = next;
  }
  best.growth.target = target;
  best.growth.probes = std::move(probes);
  best.growth.trials = std::move(trials);
  best.stop = stop;
  return best;
}

}  // namespace

Volume<float> scaled_sizing(const Volume<float>& h, double s, double L_min) {
  Volume<float> out(h.grid(), uninitialized);
  const float floor = float(L_min);
  const std::int64_t n = std::int64_t(h.data.size());
#pragma omp parallel for schedule(static)
  for (std::int64_t i = 0; i < n; ++i) {
    const float x = float(double(h.data[std::size_t(i)]) * s);
    out.data[std::size_t(i)] = x < floor ? floor : x;  // NaN stays NaN
  }
  return out;
}

std::vector<std::uint8_t> alpha_min_rejects(const Triangulation& tri, const KdTree& vertices,
                                            const std::vector<VertexId>& vertex_ids, const Points& candidates,
                                            const std::vector<std::uint32_t>& keep, double alpha_min_deg,
                                            int threads) {
  const int nt = threads > 0 ? threads : omp_get_max_threads();
  std::vector<std::uint8_t> reject(keep.size(), 0);
  std::vector<CavityPreview> scratch(std::size_t(std::max(nt, 1)));
  const std::int64_t n = std::int64_t(keep.size());
#pragma omp parallel for schedule(dynamic, 64) num_threads(nt)
  for (std::int64_t k = 0; k < n; ++k) {
    CavityPreview& pv = scratch[std::size_t(omp_get_thread_num())];
    const Vec3 c = candidates[keep[std::size_t(k)]];
    const double p[3] = {c.x, c.y, c.z};
    TetId hint = NO_TET;
    if (!vertices.empty()) hint = tri.vertex_tet[vertex_ids[vertices.nearest(c).id]];
    if (!tri.preview_insertion(p, pv, hint)) {
      reject[std::size_t(k)] = 1;
      continue;
    }
    for (const std::array<VertexId, 3>& f : pv.faces) {
      if (f[0] == GHOST || f[1] == GHOST || f[2] == GHOST) continue;
      if (min_dihedral_deg(tri.point(f[0]), tri.point(f[1]), tri.point(f[2]), p) < alpha_min_deg) {
        reject[std::size_t(k)] = 1;
        break;
      }
    }
  }
  return reject;
}

Json GrowthTrial::to_json() const {
  Json j = Json::object();
  j.set("scale", scale);
  j.set("initial_vertices", (unsigned long long)initial_vertices);
  j.set("vertices", (unsigned long long)vertices);
  j.set("iterations", (unsigned long long)iterations);
  j.set("stop", stop);
  j.set("seconds", seconds);
  return j;
}

Json GrowthProbe::to_json() const {
  Json j = Json::object();
  j.set("scale", scale);
  j.set("candidates", (unsigned long long)candidates);
  return j;
}

Json Growth::to_json() const {
  Json j = Json::object();
  j.set("target", (unsigned long long)target);
  j.set("scale", scale);
  Json pr = Json::array();
  for (const GrowthProbe& x : probes) pr.push_back(x.to_json());
  j.set("probes", pr);
  Json t = Json::array();
  for (const GrowthTrial& x : trials) t.push_back(x.to_json());
  j.set("trials", t);
  return j;
}

Json AdaptIteration::to_json() const {
  Json j = Json::object();
  j.set("split_candidates", (unsigned long long)split_candidates);
  j.set("split_inserted", (unsigned long long)split_inserted);
  j.set("split_rejected_alpha_min", (unsigned long long)split_rejected_alpha_min);
  j.set("moved", (unsigned long long)moved);
  j.set("refine_candidates", (unsigned long long)refine_candidates);
  j.set("refine_inserted", (unsigned long long)refine_inserted);
  j.set("refine_rejected_alpha_min", (unsigned long long)refine_rejected_alpha_min);
  j.set("depth_candidates", (unsigned long long)depth_candidates);
  j.set("depth_inserted", (unsigned long long)depth_inserted);
  j.set("depth_rejected_alpha_min", (unsigned long long)depth_rejected_alpha_min);
  j.set("max_depth_mm", max_depth_mm);
  j.set("vertices", (unsigned long long)vertices);
  j.set("tets", (unsigned long long)tets);
  j.set("boundary_distance_mm", boundary_distance_mm);
  j.set("min_dihedral_deg", min_dihedral_deg);
  j.set("seconds", seconds);
  Json parts = Json::object();
  parts.set("split", split_seconds);
  parts.set("split_insert", split_insert_seconds);
  parts.set("variational", variational_seconds);
  parts.set("refine", refine_seconds);
  parts.set("depth", depth_seconds);
  parts.set("measure", measure_seconds);
  j.set("step_seconds", parts);
  return j;
}

Json AdaptResult::report() const {
  Json j = Json::object();
  j.set("initial_vertices", (unsigned long long)initial_vertices);
  j.set("vertices", (unsigned long long)tri.num_inserted());
  j.set("tets", (unsigned long long)tri.num_tets());
  j.set("stop", stop);
  Json its = Json::array();
  for (const AdaptIteration& it : iterations) its.push_back(it.to_json());
  j.set("iterations", its);
  if (growth.target > 0) j.set("growth", growth.to_json());
  return j;
}

double sizing_vertex_estimate(const Volume<float>& h, double L_min) {
  const double voxel = h.spacing.x * h.spacing.y * h.spacing.z, floor = std::max(L_min, 1e-9);
  double sum = 0;
  for (float v : h.data) {
    if (std::isnan(v)) continue;  // no field there
    const double x = std::max(double(v), floor);
    if (std::isfinite(x)) sum += 1.0 / (x * x * x);  // +inf: no vertex asked for
  }
  return sum * voxel;
}

void check_mesh_budget(double vertices, const std::string& what, const std::string& hint) {
  const double ceiling = double(memory_ceiling());
  if (ceiling <= 0 || !(vertices * kMesherBytesPerVertex > ceiling)) return;
  char buf[160];
  std::snprintf(buf, sizeof buf, "about %.3g vertices", vertices);
  throw Error(what + ": " + buf + " (" + format_bytes(std::uint64_t(std::min(vertices * kMesherBytesPerVertex, 1e18))) +
              " for the mesher) exceed the memory ceiling of " + format_bytes(std::uint64_t(ceiling)) +
              " (--max-memory); " + hint);
}

InitialMesh initial_mesh(const Volume<float>& h, const CannyResult& edges, const Points& corners, double L_min,
                         int threads) {
  check_mesh_budget(sizing_vertex_estimate(h, L_min), "sizing field", "raise L_min or T_avg");
  CandidatePoints cand;
  {
    StageTimer t("candidate points");
    Points scratch;
    cand = candidate_points(h, corners, edge_candidates(edges, scratch), L_min);
  }
  return triangulate_candidates(std::move(cand), threads);
}

namespace {

InitialMesh triangulate_candidates(CandidatePoints cand, int threads) {
  InitialMesh m;
  m.from_corners = cand.from_corners;
  m.from_edges = cand.from_edges;
  m.from_box = cand.from_box;
  StageTimer t("initial delaunay");
  m.tri.set_threads(threads, true);
  m.tri.insert_points(cand.points);
  return m;
}

}  // namespace

AdaptResult adapt_mesh(const Volume<float>& h, const CannyResult& edges, const Points& corners,
                       const MeshParams& p, int threads) {
  p.validate();
  if (p.max_vertices > 0) return grow(nullptr, h, edges, corners, p, threads);
  return run_loop(initial_mesh(h, edges, corners, p.L_min, threads).tri, h, edges, corners, p, ~std::size_t(0),
                  threads);
}

AdaptResult adapt_mesh(Triangulation initial, const Volume<float>& h, const CannyResult& edges, const Points& corners,
                       const MeshParams& p, int threads) {
  p.validate();
  if (p.max_vertices > 0) return grow(&initial, h, edges, corners, p, threads);
  return run_loop(std::move(initial), h, edges, corners, p, ~std::size_t(0), threads);
}

namespace {

AdaptResult run_loop(Triangulation initial, const Volume<float>& h, const CannyResult& edges, const Points& corners,
                     const MeshParams& p, std::size_t limit, int threads, const KdTree* shared_edge_tree) {
  AdaptResult r;
  r.tri = std::move(initial);
  r.tri.set_threads(threads, true);
  r.initial_vertices = r.tri.num_inserted();
  const SizingSampler sampler(h, std::min(p.L_min, 1e-3));
  const ImageEdges image_edges(edges);
  std::optional<KdTree> own_edge_tree;
  if (!shared_edge_tree) own_edge_tree.emplace(edges.position);
  const KdTree& edge_tree = shared_edge_tree ? *shared_edge_tree : *own_edge_tree;
  EdgeSplitParams sp;
  sp.split.T = p.T;
  sp.split.min_tail = p.min_metric_spacing;
  sp.crossing.alpha_deg = p.alpha;
  sp.crossing.min_gap_mm = p.L_min;
  AttractionParams ap;
  ap.corner_weight = p.corner_weight;
  if (p.attraction_slab > 0) {
    const Vec3 sp3 = h.grid().spacing;
    ap.surface.slab_mm = p.attraction_slab * std::min({sp3.x, sp3.y, sp3.z});
    ap.surface.normals = &edges.normal;
    ap.surface.edge_tree = &edge_tree;
  }

  std::optional<KdTree> crease_tree;
  if (edges.creases.size() > 0) crease_tree.emplace(edges.creases);
  const Vec3 hs = h.grid().spacing;
  const double depth_mm = p.depth_tolerance * std::min({hs.x, hs.y, hs.z});
  EdgeNearest nearest;
  r.stop = "iterations";
  Progress bar("adaptation", std::uint64_t(p.iterations));
  for (int iteration = 0; iteration < p.iterations; ++iteration) {
    const double t0 = wall_seconds();
    AdaptIteration it;
    const std::size_t n0 = r.tri.num_inserted();
    // 1. isotropic edge splitting (§5.2, eq. 4.1-4.3)
    const SplitPoints split = split_mesh_edges(r.tri.xyz.data(), r.tri.edges(), sampler, &image_edges, sp, threads);
    const double t1 = wall_seconds();
    it.split_seconds = t1 - t0;
    it.split_candidates = split.points.size();
    it.split_inserted = insert_filtered(r.tri, split.points, sampler, p, p.min_metric_spacing,
                                        limit - std::min(limit, r.tri.num_inserted()), threads,
                                        it.split_rejected_alpha_min);
    const double t2 = wall_seconds();
    it.split_insert_seconds = t2 - t1;
    // 2. variational step (eq. 4.4 and the boundary attraction); hull vertices stay
    update_edge_nearest(r.tri, edges.position, nearest, threads);
    VariationalTargets targets = variational_targets(r.tri, sampler, edges.position, corners, ap, threads,
                                                     nearest.valid ? &nearest.near : nullptr);
    if (crease_tree) hold_crease_vertices(r.tri, *crease_tree, targets, threads);
    std::vector<VertexId> ids;
    std::vector<double> to;
    moved_vertices(r.tri, targets, ids, to);
    clamp_to_box(h.grid(), to);
    it.moved = ids.size();
    if (!ids.empty()) r.tri.relocate(ids, to);
    nearest.valid = false;  // the vertices moved
    const double t3 = wall_seconds();
    it.variational_seconds = t3 - t2;
    // 3. boundary refinement (§5.2)
    const RefinementCandidates refine =
        boundary_refinement_points(r.tri, edges.position, edges.edges, std::numeric_limits<double>::infinity(), threads,
                                   &nearest.near);
    nearest.next = VertexId(r.tri.num_vertices());
    nearest.valid = r.tri.num_inserted() > 0 && nearest.near.size() == edges.position.size();
    it.refine_candidates = refine.points.size();
    it.refine_inserted = insert_filtered(r.tri, refine.points, sampler, p, p.min_metric_spacing,
                                         limit - std::min(limit, r.tri.num_inserted()), threads,
                                         it.refine_rejected_alpha_min);

    const double t4 = wall_seconds();
    it.refine_seconds = t4 - t3;
    // 4. depth refinement (mesh/depth_refine.hpp): the deepest edge point of every tet that
    // the surface enters deeper than the tolerance, filtered by L_min only
    if (depth_mm > 0) {
      update_edge_nearest(r.tri, edges.position, nearest, threads);
      const DepthCandidates deep =
          deep_edge_points(r.tri, edges.position, nearest.valid ? &nearest.near : nullptr, edges.creases, depth_mm, threads);
      it.depth_candidates = deep.points.size();
      it.max_depth_mm = deep.max_depth;
      it.depth_inserted = insert_filtered(r.tri, deep.points, sampler, p, 0, limit - std::min(limit, r.tri.num_inserted()),
                                          threads, it.depth_rejected_alpha_min);
    }
    const double t5 = wall_seconds();
    it.depth_seconds = t5 - t4;
    it.vertices = r.tri.num_inserted();
    it.tets = r.tri.num_tets();
    update_edge_nearest(r.tri, edges.position, nearest, threads);
    it.boundary_distance_mm = boundary_distance(r.tri, edge_tree, nearest, threads);
    it.min_dihedral_deg = min_dihedral_of(r.tri, threads);
    it.seconds = wall_seconds() - t0;
    it.measure_seconds = it.seconds - (t5 - t0);
    r.iterations.push_back(it);
    bar.advance();
    if (r.tri.num_inserted() >= limit) {
      r.stop = "trial_cap";
      break;
    }
    if (double(r.tri.num_inserted() - n0) < p.tolerance * double(n0)) {
      r.stop = "converged";
      break;
    }
  }
  bar.finish();
  return r;
}

}  // namespace

}  // namespace vseg
