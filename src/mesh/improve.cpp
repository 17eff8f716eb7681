#include "mesh/improve.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>

#include "core/error.hpp"
#include "core/report.hpp"
#include "delaunay/predicates.hpp"
#include "mesh/mutable_tets.hpp"
#include "mesh/tet_adjacency.hpp"

namespace vseg {

namespace {

// The quality key of a tet: minus the largest cosine of its dihedral angles, an increasing
// function of its min dihedral angle (-cos theta_min) that needs no acos; -2 for a tet that is
// not positively oriented.
double tet_key(const double* a, const double* b, const double* c, const double* d) {
  const Vec3 p[4] = {{a[0], a[1], a[2]}, {b[0], b[1], b[2]}, {c[0], c[1], c[2]}, {d[0], d[1], d[2]}};
  const double volume6 = dot(cross(p[1] - p[0], p[2] - p[0]), p[3] - p[0]);
  if (!(volume6 > 0)) return -2;
  // Outward face normals (face k opposite corner k, in the orders of kTetFace).
  Vec3 n[4];
  double inv[4];
  for (int k = 0; k < 4; ++k) {
    const Vec3 o = p[kTetFace[k][0]];
    n[k] = cross(p[kTetFace[k][1]] - o, p[kTetFace[k][2]] - o);
    inv[k] = 1 / std::sqrt(norm2(n[k]));
  }
  // The dihedral angle at the edge shared by faces i and j is pi minus the angle between
  // their outward normals: cos(theta) = -n_i . n_j / (|n_i| |n_j|); the smallest angle has the
  // largest cosine.
  double max_cos = -1;
  for (int i = 0; i < 4; ++i)
    for (int j = i + 1; j < 4; ++j) max_cos = std::max(max_cos, -dot(n[i], n[j]) * inv[i] * inv[j]);
  return -std::min(max_cos, 1.0);
}

constexpr double kDegree = 3.14159265358979323846 / 180;
double key_of_deg(double deg) { return -std::cos(deg * kDegree); }
double deg_of_key(double key) { return key < -1 ? -1 : std::acos(-key) / kDegree; }

}  // namespace

double tet_min_dihedral_deg(const double* a, const double* b, const double* c, const double* d) {
  return deg_of_key(tet_key(a, b, c, d));
}

namespace {

using Tet = MutableTets::Tet;
constexpr int edge[6][2] = {{0, 1}, {0, 2}, {0, 3}, {1, 2}, {1, 3}, {2, 3}};  // the six edges of a tet
constexpr double kNoTet = std::numeric_limits<double>::infinity();  // min over nothing
constexpr double kImprovement = 1e-12;                               // in keys: a strict gain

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

namespace {

// The improvement's state: the mesh, every tet's quality key, and change stamps that let a
// pass skip what an earlier attempt left as it was: changed_[v] is the clock of the last
// change to a tet around v (a tet added or removed, a corner moved); a vertex whose smoothing
// failed, or a tet whose operations all failed, is not tried again until something around it
// changes.
class Improver {
 public:
  Improver(MutableTets& m, const MoveConstraints& c, const ImproveParams& p)
      : m_(m), c_(c), p_(p), target_(key_of_deg(p.target_deg)), floor_(key_of_deg(p.conform_floor_deg)),
        inputs_(m.num_vertices()) {
    q_.resize(m_.num_slots());
    tried_.assign(m_.num_slots(), 0);
    for (std::uint32_t t = 0; t < m_.num_slots(); ++t) q_[t] = m_.alive(t) ? key(m_.tet(t)) : kNoTet;
    changed_.assign(m_.num_vertices(), 1);
    smoothed_at_.assign(m_.num_vertices(), 0);
    // The hull vertices on no box plane (off_box_hull), once: no operation makes or unmakes one
    // (the hull changes only by flips and insertions on box planes and by box vertices merging).
    off_hull_.assign(m_.num_vertices(), 0);
    for (std::uint32_t t = 0; t < m_.num_slots(); ++t) {
      if (!m_.alive(t)) continue;
      const Tet& q = m_.tet(t);
      for (int k = 0; k < 4; ++k) {
        if (m_.neighbor(t, k) != MutableTets::kNone) continue;
        for (int i = 0; i < 3; ++i) {
          const std::uint32_t v = q[std::size_t(kTetFace[k][i])];
          off_hull_[v] = c_.box[v] == MoveConstraints::kFree;
        }
      }
    }
  }

  double key(const Tet& t) const { return tet_key(m_.point(t[0]), m_.point(t[1]), m_.point(t[2]), m_.point(t[3])); }
  double edge_length(std::uint32_t a, std::uint32_t b) const {
    const double* p = m_.point(a);
    const double* q = m_.point(b);
    return std::sqrt((p[0] - q[0]) * (p[0] - q[0]) + (p[1] - q[1]) * (p[1] - q[1]) + (p[2] - q[2]) * (p[2] - q[2]));
  }
  bool positive(const Tet& t) const {
    return orient3d(m_.point(t[0]), m_.point(t[1]), m_.point(t[2]), m_.point(t[3])) > 0;
  }
  // A tet with corners on both sides of a surface (MoveConstraints::side).
  bool crosses(const Tet& t) const {
    bool plus = false, minus = false;
    for (std::uint32_t v : t) plus = plus || c_.side[v] > 0, minus = minus || c_.side[v] < 0;
    return plus && minus;
  }
  // Whether replacing the tets in slots `old` by `fresh` adds tets that cross a surface.
  bool adds_crossings(const std::vector<std::uint32_t>& old, const std::vector<Tet>& fresh) const {
    if (!p_.keep_sides) return false;
    int balance = 0;
    for (std::uint32_t t : old) balance -= crosses(m_.tet(t));
    for (const Tet& t : fresh) balance += crosses(t);
    return balance > 0;
  }

  void summary(double& min_deg, std::size_t& below_30, std::size_t& tets) const {
    const double k30 = key_of_deg(30);
    double min_key = kNoTet;
    below_30 = 0, tets = 0;
    for (std::uint32_t t = 0; t < m_.num_slots(); ++t) {
      if (!m_.alive(t)) continue;
      ++tets;
      min_key = std::min(min_key, q_[t]);
      below_30 += q_[t] < k30;
    }
    min_deg = tets ? deg_of_key(min_key) : 0;
  }

  // Tets below the target, worst first (ties by slot).
  std::vector<std::uint32_t> bad_tets() const {
    std::vector<std::uint32_t> bad;
    for (std::uint32_t t = 0; t < m_.num_slots(); ++t)
      if (m_.alive(t) && q_[t] < target_) bad.push_back(t);
    std::sort(bad.begin(), bad.end(), [&](std::uint32_t a, std::uint32_t b) {
      return q_[a] != q_[b] ? q_[a] < q_[b] : a < b;
    });
    return bad;
  }
  bool bad(std::uint32_t t) const { return m_.alive(t) && q_[t] < target_; }

  // The best improving topological operation on tet t (edge removal around one of its edges,
  // or a 2-3 flip across one of its faces), applied. True when one was applied.
  bool improve_topology(std::uint32_t t, ImprovePass& stats) {
    const Tet tt = m_.tet(t);
    std::uint64_t latest = 0;
    for (std::uint32_t v : tt) latest = std::max(latest, changed_[v]);
    if (tried_[t] > latest) return false;  // nothing changed since the last attempt
    tried_[t] = ++clock_;
    double best = -kNoTet;
    int kind = 0;  // 1 edge removal, 2 flip 2-3
    std::vector<Tet> best_new;
    std::vector<std::uint32_t> best_old;
    // The six edges in `edge`'s order, from three scans: corner 0 with 1, 2, 3; 1 with 2, 3; 2 with 3.
    for (int e = 0; e < 6; ++e) {
      const std::uint32_t a = tt[std::size_t(edge[e][0])], b = tt[std::size_t(edge[e][1])];
      const int from = edge[e][0], slot = edge[e][1] - from - 1;
      if (slot == 0) m_.edge_links(a, tt.data() + from + 1, 3 - from, links_);
      bool closed = false;
      if (!m_.chain_ring(links_, slot, ring_, ring_tets_, closed)) continue;
      if (int(ring_.size()) > std::min(p_.max_ring, kMaxRing) || ring_.size() < 3) continue;
      // An edge on the hull: removable when its two hull faces lie in one plane (a box
      // face), which then swaps its diagonal: the chord from the first to the last ring
      // vertex becomes the new hull edge.
      if (!closed && orient3d(m_.point(a), m_.point(b), m_.point(ring_.front()), m_.point(ring_.back())) != 0) continue;
      if (mixes(ring_tets_)) continue;
      double old_min = kNoTet;
      for (std::uint32_t r : ring_tets_) old_min = std::min(old_min, q_[r]);
      const double new_min = remove_edge_plan(a, b, std::max(old_min, best), plan_);
      if (new_min > old_min + kImprovement && new_min > best && !adds_crossings(ring_tets_, plan_)) {
        best = new_min, kind = 1, best_new = plan_, best_old = ring_tets_;
      }
    }
    for (int k = 0; k < 4; ++k) {
      const std::uint32_t u = m_.neighbor(t, k);
      if (u == MutableTets::kNone) continue;
      const std::uint32_t f0 = tt[std::size_t(kTetFace[k][0])], f1 = tt[std::size_t(kTetFace[k][1])],
                          f2 = tt[std::size_t(kTetFace[k][2])];
      const std::uint32_t apex_t = tt[std::size_t(k)];
      std::uint32_t apex_u = MutableTets::kNone;
      for (std::uint32_t v : m_.tet(u))
        if (v != f0 && v != f1 && v != f2) apex_u = v;
      // The face (f0, f1, f2) is counter-clockwise seen from u's side, so with the edge from
      // t's apex through the face into u these three are positive (when the edge crosses the
      // face's interior, which the orientations test).
      const Tet n0{f0, f1, apex_t, apex_u}, n1{f1, f2, apex_t, apex_u}, n2{f2, f0, apex_t, apex_u};
      const double new_min = std::min({key(n0), key(n1), key(n2)});
      if (new_min > std::min(q_[t], q_[u]) + kImprovement && new_min > best && !mixes({t, u}) &&
          !adds_crossings({t, u}, {n0, n1, n2})) {
        best = new_min, kind = 2, best_new = {n0, n1, n2}, best_old = {t, u};
      }
    }
    // Contraction, which removes a vertex, only when no flip helps and only of the tet's short
    // edges (the mesh keeps the vertices the adaptation placed where it can).
    double longest = 0;
    for (const auto& e : edge) longest = std::max(longest, edge_length(tt[std::size_t(e[0])], tt[std::size_t(e[1])]));
    for (const auto& e : edge) {
      if (kind != 0) break;
      const std::uint32_t a = tt[std::size_t(e[0])], b = tt[std::size_t(e[1])];
      if (edge_length(a, b) > p_.contract_ratio * longest) continue;
      for (int dir = 0; dir < 2; ++dir) {
        const std::uint32_t gone = dir ? a : b, keep = dir ? b : a;
        double old_min = 0;
        const double new_min = contraction_plan(gone, keep, best, old_min, old_, plan_);
        if (new_min > old_min + kImprovement && new_min > best && !mixes(old_) && !adds_crossings(old_, plan_)) {
          best = new_min, kind = 3, best_new = plan_, best_old = old_;
        }
      }
    }
    if (kind == 0) return insert_on_longest_edge(t, stats);
    for (const Tet& n : best_new)
      if (!positive(n)) return false;  // rounding made a near-flat tet look positive
    replace(best_old, best_new);
    (kind == 1 ? stats.edge_removals : kind == 2 ? stats.flips23 : stats.contractions) += 1;
    contracted_ += kind == 3;
    return true;
  }

  // The conformity step (header). Crossing edges: opposite sides, and each endpoint's tangent
  // plane puts the other endpoint on its far side.
  bool crossing_edge(std::uint32_t a, std::uint32_t b) const {
    if (c_.side[a] * c_.side[b] >= 0) return false;
    const Vec3 pa = position(a), pb = position(b);
    return dot(pb - c_.surface_point[a], c_.surface_normal[a]) * c_.side[a] < 0 &&
           dot(pa - c_.surface_point[b], c_.surface_normal[b]) * c_.side[b] < 0;
  }
  std::vector<std::array<std::uint32_t, 2>> crossing_edges() const {
    std::vector<std::array<std::uint32_t, 2>> out;
    for (std::uint32_t t = 0; t < m_.num_slots(); ++t) {
      if (!m_.alive(t) || !crosses(m_.tet(t))) continue;
      const Tet& tt = m_.tet(t);
      for (const auto& e : edge) {
        std::uint32_t a = tt[std::size_t(e[0])], b = tt[std::size_t(e[1])];
        if (a > b) std::swap(a, b);
        if (crossing_edge(a, b)) out.push_back({a, b});
      }
    }
    std::sort(out.begin(), out.end());
    out.erase(std::unique(out.begin(), out.end()), out.end());
    return out;
  }
  // One round over `edges` (crossing_edges(), or the previous round's output), which it
  // replaces by the crossing edges left after the round.
  CrossingEdges conform(std::vector<std::array<std::uint32_t, 2>>& edges) {
    CrossingEdges r;
    r.before = edges.size();
    for (const auto& e : edges) {
      const std::uint32_t a = e[0], b = e[1];
      bool closed = false;
      if (!m_.edge_ring(a, b, ring_, ring_tets_, closed) || !closed) continue;  // gone, or on the hull
      if (mixes(ring_tets_)) continue;
      // Only an edge through a ring of surface vertices: its removal makes surface faces of
      // the ring's triangles. (Rings with off-surface vertices, between close or multiple
      // surfaces, were measured to cost more tet quality than they gain: bench_mesher.)
      bool ring_on_surface = true;
      for (std::uint32_t v : ring_) ring_on_surface = ring_on_surface && c_.surface[v];
      if (!ring_on_surface) {
        ++r.skipped;
        continue;
      }
      double old_min = kNoTet;
      for (std::uint32_t t : ring_tets_) old_min = std::min(old_min, q_[t]);
      // The region's worst may fall to the floor (the passes then work on it), never lower.
      const double bar = std::min({floor_, old_min, target_});
      if (int(ring_.size()) <= std::min(p_.max_ring, kMaxRing)) {
        const double new_min = remove_edge_plan(a, b, bar, plan_);
        bool ok = new_min >= bar && !adds_crossings(ring_tets_, plan_);
        for (const Tet& n : plan_) ok = ok && positive(n);
        if (ok) {
          replace(ring_tets_, plan_);
          ++r.removed;
          continue;
        }
      }
      r.split += split_crossing(a, b, bar);
    }
    edges = crossing_edges();
    r.after = edges.size();
    return r;
  }
  // Splits crossing edge ab (its ring in ring_, ring_tets_) at its crossing with the tangent
  // plane of the endpoint whose surface point is nearer to that crossing; the new vertex is a
  // surface vertex of that plane. Kept when the worst tet around it, after smoothing, is at
  // least `bar`.
  bool split_crossing(std::uint32_t a, std::uint32_t b, double bar) {
    const Vec3 pa = position(a), pb = position(b);
    Vec3 x{};
    std::uint32_t ref = a;
    double nearest = kNoTet;
    for (std::uint32_t v : {a, b}) {
      const double da = dot(pa - c_.surface_point[v], c_.surface_normal[v]);
      const double db = dot(pb - c_.surface_point[v], c_.surface_normal[v]);
      if (!(da * db < 0)) continue;
      const Vec3 y = pa + (pb - pa) * (da / (da - db));
      const double d = norm(y - c_.surface_point[v]);
      if (d < nearest) nearest = d, x = y, ref = v;
    }
    if (!(nearest < kNoTet)) return false;
    const std::vector<std::uint32_t> ring = ring_, old_slots = ring_tets_;
    std::vector<Tet> old_tets;
    for (std::uint32_t t : old_slots) old_tets.push_back(m_.tet(t));
    const double off = dot(x - c_.surface_point[ref], c_.surface_normal[ref]);
    push_constraint(x, 1, 0, c_.surface_point[ref], c_.surface_normal[ref], off, off);
    const std::uint32_t mid = std::uint32_t(m_.num_vertices());
    m_.add_vertex(x);
    const double new_min = split_and_smooth(a, b, mid, ring, true, old_slots, old_tets);
    if (new_min == -kNoTet) return false;
    if (!(new_min >= bar)) return undo_insert(mid, m_.tets_of(mid), old_tets, true);
    return true;
  }
  // The split of edge ab (ring `ring`, its tets old_slots holding old_tets) at the vertex mid
  // just added: every tet around the edge in two, then mid smoothed. Returns the worst key
  // of mid's tets, or -inf (nothing changed, mid retired) when a new tet is not positive.
  double split_and_smooth(std::uint32_t a, std::uint32_t b, std::uint32_t mid, const std::vector<std::uint32_t>& ring,
                          bool closed, const std::vector<std::uint32_t>& old_slots, const std::vector<Tet>& old_tets) {
    changed_.push_back(clock_);
    smoothed_at_.push_back(0);
    off_hull_.push_back(0);  // inside, or on a hull edge's box planes
    std::vector<Tet> split;
    for (std::size_t i = 0; i + (closed ? 0 : 1) < ring.size(); ++i) {
      const std::uint32_t c = ring[i], d = ring[(i + 1) % ring.size()];
      split.push_back({a, mid, c, d});  // (a, b, c, d) positive, mid on the segment ab
      split.push_back({mid, b, c, d});
    }
    for (const Tet& n : split)
      if (!positive(n)) {
        undo_insert(mid, {}, old_tets, false);
        return -kNoTet;
      }
    replace(old_slots, split);
    smooth(mid);
    double new_min = kNoTet;
    for (std::uint32_t t : m_.tets_of(mid)) new_min = std::min(new_min, q_[t]);
    return new_min;
  }
  void push_constraint(Vec3 x, std::uint8_t surface, std::int8_t side, Vec3 sp, Vec3 sn, double lo, double hi) {
    c_.box.push_back(MoveConstraints::kFree);
    c_.box_planes.push_back(0);
    c_.axis.push_back({});
    c_.origin.push_back(x);
    c_.surface.push_back(surface);
    c_.side.push_back(side);
    c_.surface_point.push_back(sp);
    c_.surface_normal.push_back(sn);
    c_.lo.push_back(lo);
    c_.hi.push_back(hi);
  }
  Vec3 position(std::uint32_t v) const {
    const double* p = m_.point(v);
    return {p[0], p[1], p[2]};
  }

  // Moves vertex v to raise the worst of its tets (line searches along the common ascent
  // direction); true when it moved.
  // One vertex's smoothing (the header), attempted at clock `stamp`; the caller records a move
  // (finish_move). Reads the positions of v's neighbours, writes only v's position and the keys
  // of v's tets: vertices that share no tet can be smoothed at once (smooth_all).
  bool smooth_at(std::uint32_t v, std::uint64_t stamp) {
    if (c_.box[v] == MoveConstraints::kFixed) return false;
    if (smoothed_at_[v] > changed_[v]) return false;  // nothing changed since the last attempt
    smoothed_at_[v] = stamp;
    const std::vector<std::uint32_t>& around = m_.tets_of(v);
    if (around.empty() || off_box_hull(v)) return false;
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
    std::size_t first = 0;  // min_key_with's first tet
    // The keys of the tets around v at the last trial point and at the best one so far (one
    // pair per thread: smooth_all smooths a colour class at once).
    thread_local std::vector<double> trial_keys, best_keys;
    for (int step = 0; step < p_.smooth_steps; ++step) {
      // Gradients of the active tets' keys (those within a degree of the worst), by central
      // differences.
      const double active = key_of_deg(std::min(90.0, deg_of_key(current) + 1.0));
      Vec3 g[16];
      int k = 0;
      const double h = 1e-5 * shortest;
      for (std::size_t i = 0; i < around.size() && k < 16; ++i) {
        if (q_[around[i]] > active) continue;
        Vec3 grad;
        for (int a = 0; a < 3; ++a) {
          Vec3 plus = at, minus = at;
          plus[a] += h, minus[a] -= h;
          grad[a] = (key_with(around[i], v, plus) - key_with(around[i], v, minus)) / (2 * h);
        }
        g[k++] = c_.project_direction(v, grad);
      }
      if (k == 0) break;
      const Vec3 d = least_norm_in_hull(g, k);
      const double dn = norm(d);
      if (!(dn > 1e-12)) break;
      const Vec3 dir = d / dn;
      // Backtracking from a move of half the shortest incident edge; the first improving
      // step, or a shorter one while it is better still.
      double found = -kNoTet;
      Vec3 target;
      for (double s = 0.5 * shortest; s > 1e-4 * shortest; s *= 0.5) {
        Vec3 x = at + dir * s;
        // c_.project(v, x), its crossing test (a nearest-edge-point query) only where its
        // answer matters: a refused point is skipped, so before the first improving step a
        // point that is no better is skipped either way.
        if (!c_.project_within(v, x)) continue;
        const double bar = std::max(current + kImprovement, found);
        const double qn = min_key_with(around, v, x, bar, first, trial_keys);
        if (!(qn > bar) && !(found > -kNoTet)) continue;
        if (c_.crossing_refused(v, x)) continue;
        if (qn > bar) {
          found = qn, target = x;
          best_keys.swap(trial_keys);
        } else {
          break;  // past the best step of this direction
        }
      }
      if (!(found > -kNoTet)) break;
      // Keep the move only if every tet around v stays positive exactly.
      const Vec3 old = at;
      set_point(v, target);
      bool ok = true;
      for (std::uint32_t t : around) ok = ok && positive(m_.tet(t));
      if (!ok) {
        set_point(v, old);
        break;
      }
      at = target;
      current = found;  // the keys of the tets at target, as min_key_with computed them
      for (std::size_t i = 0; i < around.size(); ++i) q_[around[i]] = best_keys[i];
      moved = true;
    }
    return moved;
  }
  // A move of v recorded at clock `stamp`: its tets' corners changed then, and v's own move is
  // no reason to try v again.
  void finish_move(std::uint32_t v, std::uint64_t stamp) {
    for (std::uint32_t t : m_.tets_of(v))
      for (std::uint32_t w : m_.tet(t)) changed_[w] = stamp;
    smoothed_at_[v] = stamp + 1;
  }
  bool smooth(std::uint32_t v) {
    const std::uint64_t stamp = ++clock_;
    const bool moved = smooth_at(v, stamp);
    if (moved) finish_move(v, stamp + 1);
    clock_ = stamp + 2;
    return moved;
  }

  // The smoothing of a pass: the vertices of `order` in colour classes (greedy colouring in
  // that order: each vertex takes the smallest colour no vertex sharing a tet with it has
  // taken), the classes in order, the vertices of a class at once (OpenMP: they share no tet,
  // so none reads what another writes). The result is that of smoothing the classes one after
  // the other, whatever the thread count. Returns the vertices moved.
  std::size_t smooth_all(const std::vector<std::uint32_t>& order) {
    constexpr std::uint32_t kNoColour = ~0u;
    colour_.resize(m_.num_vertices(), kNoColour);
    std::vector<std::uint32_t> colour(order.size());
    std::vector<std::uint8_t> used;
    std::uint32_t colours = 0;
    for (std::size_t i = 0; i < order.size(); ++i) {
      const std::uint32_t v = order[i];
      used.assign(colours + 1, 0);
      for (std::uint32_t t : m_.tets_of(v))
        for (std::uint32_t w : m_.tet(t))
          if (w != v && colour_[w] != kNoColour) used[colour_[w]] = 1;
      std::uint32_t c = 0;
      while (used[c]) ++c;
      colour_[v] = colour[i] = c;
      colours = std::max(colours, c + 1);
    }
    for (std::uint32_t v : order) colour_[v] = kNoColour;
    // The classes, each in the order's order (a counting sort).
    std::vector<std::uint32_t> start(colours + 1, 0), by_colour(order.size());
    for (std::uint32_t c : colour) ++start[c + 1];
    for (std::uint32_t c = 0; c < colours; ++c) start[c + 1] += start[c];
    {
      std::vector<std::uint32_t> next(start.begin(), start.end() - 1);
      for (std::size_t i = 0; i < order.size(); ++i) by_colour[next[colour[i]]++] = order[i];
    }
    std::size_t moved_total = 0;
    std::vector<std::uint8_t> moved(order.size());
    for (std::uint32_t c = 0; c < colours; ++c) {
      const std::uint64_t stamp = ++clock_;
      const std::int64_t b = start[c], e = start[c + 1];
#pragma omp parallel for schedule(dynamic, 16) if (e - b > 64)
      for (std::int64_t i = b; i < e; ++i) moved[std::size_t(i)] = smooth_at(by_colour[std::size_t(i)], stamp);
      for (std::int64_t i = b; i < e; ++i)
        if (moved[std::size_t(i)]) finish_move(by_colour[std::size_t(i)], stamp + 1), ++moved_total;
      clock_ = stamp + 2;
    }
    return moved_total;
  }

 private:
  void touch(const Tet& t) {
    for (std::uint32_t v : t) changed_[v] = clock_;
  }
  void set_point(std::uint32_t v, Vec3 x) {
    double* p = m_.xyz.data() + 3 * std::size_t(v);
    p[0] = x.x, p[1] = x.y, p[2] = x.z;
  }
  double key_with(std::uint32_t t, std::uint32_t v, Vec3 x) const {
    const double xv[3] = {x.x, x.y, x.z};
    const double* p[4];
    const Tet& tt = m_.tet(t);
    for (int i = 0; i < 4; ++i) p[i] = tt[std::size_t(i)] == v ? xv : m_.point(tt[std::size_t(i)]);
    return tet_key(p[0], p[1], p[2], p[3]);
  }
  // The worst key around v with v at x; stops early (returning a key <= bar) as soon as one
  // tet is no better than bar.
  // `first`: the index in `around` of the tet tried first, updated to the one that stopped the
  // evaluation (a line search's trials tend to fail on the same tet, and the result does not
  // depend on the order: the minimum when every tet is better than bar, else some key <= bar).
  // keys: when every tet is better than bar, their keys (keys[i] of around[i]).
  double min_key_with(const std::vector<std::uint32_t>& around, std::uint32_t v, Vec3 x, double bar,
                      std::size_t& first, std::vector<double>& keys) const {
    const std::size_t n = around.size();
    if (first >= n) first = 0;
    keys.resize(n);
    double worst = kNoTet;
    for (std::size_t k = 0; k < n; ++k) {
      const std::size_t i = k == 0 ? first : k <= first ? k - 1 : k;
      keys[i] = key_with(around[i], v, x);
      worst = std::min(worst, keys[i]);
      if (worst <= bar) {
        first = i;
        break;
      }
    }
    return worst;
  }

  // The best retriangulation of the ring of edge (a, b) (ring_, as edge_ring returns it,
  // closed or open): a triangulation of the ring polygon (closed by the chord from its last
  // vertex to its first), each triangle (r_i, r_k, r_j), i < k < j, joined to b
  // as (r_i, r_k, r_j, b) and to a as (r_k, r_i, r_j, a) (positive for a ring chained as
  // edge_ring chains it, when the triangle separates a from b). Returns the worst key of the
  // new tets and writes them to `out`; triangles no better than `bar` are not evaluated.
  double remove_edge_plan(std::uint32_t a, std::uint32_t b, double bar, std::vector<Tet>& out) {
    const RingTriangulation rt = best_ring_triangulation(int(ring_.size()), [&](int i, int k, int j) {
      const std::uint32_t ri = ring_[std::size_t(i)], rk = ring_[std::size_t(k)], rj = ring_[std::size_t(j)];
      const double first = key(Tet{ri, rk, rj, b});
      if (first <= bar) return first;
      return std::min(first, key(Tet{rk, ri, rj, a}));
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

  // Vertex insertion, the last resort for tet t: a new vertex m at the midpoint of t's longest
  // edge ab splits every tet around the edge in two, then moves to raise the worst of its
  // tets (smooth); kept when the worst tet of the region got better, else undone. m's
  // constraints come from a's and b's (append_constraint), or the edge is not split. An edge
  // on the hull (an open ring) lies on the box: m goes on the box planes a and b share (a
  // box face, or the box edge of two), and slides on them only. Without this the worst tets
  // of a mesh whose sizing field is coarse at the box (Cranium: a 244 mm box edge with no
  // vertex between its corners) are flat tets on the box that nothing else can reach.
  bool insert_on_longest_edge(std::uint32_t t, ImprovePass& stats) {
    const Tet tt = m_.tet(t);
    std::uint32_t a = 0, b = 0;
    double longest = -1;
    for (const auto& e : edge) {
      const double l = edge_length(tt[std::size_t(e[0])], tt[std::size_t(e[1])]);
      if (l > longest) longest = l, a = tt[std::size_t(e[0])], b = tt[std::size_t(e[1])];
    }
    if (c_.side[a] * c_.side[b] < 0) return false;  // the edge crosses a surface
    // The budget counts the insertions kept: an undone one leaves its vertex in no tet (it is
    // dropped with the other unused vertices at the end) and costs nothing.
    if (double(inserted_) >= p_.max_insert_fraction * double(inputs_)) return false;  // budget spent
    if (p_.max_vertices > 0 && inputs_ + inserted_ >= p_.max_vertices + contracted_) return false;  // the mesh is full
    bool closed = false;
    if (!m_.edge_ring(a, b, ring_, ring_tets_, closed)) return false;
    if (mixes(ring_tets_)) return false;
    const std::uint8_t hull_planes = closed ? 0 : std::uint8_t(c_.box_planes[a] & c_.box_planes[b]);
    if (!closed && hull_planes == 0) return false;  // a hull edge off the box (not the mesher's)
    double old_min = kNoTet;
    for (std::uint32_t r : ring_tets_) old_min = std::min(old_min, q_[r]);
    const std::vector<std::uint32_t> old_slots = ring_tets_;
    std::vector<Tet> old_tets;
    for (std::uint32_t r : old_slots) old_tets.push_back(m_.tet(r));
    const std::vector<std::uint32_t> ring = ring_;
    // the new vertex and its constraints
    const std::uint32_t mid = std::uint32_t(m_.num_vertices());
    const double* pa = m_.point(a);
    const double* pb = m_.point(b);
    Vec3 x{0.5 * (pa[0] + pb[0]), 0.5 * (pa[1] + pb[1]), 0.5 * (pa[2] + pb[2])};
    if (!append_constraint(a, b, x)) return false;
    if (!closed) {
      c_.set_box_planes(mid, hull_planes);
      c_.project(mid, x);  // onto the box planes exactly (the midpoint is on them up to rounding)
      c_.origin[mid] = x;
    }
    m_.add_vertex(x);
    const double new_min = split_and_smooth(a, b, mid, ring, closed, old_slots, old_tets);
    if (new_min == -kNoTet) return false;
    if (!(new_min > old_min + kImprovement)) return undo_insert(mid, m_.tets_of(mid), old_tets, true);
    ++stats.insertions;
    ++inserted_;
    return true;
  }
  // Puts back the tets the insertion replaced; the inserted vertex stays, in no tet.
  bool undo_insert(std::uint32_t mid, std::vector<std::uint32_t> new_slots, const std::vector<Tet>& old_tets,
                   bool applied) {
    if (applied) replace(new_slots, old_tets);
    c_.box[mid] = MoveConstraints::kFixed;  // never moved again
    return false;
  }
  // The constraints of a vertex inserted at x, the midpoint of edge ab (appended to c_), or
  // false (nothing appended) when the midpoint cannot be given a place that keeps the
  // surfaces: an unconstrained midpoint near a surface could be smoothed across it, and its
  // tets would then straddle the surface the classifier extracts. It is
  //   a surface vertex   when a and b lie on one surface (normals within ~25 deg): the mean
  //                      of their tangent planes, its band no wider than theirs;
  //   a side vertex      when a or b keeps a side (the other on that side, on the surface or
  //                      free), or when one of them is a surface vertex and x lies clearly
  //                      off its tangent plane (a quarter of the move radius, a quarter
  //                      voxel): x keeps that side of that plane;
  //   free               when neither a nor b is near a surface;
  //   refused            otherwise (a chord between two surface vertices of different
  //                      normals, or a midpoint too close to one plane to know its side).
  bool append_constraint(std::uint32_t a, std::uint32_t b, Vec3 x) {
    std::uint8_t surface = 0;
    std::int8_t side = 0;
    Vec3 sp{}, sn{};
    double lo = 0, hi = 0;
    const double margin = 0.25 * c_.move_radius_mm;  // how near a side vertex may come to its plane
    const auto keep_side = [&](std::uint32_t ref, std::int8_t s) {
      side = s;
      sp = c_.surface_point[ref], sn = c_.surface_normal[ref];
      const double off = dot(x - sp, sn);
      lo = s > 0 ? std::min(off, margin) : -std::numeric_limits<double>::infinity();
      hi = s > 0 ? std::numeric_limits<double>::infinity() : std::max(off, -margin);
    };
    if (c_.surface[a] && c_.surface[b] && dot(c_.surface_normal[a], c_.surface_normal[b]) > 0.9) {
      surface = 1;
      sp = 0.5 * (c_.surface_point[a] + c_.surface_point[b]);
      sn = normalized(c_.surface_normal[a] + c_.surface_normal[b]);
      const double off = dot(x - sp, sn);
      lo = std::min(off, std::max(c_.lo[a], c_.lo[b]));
      hi = std::max(off, std::min(c_.hi[a], c_.hi[b]));
    } else if (c_.side[a] != 0 || c_.side[b] != 0) {
      const std::uint32_t ref = c_.side[a] != 0 ? a : b;
      keep_side(ref, c_.side[ref]);
      if (dot(x - sp, sn) * side <= 0) return false;  // the midpoint is not on ref's side
    } else if (c_.surface[a] || c_.surface[b]) {
      if (c_.surface[a] && c_.surface[b]) return false;  // a chord across a crease
      const std::uint32_t ref = c_.surface[a] ? a : b;
      const double off = dot(x - c_.surface_point[ref], c_.surface_normal[ref]);
      if (std::fabs(off) < margin) return false;
      keep_side(ref, off > 0 ? 1 : -1);
    }
    push_constraint(x, surface, side, sp, sn, lo, hi);
    return true;
  }

  // A vertex on the hull of the mesh but on no box plane (a mesh whose domain is not the box,
  // or a vertex that ended up outside it): moving or removing it would change the domain, so
  // it stays.
  bool off_box_hull(std::uint32_t v) const { return off_hull_[v] != 0; }

  // The contraction of edge (keep, gone) into keep: the tets of `gone` (to `old`, their worst
  // key to old_min) and what replaces them (to `out`). Returns the worst new key, or -inf when
  // the contraction is not allowed (constraints, link condition) or no better than `bar`.
  double contraction_plan(std::uint32_t gone, std::uint32_t keep, double bar, double& old_min,
                          std::vector<std::uint32_t>& old, std::vector<Tet>& out) {
    if (off_box_hull(gone)) return -kNoTet;
    if (!c_.can_replace(gone, keep, Vec3{m_.point(keep)[0], m_.point(keep)[1], m_.point(keep)[2]})) return -kNoTet;
    old = m_.tets_of(gone);
    old_min = kNoTet;
    for (std::uint32_t t : old) old_min = std::min(old_min, q_[t]);
    bar = std::max(bar, old_min);
    out.clear();
    double worst = kNoTet;
    for (std::uint32_t t : old) {
      Tet n = m_.tet(t);
      if (std::find(n.begin(), n.end(), keep) != n.end()) continue;  // a tet of the edge: vanishes
      for (std::uint32_t& v : n)
        if (v == gone) v = keep;
      worst = std::min(worst, key(n));
      if (worst <= bar) return -kNoTet;
      out.push_back(n);
    }
    if (out.empty() || !link_condition(gone, keep)) return -kNoTet;
    return worst;
  }

  // The star of v as tets of the closed complex: v's tets, and for each of their hull faces
  // through v the virtual tet joining that face to a ghost vertex (kGhost) outside the mesh,
  // which makes the link of a vertex on the hull a closed surface like an interior vertex's.
  static constexpr std::uint32_t kGhost = 0xfffffffeu;
  void closed_star(std::uint32_t v, std::vector<Tet>& out) const {
    out.clear();
    for (std::uint32_t t : m_.tets_of(v)) {
      const Tet& q = m_.tet(t);
      out.push_back(q);
      for (int k = 0; k < 4; ++k)
        if (q[std::size_t(k)] != v && m_.neighbor(t, k) == MutableTets::kNone)
          out.push_back({q[std::size_t(kTetFace[k][0])], q[std::size_t(kTetFace[k][1])],
                         q[std::size_t(kTetFace[k][2])], kGhost});
    }
  }

  // Lk(a) & Lk(b) == Lk(ab) in the closed complex (closed_star): the vertices, edges and
  // triangles that both links hold are exactly those of the edge's link (its ring vertices and
  // ring edges). With the ghost vertex this is the condition for a vertex on the hull too
  // (Dey et al. 1999): the contraction then also keeps the hull a manifold surface.
  bool link_condition(std::uint32_t a, std::uint32_t b) {
    const auto sorted = [](std::uint32_t x, std::uint32_t y) {
      return x < y ? std::uint64_t(x) << 32 | y : std::uint64_t(y) << 32 | x;
    };
    // The vertices and edges of triangle o (the face of a tet opposite the link's vertex).
    const auto add_triangle = [&](std::vector<std::uint64_t>& link, const std::uint32_t* o) {
      for (int i = 0; i < 3; ++i) link.push_back(std::uint64_t(o[i]) << 32 | o[i]);
      link.push_back(sorted(o[0], o[1])), link.push_back(sorted(o[1], o[2])), link.push_back(sorted(o[0], o[2]));
    };
    link_a_.clear(), link_b_.clear(), link_ab_.clear();
    tri_a_.clear();
    closed_star(a, star_);
    for (const Tet& q : star_) {
      std::uint32_t o[3], n = 0;
      bool has_b = false;
      for (std::uint32_t v : q)
        if (v != a) o[n++] = v, has_b = has_b || v == b;
      if (has_b) {  // the edge's link: the other two corners and their edge
        std::uint32_t c = MutableTets::kNone, d = MutableTets::kNone;
        for (std::uint32_t v : o)
          if (v != b) (c == MutableTets::kNone ? c : d) = v;
        link_ab_.push_back(sorted(c, d));
        link_ab_.push_back(std::uint64_t(c) << 32 | c);
        link_ab_.push_back(std::uint64_t(d) << 32 | d);
        continue;
      }
      add_triangle(link_a_, o);
      std::sort(o, o + 3);
      tri_a_.push_back({o[0], o[1], o[2], 0});
    }
    closed_star(b, star_);
    for (const Tet& q : star_) {
      std::uint32_t o[3], n = 0;
      bool has_a = false;
      for (std::uint32_t v : q)
        if (v != b) o[n++] = v, has_a = has_a || v == a;
      if (has_a) continue;
      add_triangle(link_b_, o);
      std::sort(o, o + 3);
      if (std::find(tri_a_.begin(), tri_a_.end(), Tet{o[0], o[1], o[2], 0}) != tri_a_.end()) return false;
    }
    // A simplex of Lk(a) outside the edge's link that also is in Lk(b) breaks the condition
    // (the simplices of the edge's link are in both links by construction).
    for (auto* v : {&link_a_, &link_b_, &link_ab_}) {
      std::sort(v->begin(), v->end());
      v->erase(std::unique(v->begin(), v->end()), v->end());
    }
    std::size_t i = 0, j = 0;
    while (i < link_a_.size() && j < link_b_.size()) {
      if (link_a_[i] < link_b_[j]) {
        ++i;
      } else if (link_b_[j] < link_a_[i]) {
        ++j;
      } else {
        if (!std::binary_search(link_ab_.begin(), link_ab_.end(), link_a_[i])) return false;
        ++i, ++j;
      }
    }
    return true;
  }

  // A labelled mesh (its region per tet): an operation over tets of different labels would
  // move the interface between them, so none is tried (the tets of one operation share a label,
  // and the tets it makes inherit it).
  bool mixes(const std::vector<std::uint32_t>& tets) const {
    if (!m_.labelled() || tets.empty()) return false;
    const std::int32_t l = m_.label(tets.front());
    for (std::uint32_t t : tets)
      if (m_.label(t) != l) return true;
    return false;
  }

  void replace(const std::vector<std::uint32_t>& old_tets, const std::vector<Tet>& new_tets) {
    ++clock_;
    const std::int32_t label = old_tets.empty() ? 0 : m_.label(old_tets.front());
    for (std::uint32_t t : old_tets) {
      touch(m_.tet(t));
      m_.remove_tet(t);
      q_[t] = kNoTet;
    }
    for (const Tet& n : new_tets) {
      const std::uint32_t s = m_.add_tet(n, label);
      if (s >= q_.size()) q_.resize(s + 1, kNoTet), tried_.resize(s + 1, 0);
      q_[s] = key(n);
      tried_[s] = 0;
      touch(n);
    }
  }

  MutableTets& m_;
  MoveConstraints c_;  // a copy: inserted vertices get constraints too
  const ImproveParams& p_;
  const double target_, floor_;
  std::vector<double> q_;               // per slot; +inf for free slots
  std::vector<std::uint64_t> tried_;    // per slot: clock of the last failed attempt
  std::vector<std::uint64_t> changed_;  // per vertex
  std::vector<std::uint64_t> smoothed_at_;
  std::uint64_t clock_ = 1;
  std::size_t inputs_;  // vertices of the input mesh; later ids were inserted
  std::size_t inserted_ = 0;    // insertions kept (insert_on_longest_edge)
  std::size_t contracted_ = 0;  // contractions applied (each removes a vertex)
  std::vector<std::uint32_t> ring_, ring_tets_, old_;
  MutableTets::EdgeLinks links_;  // improve_topology's edge rings
  std::vector<std::uint32_t> colour_;  // per vertex, kNoColour outside smooth_all's colouring
  std::vector<std::uint64_t> link_a_, link_b_, link_ab_;
  std::vector<Tet> tri_a_;
  std::vector<Tet> star_;
  std::vector<std::uint8_t> off_hull_;  // per vertex: on the hull, on no box plane
  std::vector<Tet> plan_;
};

}  // namespace

Json ImproveResult::report() const {
  Json j = Json::object();
  j.set("initial_min_dihedral_deg", initial_min_dihedral_deg);
  j.set("initial_tets_below_30_deg", (unsigned long long)initial_below_30);
  j.set("initial_tets", (unsigned long long)initial_tets);
  Json cr = Json::object();
  cr.set("before", (unsigned long long)crossings.before);
  cr.set("removed", (unsigned long long)crossings.removed);
  cr.set("split", (unsigned long long)crossings.split);
  cr.set("after", (unsigned long long)crossings.after);
  cr.set("skipped_last_round", (unsigned long long)crossings.skipped);
  j.set("crossing_edges", cr);
  j.set("vertices", (unsigned long long)kept_vertices.size());
  j.set("tets", (unsigned long long)(passes.empty() ? initial_tets : passes.back().tets));
  Json ps = Json::array();
  for (const ImprovePass& p : passes) {
    Json o = Json::object();
    o.set("edge_removals", (unsigned long long)p.edge_removals);
    o.set("flips23", (unsigned long long)p.flips23);
    o.set("contractions", (unsigned long long)p.contractions);
    o.set("insertions", (unsigned long long)p.insertions);
    o.set("smoothed", (unsigned long long)p.smoothed);
    o.set("min_dihedral_deg", p.min_dihedral_deg);
    o.set("tets_below_30_deg", (unsigned long long)p.below_30);
    o.set("tets", (unsigned long long)p.tets);
    o.set("seconds", p.seconds);
    o.set("topology_seconds", p.topology_seconds);
    o.set("smoothing_seconds", p.smoothing_seconds);
    ps.push_back(o);
  }
  j.set("passes", ps);
  j.set("released_passes", (unsigned long long)released_passes);
  j.set("undone_passes", (unsigned long long)undone_passes);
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
  std::vector<std::array<std::uint32_t, 2>> crossing;
  if (params.conform) crossing = im.crossing_edges();
  for (int round = 0; round < 4 && params.conform; ++round) {
    const CrossingEdges c = im.conform(crossing);
    if (round == 0) r.crossings.before = c.before;
    r.crossings.removed += c.removed, r.crossings.split += c.split, r.crossings.after = c.after;
    r.crossings.skipped = c.skipped;
    if (c.removed + c.split == 0 || c.after == 0) break;
  }
  double last_min = r.initial_min_dihedral_deg;
  std::size_t last_below = r.initial_below_30;
  for (int pass = 0; pass < params.max_passes; ++pass) {
    const double t0 = wall_seconds();
    ImprovePass s;
    for (std::uint32_t t : im.bad_tets())
      if (im.bad(t)) im.improve_topology(t, s);
    const double t1 = wall_seconds();
    s.topology_seconds = t1 - t0;
    // Vertices of the bad tets, those of the worst tets first.
    std::vector<std::uint8_t> queued(m.num_vertices(), 0);
    std::vector<std::uint32_t> order;
    for (std::uint32_t t : im.bad_tets())
      for (std::uint32_t v : m.tet(t))
        if (!queued[v]) queued[v] = 1, order.push_back(v);
    s.smoothed += im.smooth_all(order);
    s.smoothing_seconds = wall_seconds() - t1;
    im.summary(s.min_dihedral_deg, s.below_30, s.tets);
    s.seconds = wall_seconds() - t0;
    r.passes.push_back(s);
    // Progress: the worst tet up by a hundredth of a degree, or 1% fewer tets below 30 deg
    // (a pass that moves the worst tet by 1e-4 deg is no reason for another; on Cranium the
    // first stage ran all 20 passes at 2.92 deg that way).
    const bool better = s.min_dihedral_deg > last_min + 0.01 || double(s.below_30) < 0.99 * double(last_below);
    last_min = s.min_dihedral_deg, last_below = s.below_30;
    if (!better) break;
  }
  const std::size_t inputs = mesh.num_points();
  mesh = m.to_tet_mesh(&r.kept_vertices);
  for (std::uint32_t& v : r.kept_vertices)
    if (v >= inputs) v = MutableTets::kNone;  // inserted by the removal
  return r;
}

ImproveResult remove_slivers(TetMesh& mesh, const Grid& grid, const CannyResult& edges, const ImproveParams& params,
                             const SurfaceTriangles* surface) {
  MoveConstraints c = move_constraints(mesh, grid, edges.position, edges.normal);
  hold_vertices_at(c, mesh, edges.creases);
  if (surface)
    c.patches = std::make_shared<const SurfacePatches>(surface_patches(edges.position, *surface));
  ImproveResult r = improve_mesh(mesh, c, params);
  const auto worst = [&] { return r.passes.empty() ? r.initial_min_dihedral_deg : r.passes.back().min_dihedral_deg; };
  // A later stage (header): improve_mesh on the tets below `target`, with the constraints of
  // the improved mesh minus the crossing test; its passes and vertex map composed into r's.
  const auto later_stage = [&](double target, bool keep_sides) {
    MoveConstraints cl = move_constraints(mesh, grid, edges.position, edges.normal);
    hold_vertices_at(cl, mesh, edges.creases);
    cl.edge_tree.reset();
    // The third stage (keep_sides off) slides on tangent planes again: its tets are the few the
    // patches left worst (head phantom, 0.5 x 0.5 x 2 mm, patch band 0: min dihedral 8.9 -> 11.2
    // deg, bone F 0.9526 -> 0.9525). Otherwise a vertex that slid on a patch keeps sliding on the same one
    // (where it is now need not be an edge point's place).
    cl.patches = keep_sides ? c.patches : nullptr;
    for (std::size_t v = 0; cl.patches && v < cl.size(); ++v) {
      const std::uint32_t k = r.kept_vertices[v];
      if (k == MutableTets::kNone || c.surface_id[k] == MoveConstraints::kNoPoint) continue;
      cl.surface[v] = 1, cl.side[v] = 0, cl.surface_id[v] = c.surface_id[k];
    }
    ImproveParams pl = params;
    pl.target_deg = target;
    pl.conform = false;
    pl.keep_sides = keep_sides;
    const ImproveResult rl = improve_mesh(mesh, cl, pl);
    r.passes.insert(r.passes.end(), rl.passes.begin(), rl.passes.end());
    r.released_passes += rl.passes.size();
    std::vector<std::uint32_t> kept(rl.kept_vertices.size());
    for (std::size_t i = 0; i < kept.size(); ++i) {
      const std::uint32_t k = rl.kept_vertices[i];
      kept[i] = k == MutableTets::kNone ? MutableTets::kNone : r.kept_vertices[k];
    }
    r.kept_vertices = std::move(kept);
  };
  // The second stage, repeated while it pays (header); the third, whose flips may add tets
  // crossing a surface, only after it.
  const auto below_30 = [&] { return r.passes.empty() ? r.initial_below_30 : r.passes.back().below_30; };
  // A run that leaves more tets below 30 deg and no better worst tet is undone (its operations
  // are chosen by the local max-min rule, which may trade one bad tet for several less bad):
  // the mesh and the result as before it, and the repetition ends.
  for (int stage = 0; stage < params.release_stages; ++stage) {
    if (!(params.release_below_deg > 0) || worst() >= params.release_below_deg) return r;
    const std::size_t before = below_30();
    const double worst_before = worst();
    TetMesh saved_mesh = mesh;
    ImproveResult saved = r;
    later_stage(params.release_below_deg, params.keep_sides);
    if (below_30() > before && !(worst() > worst_before)) {
      const std::size_t undone = r.passes.size() - saved.passes.size();
      mesh = std::move(saved_mesh);
      r = std::move(saved);
      r.undone_passes += undone;
      break;
    }
    if (double(below_30()) > (1 - params.release_gain) * double(before)) break;
  }
  if (params.sides_below_deg > 0 && worst() < params.sides_below_deg) later_stage(params.sides_below_deg, false);
  return r;
}

}  // namespace vseg
