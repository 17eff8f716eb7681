#include "mesh/improve.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>

#include "core/error.hpp"
#include "core/report.hpp"
#include "delaunay/predicates.hpp"
#include "mesh/mutable_tets.hpp"

namespace vseg {

double tet_min_dihedral_deg(const double* a, const double* b, const double* c, const double* d) {
  const Vec3 p[4] = {{a[0], a[1], a[2]}, {b[0], b[1], b[2]}, {c[0], c[1], c[2]}, {d[0], d[1], d[2]}};
  const double volume6 = dot(cross(p[1] - p[0], p[2] - p[0]), p[3] - p[0]);
  if (!(volume6 > 0)) return -1;
  // Outward face normals (face k opposite corner k; the orders of mesh/tet_adjacency.hpp).
  static constexpr int face[4][3] = {{1, 2, 3}, {0, 3, 2}, {0, 1, 3}, {0, 2, 1}};
  Vec3 n[4];
  double len2[4];
  for (int k = 0; k < 4; ++k) {
    const Vec3 o = p[face[k][0]];
    n[k] = cross(p[face[k][1]] - o, p[face[k][2]] - o);
    len2[k] = norm2(n[k]);
  }
  // The dihedral angle at the edge shared by faces i and j is pi minus the angle between
  // their outward normals: cos(theta) = -n_i . n_j / (|n_i| |n_j|); the smallest angle has the
  // largest cosine.
  double max_cos = -1;
  for (int i = 0; i < 4; ++i)
    for (int j = i + 1; j < 4; ++j) max_cos = std::max(max_cos, -dot(n[i], n[j]) / std::sqrt(len2[i] * len2[j]));
  return std::acos(std::clamp(max_cos, -1.0, 1.0)) * (180.0 / 3.14159265358979323846);
}

namespace {

using Tet = MutableTets::Tet;
constexpr double kNoTet = std::numeric_limits<double>::infinity();  // min over nothing
constexpr double kImprovement = 1e-6;                                // degrees: a strict gain

// The point of least norm in the convex hull of g[0..k-1] (Gilbert's algorithm by
// Frank-Wolfe steps): the steepest common ascent direction of the active qualities; d . g_i >=
// |d|^2 for every i at the optimum.
Vec3 least_norm_in_hull(const Vec3* g, int k) {
  Vec3 d = g[0];
  for (int it = 0; it < 64; ++it) {
    int worst = 0;
    double lowest = dot(d, g[0]);
    for (int i = 1; i < k; ++i)
      if (dot(d, g[i]) < lowest) lowest = dot(d, g[i]), worst = i;
    const double dd = dot(d, d);
    if (lowest >= dd * (1 - 1e-9)) break;
    const Vec3 e = d - g[worst];
    const double lambda = std::clamp(dot(d, e) / norm2(e), 0.0, 1.0);
    d = d - e * lambda;
  }
  return d;
}

}  // namespace

RingTriangulation best_ring_triangulation(int n, const std::function<double(int, int, int)>& triangle_quality) {
  RingTriangulation r;
  if (n < 3 || n > kMaxRing) return r;
  // best[i][j]: the best worst-triangle quality over the triangulations of the sub-polygon
  // i, i+1, ..., j (closed by the chord j-i); split[i][j]: the apex k of the triangle on
  // the chord in that triangulation.
  double best[kMaxRing][kMaxRing];
  int split[kMaxRing][kMaxRing];
  for (int i = 0; i + 1 < n; ++i) best[i][i + 1] = kNoTet;
  for (int len = 2; len < n; ++len)
    for (int i = 0; i + len < n; ++i) {
      const int j = i + len;
      best[i][j] = -kNoTet, split[i][j] = -1;
      for (int k = i + 1; k < j; ++k) {
        const double sub = std::min(best[i][k], best[k][j]);
        if (sub <= best[i][j]) continue;  // cannot win: the triangle only lowers it
        const double v = std::min(sub, triangle_quality(i, k, j));
        if (v > best[i][j]) best[i][j] = v, split[i][j] = k;
      }
    }
  if (split[0][n - 1] < 0) return r;
  r.quality = best[0][n - 1];
  int stack[2 * kMaxRing][2], top = 0;
  stack[top][0] = 0, stack[top][1] = n - 1, ++top;
  while (top > 0) {
    --top;
    const int i = stack[top][0], j = stack[top][1];
    if (j - i < 2) continue;
    const int k = split[i][j];
    r.triangles.push_back({i, k, j});
    stack[top][0] = i, stack[top][1] = k, ++top;
    stack[top][0] = k, stack[top][1] = j, ++top;
  }
  return r;
}

namespace {

class Improver {
 public:
  Improver(MutableTets& m, const MoveConstraints& c, const ImproveParams& p) : m_(m), c_(c), p_(p) {
    q_.resize(m_.num_slots());
    for (std::uint32_t t = 0; t < m_.num_slots(); ++t) q_[t] = m_.alive(t) ? quality(m_.tet(t)) : kNoTet;
  }

  double quality(const Tet& t) const {
    return tet_min_dihedral_deg(m_.point(t[0]), m_.point(t[1]), m_.point(t[2]), m_.point(t[3]));
  }
  double quality(std::uint32_t a, std::uint32_t b, std::uint32_t c, std::uint32_t d) const {
    return quality(Tet{a, b, c, d});
  }
  bool positive(const Tet& t) const {
    return orient3d(m_.point(t[0]), m_.point(t[1]), m_.point(t[2]), m_.point(t[3])) > 0;
  }

  void summary(double& min_q, std::size_t& below_30, std::size_t& tets) const {
    min_q = kNoTet, below_30 = 0, tets = 0;
    for (std::uint32_t t = 0; t < m_.num_slots(); ++t) {
      if (!m_.alive(t)) continue;
      ++tets;
      min_q = std::min(min_q, q_[t]);
      below_30 += q_[t] < 30;
    }
  }

  // Tets below the target, worst first (ties by slot).
  std::vector<std::uint32_t> bad_tets() const {
    std::vector<std::uint32_t> bad;
    for (std::uint32_t t = 0; t < m_.num_slots(); ++t)
      if (m_.alive(t) && q_[t] < p_.target_deg) bad.push_back(t);
    std::sort(bad.begin(), bad.end(), [&](std::uint32_t a, std::uint32_t b) {
      return q_[a] != q_[b] ? q_[a] < q_[b] : a < b;
    });
    return bad;
  }

  // The best improving topological operation on tet t (edge removal around one of its edges,
  // or a 2-3 flip across one of its faces), applied. True when one was applied.
  bool improve_topology(std::uint32_t t, ImprovePass& stats) {
    const Tet tt = m_.tet(t);
    double best = -kNoTet;
    int kind = 0;  // 1 edge removal, 2 flip 2-3
    std::vector<Tet> best_new;
    std::vector<std::uint32_t> best_old;
    static constexpr int edge[6][2] = {{0, 1}, {0, 2}, {0, 3}, {1, 2}, {1, 3}, {2, 3}};
    for (const auto& e : edge) {
      const std::uint32_t a = tt[std::size_t(e[0])], b = tt[std::size_t(e[1])];
      if (!m_.edge_ring(a, b, ring_, ring_tets_)) continue;
      if (int(ring_.size()) > p_.max_ring) continue;
      double old_min = kNoTet;
      for (std::uint32_t r : ring_tets_) old_min = std::min(old_min, q_[r]);
      const double new_min = remove_edge_plan(a, b, plan_);
      if (new_min > old_min + kImprovement && new_min > best) {
        best = new_min, kind = 1, best_new = plan_, best_old = ring_tets_;
      }
    }
    for (int k = 0; k < 4; ++k) {
      const std::uint32_t u = m_.neighbor(t, k);
      if (u == MutableTets::kNone) continue;
      static constexpr int face[4][3] = {{1, 2, 3}, {0, 3, 2}, {0, 1, 3}, {0, 2, 1}};
      const std::uint32_t f0 = tt[std::size_t(face[k][0])], f1 = tt[std::size_t(face[k][1])],
                          f2 = tt[std::size_t(face[k][2])];
      const std::uint32_t apex_t = tt[std::size_t(k)];
      std::uint32_t apex_u = MutableTets::kNone;
      for (std::uint32_t v : m_.tet(u))
        if (v != f0 && v != f1 && v != f2) apex_u = v;
      // The face (f0, f1, f2) is counter-clockwise seen from u's side, so with the edge from
      // t's apex through the face into u these three are positive (when the edge crosses the
      // face's interior, which the orientations test).
      const Tet n0{f0, f1, apex_t, apex_u}, n1{f1, f2, apex_t, apex_u}, n2{f2, f0, apex_t, apex_u};
      const double new_min = std::min({quality(n0), quality(n1), quality(n2)});
      if (new_min > std::min(q_[t], q_[u]) + kImprovement && new_min > best) {
        best = new_min, kind = 2, best_new = {n0, n1, n2}, best_old = {t, u};
      }
    }
    if (kind == 0) return false;
    for (const Tet& n : best_new)
      if (!positive(n)) return false;  // rounding made a near-flat tet look positive
    replace(best_old, best_new);
    (kind == 1 ? stats.edge_removals : stats.flips23) += 1;
    return true;
  }

  // Moves vertex v to raise the worst of its tets (line searches along the common ascent
  // direction); true when it moved.
  bool smooth(std::uint32_t v) {
    if (c_.box[v] == MoveConstraints::kFixed) return false;
    const std::vector<std::uint32_t> around = m_.tets_of(v);
    if (around.empty()) return false;
    Vec3 at{m_.point(v)[0], m_.point(v)[1], m_.point(v)[2]};
    double shortest = kNoTet;
    for (std::uint32_t t : around)
      for (std::uint32_t w : m_.tet(t))
        if (w != v) {
          const double* pw = m_.point(w);
          shortest = std::min(shortest, norm(Vec3{pw[0], pw[1], pw[2]} - at));
        }
    double current = kNoTet;
    for (std::uint32_t t : around) current = std::min(current, q_[t]);
    bool moved = false;
    std::vector<double> qs(around.size());
    for (int step = 0; step < p_.smooth_steps; ++step) {
      // Gradients of the active tets' qualities (those within a degree of the worst), by
      // central differences.
      Vec3 g[16];
      int k = 0;
      const double h = 1e-5 * shortest;
      for (std::size_t i = 0; i < around.size() && k < 16; ++i) {
        if (q_[around[i]] > current + 1.0) continue;
        Vec3 grad;
        for (int a = 0; a < 3; ++a) {
          Vec3 plus = at, minus = at;
          plus[a] += h, minus[a] -= h;
          grad[a] = (quality_with(around[i], v, plus) - quality_with(around[i], v, minus)) / (2 * h);
        }
        g[k++] = c_.project_direction(v, grad);
      }
      if (k == 0) break;
      const Vec3 d = least_norm_in_hull(g, k);
      const double dn = norm(d);
      if (!(dn > 1e-12)) break;
      const Vec3 dir = d / dn;
      // Backtracking from a move of half the shortest incident edge.
      double found = -kNoTet;
      Vec3 target;
      for (double s = 0.5 * shortest; s > 1e-4 * shortest; s *= 0.5) {
        Vec3 x = at + dir * s;
        if (!c_.project(v, x)) continue;
        const double qn = min_quality_with(around, v, x);
        if (qn > current + kImprovement && qn > found) {
          found = qn, target = x;
        } else if (found > -kNoTet) {
          break;  // past the best step of this direction
        }
      }
      if (!(found > -kNoTet)) break;
      // Keep the move only if every tet around v stays positive exactly.
      const double old_xyz[3] = {at.x, at.y, at.z};
      set_point(v, target);
      bool ok = true;
      for (std::uint32_t t : around) ok = ok && positive(m_.tet(t));
      if (!ok) {
        set_point(v, Vec3{old_xyz[0], old_xyz[1], old_xyz[2]});
        break;
      }
      at = target;
      current = kNoTet;
      for (std::uint32_t t : around) q_[t] = quality(m_.tet(t)), current = std::min(current, q_[t]);
      moved = true;
    }
    return moved;
  }

  MutableTets& mesh() { return m_; }
  double q(std::uint32_t t) const { return q_[t]; }

 private:
  void set_point(std::uint32_t v, Vec3 x) {
    double* p = m_.xyz.data() + 3 * std::size_t(v);
    p[0] = x.x, p[1] = x.y, p[2] = x.z;
  }
  double quality_with(std::uint32_t t, std::uint32_t v, Vec3 x) const {
    const double xv[3] = {x.x, x.y, x.z};
    const double* p[4];
    const Tet& tt = m_.tet(t);
    for (int i = 0; i < 4; ++i) p[i] = tt[std::size_t(i)] == v ? xv : m_.point(tt[std::size_t(i)]);
    return tet_min_dihedral_deg(p[0], p[1], p[2], p[3]);
  }
  double min_quality_with(const std::vector<std::uint32_t>& around, std::uint32_t v, Vec3 x) const {
    double worst = kNoTet;
    for (std::uint32_t t : around) {
      worst = std::min(worst, quality_with(t, v, x));
      if (worst < 0) break;
    }
    return worst;
  }

  // The best retriangulation of the ring of edge (a, b) (ring_, as edge_ring returns it):
  // a triangulation of the ring polygon, each triangle (r_i, r_k, r_j), i < k < j, joined to b
  // as (r_i, r_k, r_j, b) and to a as (r_k, r_i, r_j, a) (positive for a ring chained as
  // edge_ring chains it, when the triangle separates a from b). Returns the worst quality of
  // the new tets and writes them to `out`.
  double remove_edge_plan(std::uint32_t a, std::uint32_t b, std::vector<Tet>& out) {
    const RingTriangulation rt = best_ring_triangulation(int(ring_.size()), [&](int i, int k, int j) {
      const std::uint32_t ri = ring_[std::size_t(i)], rk = ring_[std::size_t(k)], rj = ring_[std::size_t(j)];
      return std::min(quality(ri, rk, rj, b), quality(rk, ri, rj, a));
    });
    out.clear();
    for (const auto& tri : rt.triangles) {
      const std::uint32_t ri = ring_[std::size_t(tri[0])], rk = ring_[std::size_t(tri[1])],
                          rj = ring_[std::size_t(tri[2])];
      out.push_back({ri, rk, rj, b});
      out.push_back({rk, ri, rj, a});
    }
    return rt.quality;
  }

  void replace(const std::vector<std::uint32_t>& old_tets, const std::vector<Tet>& new_tets) {
    for (std::uint32_t t : old_tets) {
      m_.remove_tet(t);
      q_[t] = kNoTet;
    }
    for (const Tet& n : new_tets) {
      const std::uint32_t s = m_.add_tet(n);
      if (s >= q_.size()) q_.resize(s + 1, kNoTet);
      q_[s] = quality(n);
    }
  }

  MutableTets& m_;
  const MoveConstraints& c_;
  const ImproveParams& p_;
  std::vector<double> q_;  // per slot; +inf for free slots
  std::vector<std::uint32_t> ring_, ring_tets_;
  std::vector<Tet> plan_;
};

}  // namespace

Json ImproveResult::report() const {
  Json j = Json::object();
  j.set("initial_min_dihedral_deg", initial_min_dihedral_deg);
  j.set("initial_tets_below_30_deg", (unsigned long long)initial_below_30);
  j.set("initial_tets", (unsigned long long)initial_tets);
  Json ps = Json::array();
  for (const ImprovePass& p : passes) {
    Json o = Json::object();
    o.set("edge_removals", (unsigned long long)p.edge_removals);
    o.set("flips23", (unsigned long long)p.flips23);
    o.set("smoothed", (unsigned long long)p.smoothed);
    o.set("min_dihedral_deg", p.min_dihedral_deg);
    o.set("tets_below_30_deg", (unsigned long long)p.below_30);
    o.set("tets", (unsigned long long)p.tets);
    o.set("seconds", p.seconds);
    ps.push_back(o);
  }
  j.set("passes", ps);
  return j;
}

ImproveResult improve_mesh(TetMesh& mesh, const MoveConstraints& constraints, const ImproveParams& params) {
  if (constraints.size() != mesh.num_points())
    throw Error("improve_mesh: " + std::to_string(constraints.size()) + " constraints for " +
                std::to_string(mesh.num_points()) + " points");
  MutableTets m(mesh);
  Improver im(m, constraints, params);
  ImproveResult r;
  im.summary(r.initial_min_dihedral_deg, r.initial_below_30, r.initial_tets);
  double last_min = r.initial_min_dihedral_deg;
  std::size_t last_below = r.initial_below_30;
  for (int pass = 0; pass < params.max_passes; ++pass) {
    const double t0 = wall_seconds();
    ImprovePass s;
    for (std::uint32_t t : im.bad_tets())
      if (m.alive(t) && im.q(t) < params.target_deg) im.improve_topology(t, s);
    // Vertices of the bad tets, those of the worst tets first.
    std::vector<std::uint8_t> queued(m.num_vertices(), 0);
    std::vector<std::uint32_t> order;
    for (std::uint32_t t : im.bad_tets())
      for (std::uint32_t v : m.tet(t))
        if (!queued[v]) queued[v] = 1, order.push_back(v);
    for (std::uint32_t v : order) s.smoothed += im.smooth(v);
    im.summary(s.min_dihedral_deg, s.below_30, s.tets);
    s.seconds = wall_seconds() - t0;
    r.passes.push_back(s);
    const bool better = s.min_dihedral_deg > last_min + kImprovement || s.below_30 < last_below;
    last_min = s.min_dihedral_deg, last_below = s.below_30;
    if (!better) break;
  }
  mesh = m.to_tet_mesh();
  return r;
}

}  // namespace vseg
