// Bowyer-Watson insertion of one vertex: locate_point, find_cavity, fill_cavity.
// The layout and the conflict rule are described in triangulation.hpp and docs/tet_mesh.md.
#include <algorithm>
#include <cstring>

#include "delaunay/predicates.hpp"
#include "delaunay/triangulation.hpp"
#include "delaunay/tick.hpp"

namespace vseg {

namespace {
inline std::uint32_t xorshift(std::uint32_t& s) {
  s ^= s << 13;
  s ^= s >> 17;
  s ^= s << 5;
  return s;
}
// kEdgeCorners[f][j]: the two corners of a tet other than f and j (f != j).
constexpr std::uint32_t kEdgeCorners[4][4][2] = {
    {{0, 0}, {2, 3}, {1, 3}, {1, 2}},
    {{2, 3}, {0, 0}, {0, 3}, {0, 2}},
    {{1, 3}, {0, 3}, {0, 0}, {0, 1}},
    {{1, 2}, {0, 2}, {0, 1}, {0, 0}},
};
}  // namespace

bool Triangulation::in_conflict(TetId t, VertexId q) const {
  const VertexId* tv = &tet_v[4 * std::size_t(t)];
  const double* p = point(q);
  if (tv[3] == GHOST) {
    // Ghost tet (a, b, c, G): the half-space above a b c, closed on the plane by the
    // circumsphere of the finite tet behind a b c (the limit of spheres through a b c).
    const double o = orient3d(point(tv[0]), point(tv[1]), point(tv[2]), p);
    if (o != 0) return o > 0;
    t = tet_adj[4 * std::size_t(t) + 3] >> 2;
    tv = &tet_v[4 * std::size_t(t)];
  }
  const double* a = point(tv[0]);
  const double* b = point(tv[1]);
  const double* c = point(tv[2]);
  const double* d = point(tv[3]);
  const double s = insphere(a, b, c, d, p);
  if (s != 0) return s > 0;
  return insphere_sos_zero(a, b, c, d, p, sos(tv[0]), sos(tv[1]), sos(tv[2]), sos(tv[3]), sos(q)) > 0;
}

// Visibility walk: from tet t, cross a face whose plane separates t from p (orient3d of the
// face with p in place of the opposite corner is negative); the first face tried is random
// (stochastic walk: no cycles). Ends in the finite tet whose closure contains p, or in the
// ghost tet behind the first hull face that p sees strictly from outside.
TetId Triangulation::locate_point(const double* p, TetId t) {
  TetId prev = NO_TET;
  std::uint64_t steps = 0;
  for (;;) {
    ++steps;
    const VertexId* tv = &tet_v[4 * std::size_t(t)];
    const double* q[4] = {point(tv[0]), point(tv[1]), point(tv[2]), point(tv[3])};
    const std::uint32_t first = xorshift(rng_) & 3u;
    TetId next = NO_TET;
    for (std::uint32_t k = 0; k < 4; ++k) {
      const std::uint32_t f = (first + k) & 3u;
      const TetId n = tet_adj[4 * std::size_t(t) + f] >> 2;
      if (n == prev) continue;  // p is strictly on our side of the face we came through
      const double* save = q[f];
      q[f] = p;
      const double o = orient3d(q[0], q[1], q[2], q[3]);
      q[f] = save;
      if (o < 0) {
        next = n;
        break;
      }
    }
    if (next == NO_TET) break;
    prev = t;
    t = next;
    if (is_ghost(t)) break;
  }
  times.walk_steps += steps;
  return t;
}

// Breadth-first search of the conflict region from `start` (which is in conflict). Fills
// cavity_ with the tets to delete and boundary_ with one record per boundary face.
void Triangulation::find_cavity(VertexId v, TetId start) {
  if (stamp_base_ >= 0xfffffff0u) {  // wrap: forget all marks
    std::fill(stamp.begin(), stamp.end(), 0u);
    stamp_base_ = 0;
  }
  stamp_base_ += 2;
  const std::uint32_t in = stamp_base_, out = stamp_base_ + 1;
  cavity_.clear();
  boundary_.clear();
  stamp[start] = in;
  cavity_.push_back(start);
  for (std::size_t i = 0; i < cavity_.size(); ++i) {
    const TetId t = cavity_[i];
    for (std::uint32_t f = 0; f < 4; ++f) {
      const FaceRef r = tet_adj[4 * std::size_t(t) + f];
      const TetId n = r >> 2;
      const std::uint32_t s = stamp[n];
      if (s == in) continue;
      if (s != out) {
        if (in_conflict(n, v)) {
          stamp[n] = in;
          cavity_.push_back(n);
          continue;
        }
        stamp[n] = out;
      }
      BoundaryFace b;
      std::memcpy(b.v, &tet_v[4 * std::size_t(t)], sizeof b.v);
      b.v[f] = v;
      b.outside = r;
      b.f = f;
      boundary_.push_back(b);
    }
  }
  times.cavity_tets += cavity_.size();
}

TetId Triangulation::new_tet() {
  if (!free_tets.empty()) {
    const TetId t = free_tets.back();
    free_tets.pop_back();
    return t;
  }
  const TetId t = TetId(tet_v.size() / 4);
  tet_v.resize(tet_v.size() + 4);
  tet_adj.resize(tet_adj.size() + 4);
  stamp.push_back(0);
  return t;
}

// One new tet per boundary face (cavity tets reused first). vertex_tet is not maintained
// here (-8% of the insertion time); insert_ids rebuilds it once per batch. Face b.f of the new tet is the
// boundary face; each other face j contains v and the edge of the boundary face formed by
// the corners other than j and b.f; the two new tets sharing that edge are neighbours.
TetId Triangulation::fill_cavity(VertexId) {
  const std::size_t nb = boundary_.size(), nc = cavity_.size();
  for (std::size_t i = nb; i < nc; ++i) {  // the cavity shrank: free the surplus
    tet_v[4 * std::size_t(cavity_[i])] = DEAD;
    free_tets.push_back(cavity_[i]);
  }
  // Edge table: open addressing, >= 4x the 3 nb / 2 keys, emptied by a generation bump.
  std::size_t size = 64;
  while (size < 6 * nb) size *= 2;
  if (edge_table_.size() < size) edge_table_.assign(size, EdgeSlot{0, 0, 0});
  size = edge_table_.size();
  if (++edge_gen_ == 0) {
    for (auto& e : edge_table_) e.gen = 0;
    edge_gen_ = 1;
  }
  const std::uint32_t gen = edge_gen_;
  const int shift = 64 - __builtin_ctzll(size);
  TetId last_finite = NO_TET;
  for (std::size_t i = 0; i < nb; ++i) {
    const BoundaryFace& b = boundary_[i];
    const TetId t = i < nc ? cavity_[i] : new_tet();
    VertexId* tv = &tet_v[4 * std::size_t(t)];
    std::memcpy(tv, b.v, sizeof b.v);
    FaceRef* ta = &tet_adj[4 * std::size_t(t)];
    ta[b.f] = b.outside;
    tet_adj[b.outside] = 4 * t + b.f;
    for (std::uint32_t j = 0; j < 4; ++j) {
      if (j == b.f) continue;
      const std::uint32_t* e = kEdgeCorners[b.f][j];  // the two corners other than j, b.f
      VertexId e0 = tv[e[0]], e1 = tv[e[1]];
      if (e1 < e0) std::swap(e0, e1);  // GHOST, the largest id, sorts last
      const std::uint64_t key = (std::uint64_t(e0) << 32) | e1;
      std::size_t h = std::size_t((key * 0x9e3779b97f4a7c15ULL) >> shift);
      for (;; h = (h + 1) & (size - 1)) {
        EdgeSlot& s = edge_table_[h];
        if (s.gen != gen) {  // empty: first of the pair
          s = EdgeSlot{key, 4 * t + j, gen};
          break;
        }
        if (s.key == key) {  // second of the pair: link both ways
          ta[j] = s.ref;
          tet_adj[s.ref] = 4 * t + j;
          s.key = ~std::uint64_t(0);  // keep the probe chain, never matches again
          break;
        }
      }
    }
    if (tv[3] != GHOST) last_finite = t;
  }
  return last_finite;
}

VertexId Triangulation::insert_vertex(VertexId v) {
  std::uint64_t c0 = tick();
  TetId start = last_tet_;
  if (start == NO_TET || !is_live(start) || is_ghost(start)) start = live_finite_tet();
  const double* p = point(v);
  const TetId t = locate_point(p, start);
  std::uint64_t c1 = tick();
  cycles_[0] += c1 - c0;
  if (!is_ghost(t)) {
    // p lies in the closed tet t; if p equals a vertex, that vertex is a corner of t.
    for (int k = 0; k < 4; ++k) {
      const VertexId u = tet_v[4 * std::size_t(t) + k];
      const double* q = point(u);
      if (q[0] == p[0] && q[1] == p[1] && q[2] == p[2]) {
        last_tet_ = t;
        return u;
      }
    }
  }
  find_cavity(v, t);
  std::uint64_t c2 = tick();
  cycles_[1] += c2 - c1;
  const TetId nt = fill_cavity(v);
  if (nt != NO_TET) last_tet_ = nt;
  cycles_[2] += tick() - c2;
  ++times.inserted;
  return GHOST;
}

}  // namespace vseg
