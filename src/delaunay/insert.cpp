// Bowyer-Watson insertion of one vertex (insert_vertex): locate, cavity, fill.
//   locate_point  walk to the tet that contains the point;
//   find_cavity   the tets whose circumsphere contains it (breadth-first search);
//   fill_cavity   one new tet per boundary face of the cavity, joined to the point.
// The layout and the conflict rule are described in triangulation.hpp and docs/tet_mesh.md;
// bowyer_watson_reference.cpp is the same algorithm without the speed-ups.
#include <algorithm>
#include <atomic>
#include <cstring>

#include "core/target_clones.hpp"
#include "delaunay/predicates.hpp"
#include "delaunay/triangulation.hpp"
#include "delaunay/tick.hpp"
#include "delaunay/walk.hpp"

namespace vseg {

namespace {
// kOutEdge[f][j]: the two corners x, y other than f and j in the order that makes
// (x, y, f, j) an even permutation of (0, 1, 2, 3). Then (x, y, f) is face j seen from
// outside the tet (counter-clockwise), so the two positively oriented tets sharing a face
// through corner f's vertex run its edge x y in opposite directions.
constexpr std::uint8_t kOutEdge[4][4][2] = {
    {{0, 0}, {2, 3}, {3, 1}, {1, 2}},
    {{3, 2}, {0, 0}, {0, 3}, {2, 0}},
    {{1, 3}, {3, 0}, {0, 0}, {0, 1}},
    {{2, 1}, {0, 2}, {1, 0}, {0, 0}},
};
constexpr std::uint8_t kOther[4][3] = {{1, 2, 3}, {0, 2, 3}, {0, 1, 3}, {0, 1, 2}};  // corners != f
// kFace[f]: face f's corners (x, y, z) in the order that makes (x, y, z, f) an even
// permutation of (0, 1, 2, 3), so replacing corner f by a point and moving it last keeps
// the orientation.
constexpr std::uint8_t kFace[4][3] = {{1, 3, 2}, {0, 2, 3}, {0, 3, 1}, {0, 1, 2}};
constexpr std::uint32_t kLocal = 64;            // side of the dense edge table
constexpr std::uint8_t kGhostLocal = kLocal - 1;  // GHOST's local index
constexpr std::uint8_t kNoLocal = 0xff;         // vertex_local between insertions

// Cache hints: data needed a little later (read), or a line about to be written.
[[gnu::always_inline]] inline void prefetch_read(const void* p) { __builtin_prefetch(p, 0); }
[[gnu::always_inline]] inline void prefetch_write(const void* p) { __builtin_prefetch(p, 1); }

// The phase counters of insert_vertex: lap(phase) adds the ticks since the last lap.
enum Phase : int { kLocate = 0, kCavity = 1, kFill = 2 };
class PhaseClock {
 public:
  explicit PhaseClock(std::uint64_t* cycles) : cycles_(cycles), last_(tick()) {}
  void lap(Phase phase) {
    const std::uint64_t now = tick();
    cycles_[phase] += now - last_;
    last_ = now;
  }

 private:
  std::uint64_t* cycles_;
  std::uint64_t last_;
};
}  // namespace

// Inlined into find_cavity, so that each of its clones (below) has its own copy.
[[gnu::always_inline]] inline bool Triangulation::conflict(TetId t, VertexId q) const {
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
  // insphere_sos, with the perturbation ids read only when the filter fails.
  double det;
  if (detail::insphere_stage_a(a, b, c, d, p, det)) return det < 0;  // insphere = -det
  const std::uint32_t ids[5] = {sos(tv[0]), sos(tv[1]), sos(tv[2]), sos(tv[3]), sos(q)};
  return detail::insphere_sos_adapt(a, b, c, d, p, ids) > 0;
}

bool Triangulation::in_conflict(TetId t, VertexId q) const { return conflict(t, q); }

// Visibility walk: from tet t, cross a face whose plane separates t from p (orient3d of the
// face with p in place of the opposite corner is negative); the first face tried is random
// (stochastic walk: no cycles), the face just crossed is not tried. Ends in the finite tet
// whose closure contains p, or in the ghost tet behind the first hull face that p sees
// strictly from outside. In a parallel round the walk gives up (NO_TET) on entering a tet
// that w does not own.
VSEG_CLONES_AVX2
TetId Triangulation::locate_point(Inserter& w, const double* p, TetId t) {
  std::uint32_t entry = 4;  // the face we came through (none at the start)
  std::uint64_t steps = 0;
  for (;;) {
    ++steps;
    const FaceRef next = detail::walk_step(*this, t, entry, p, w.rng);
    if (next == ~FaceRef(0)) break;
    t = next >> 2;
    entry = next & 3u;
    if (!owns(w, t)) {  // give up; w.last_tet stays (the tet before, next to the other
      t = NO_TET;       // slab, is a worse start for the next walk: more deferrals)
      break;
    }
    if (is_ghost(t)) break;
  }
  w.walk_steps += steps;
  return t;
}

// Moves w.stamp_base on to two values that no tet carries: w.stamp_base ("in the cavity")
// and w.stamp_base + 1 ("tested, outside"). Sequential insertion forgets all marks when the
// values would wrap; a parallel round makes room for its threads' values beforehand.
inline void Triangulation::fresh_marks(Inserter& w) {
  if (w.owns_all && w.stamp_base >= 0xfffffff0u) {
    std::fill(stamp.begin(), stamp.end(), 0u);
    w.stamp_base = 0;
  }
  w.stamp_base += w.stamp_step;
}

// Prefetches the marks and corners of the neighbours of the queued tet `entry` (4 t + face):
// the cavity search reads them when that tet's turn comes, and at a million points those
// loads miss the cache on most visits. Issued one tet ahead, about one memory latency of
// work (paper/delaunay_measurements.md).
[[gnu::always_inline]] inline void Triangulation::prefetch_neighbours(FaceRef entry) const {
  const FaceRef* na = &tet_adj[entry & ~3u];
  for (std::uint32_t k = 0; k < 4; ++k) {
    prefetch_read(&stamp[na[k] >> 2]);
    prefetch_read(&tet_v[na[k] & ~3u]);
  }
}

// Breadth-first search of the conflict region from `start` (which is in conflict). Fills
// w.cavity with the tets to delete and w.boundary with one record per boundary face.
// Returns false, having changed nothing but stamps, when a tet in conflict is not w's.
// The queue holds each tet as the face through which it was reached (4 t + g), so the
// search skips that face, whose neighbour is known to be in the cavity: a third of the
// "already in the cavity" outcomes, the least predictable branch here. fill_cavity turns
// the entries back into tet ids.
VSEG_CLONES_AVX2  // core/target_clones.hpp
bool Triangulation::find_cavity(Inserter& w, VertexId v, TetId start) {
  fresh_marks(w);
  const std::uint32_t in = w.stamp_base, out = w.stamp_base + 1;
  auto& cavity = w.cavity;
  auto& boundary = w.boundary;
  cavity.clear();
  boundary.clear();
  if (!owns(w, start)) return false;
  // Face f of cavity tet t: queue the tet across it if in conflict, else record a boundary
  // face. False when that tet is in conflict but not w's.
  auto visit = [&](TetId t, std::uint32_t f) __attribute__((always_inline)) {
    const FaceRef r = tet_adj[4 * std::size_t(t) + f];
    const TetId n = r >> 2;
    const std::uint32_t s = stamp[n];
    if (s == in) return true;
    if (s != out) {
      if (conflict(n, v)) {
        if (!owns(w, n)) return false;
        stamp[n] = in;
        prefetch_read(&tet_adj[4 * std::size_t(n)]);  // read when n's turn comes
        cavity.push_back(r);
        return true;
      }
      stamp[n] = out;
    }
    prefetch_write(&tet_adj[r]);  // fill_cavity writes the back-link
    BoundaryFace b;
    std::memcpy(b.v, &tet_v[4 * std::size_t(t)], sizeof b.v);
    b.outside = r;
    b.f = f;
    boundary.push_back(b);
    return true;
  };
  stamp[start] = in;
  cavity.push_back(4 * start);
  for (std::uint32_t f = 0; f < 4; ++f)
    if (!visit(start, f)) return false;
  for (std::size_t i = 1; i < cavity.size(); ++i) {
    const FaceRef e = cavity[i];
    if (i + 1 < cavity.size()) prefetch_neighbours(cavity[i + 1]);
    for (std::uint32_t k = 1; k < 4; ++k)
      if (!visit(e >> 2, (e + k) & 3u)) return false;
  }
  w.cavity_tets += cavity.size();
  return true;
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

// The slot supply of a parallel round. A thread may not grow the shared arrays, so before
// fill_cavity it makes sure it holds the slots the fill needs beyond the cavity's own: its
// free list, then chunks claimed from the round's pre-sized slot range with one atomic
// counter. False when that range is used up (the point is deferred).
[[gnu::always_inline]] inline bool Triangulation::reserve_fill_slots(Inserter& w) {
  const std::size_t nb = w.boundary.size(), nc = w.cavity.size();
  return w.supply == nullptr || nb <= nc || reserve_slots(w, nb - nc);
}

bool Triangulation::reserve_slots(Inserter& w, std::size_t n) {
  constexpr TetId kChunk = 512;
  while (w.free.size() + (w.chunk_end - w.chunk_next) < n) {
    const TetId c = w.supply->fetch_add(kChunk, std::memory_order_relaxed);
    if (c >= w.supply_end || w.supply_end - c < kChunk) {
      w.exhausted = true;
      return false;
    }
    for (TetId t = w.chunk_next; t < w.chunk_end; ++t) {  // keep the rest
      tet_v[4 * std::size_t(t)] = DEAD;
      w.free.push_back(t);
    }
    w.chunk_next = c;
    w.chunk_end = c + kChunk;
  }
  return true;
}

// The slots of the new tets, in w.cavity[0, #boundary): the cavity's own (find_cavity's
// entries 4 t + face turned back into tets), then free ones, then new ones (parallel: from
// the thread's chunk, which reserve_fill_slots sized; sequential: appended to the arrays).
// A cavity with more tets than boundary faces frees the surplus. A thread reuses only the
// slots it freed.
[[gnu::always_inline]] inline void Triangulation::take_fill_slots(Inserter& w) {
  auto& cavity = w.cavity;
  const std::size_t nb = w.boundary.size(), nc = cavity.size();
  const bool parallel = w.supply != nullptr;
  auto& free_list = parallel ? w.free : free_tets;
  for (std::size_t i = 0; i < nc; ++i) cavity[i] >>= 2;
  for (std::size_t i = nb; i < nc; ++i) {
    tet_v[4 * std::size_t(cavity[i])] = DEAD;
    free_list.push_back(cavity[i]);
  }
  std::size_t more = nb > nc ? nb - nc : 0;
  for (; more > 0 && !free_list.empty(); --more) {
    cavity.push_back(free_list.back());
    free_list.pop_back();
  }
  if (more > 0 && parallel) {
    for (; more > 0; --more) cavity.push_back(w.chunk_next++);
  } else if (more > 0) {
    const TetId grown = TetId(num_slots());
    tet_v.resize(tet_v.size() + 4 * more);
    tet_adj.resize(tet_adj.size() + 4 * more);
    stamp.resize(stamp.size() + more, 0u);
    for (std::size_t k = 0; k < more; ++k) cavity.push_back(grown + TetId(k));
  }
}

// One new tet per boundary face (cavity tets reused first). vertex_tet is not maintained
// here (it cost time on every insertion); insert_ids rebuilds it once per batch.
//
// Layout of a new tet: the boundary face x y z (kFace order) and the new vertex v last,
// (x, y, z, v), which has the cavity tet's orientation; when the face is on the hull side
// (x, y, GHOST), (y, x, v, GHOST) keeps GHOST at corner 3. Every face of a new tet but the
// boundary face contains v and one boundary edge, and the new tet across it is the other
// new tet on that edge. Every boundary edge is run along once in each direction by the new
// faces through it (the boundary is a closed oriented surface), so a table indexed by
// directed edge links them: the face running x -> y is filed at [x][y] and finds its
// neighbour at [y][x]. Vertices are given small local indices (vertex_local) so the table
// is a dense kLocal x kLocal array: no hashing, no probing and no branch on whether an edge
// was seen before (a hashed one-pass version spent much of the insertion time here, mostly
// in mispredicted branches), and with v in a fixed corner the indices are constants.
// A cavity with more than kGhostLocal - 3 distinct corners takes the sorted fallback: rare
// on ordinary input (how rare: paper/delaunay_measurements.md), but the centre of points on
// a sphere, for one, has them all.
TetId Triangulation::fill_cavity(Inserter& w, VertexId v) {
  take_fill_slots(w);
  const auto& cavity = w.cavity;
  const auto& boundary = w.boundary;
  const std::size_t nb = boundary.size();

  auto& table = w.edge_face;
  if (table.empty()) {
    table.resize(kLocal * kLocal);
    w.local_vertex.resize(kLocal);
  }
  if (w.half_edges.size() < 3 * nb) w.half_edges.resize(3 * nb);  // grow only: no refill
  VertexId* local = w.local_vertex.data();  // local index -> vertex, to clear the marks
  HalfEdge* const half = w.half_edges.data();
  HalfEdge* h = half;
  std::uint32_t count = 0;  // distinct corners so far: local indices 0 .. count - 1
  // A corner's local index, given on first sight (branch-free).
  auto local_of = [&](VertexId u) -> std::uint32_t {
    const std::uint32_t seen = vertex_local[u];
    const std::uint32_t m = std::min(seen, count);  // kNoLocal > count > any index given
    vertex_local[u] = std::uint8_t(m);
    local[count] = u;
    count += seen == kNoLocal;
    return m;
  };
  auto file = [&](std::uint32_t from, std::uint32_t to, FaceRef face) {
    table[from * kLocal + to] = face;
    *h++ = HalfEdge{face, std::uint16_t(to * kLocal + from)};
  };
  bool dense = true;
  TetId last_finite = NO_TET;
  for (std::size_t i = 0; i < nb; ++i) {
    const BoundaryFace& b = boundary[i];
    const TetId t = cavity[i];
    const FaceRef t4 = 4 * t;
    VertexId* tv = &tet_v[t4];
    const std::uint8_t* c = kFace[b.f];
    VertexId x = b.v[c[0]], y = b.v[c[1]], z = b.v[c[2]];
    dense = dense && count <= kGhostLocal - 3;  // room for this face's corners
    if (x != GHOST && y != GHOST && z != GHOST) [[likely]] {
      tv[0] = x, tv[1] = y, tv[2] = z, tv[3] = v;
      tet_adj[t4 + 3] = b.outside;
      tet_adj[b.outside] = t4 + 3;
      last_finite = t;
      if (dense) {  // faces 0, 1, 2 run the boundary edges z -> y, x -> z, y -> x
        const std::uint32_t lx = local_of(x), ly = local_of(y), lz = local_of(z);
        file(lz, ly, t4 + 0);
        file(lx, lz, t4 + 1);
        file(ly, lx, t4 + 2);
      }
    } else {
      if (x == GHOST) x = y, y = z;  // rotate the face (x, y, GHOST)
      else if (y == GHOST) y = x, x = z;
      tv[0] = y, tv[1] = x, tv[2] = v, tv[3] = GHOST;
      tet_adj[t4 + 2] = b.outside;
      tet_adj[b.outside] = t4 + 2;
      if (dense) {  // faces 0, 1, 3 run x -> GHOST, GHOST -> y, y -> x
        const std::uint32_t lx = local_of(x), ly = local_of(y);
        file(lx, kGhostLocal, t4 + 0);
        file(kGhostLocal, ly, t4 + 1);
        file(ly, lx, t4 + 3);
      }
    }
  }
  if (dense) {
    for (const HalfEdge* e = half; e != h; ++e) tet_adj[e->face] = table[e->reverse];
  } else {
    link_sorted(w);
    ++w.large_cavities;
  }
  for (std::uint32_t k = 0; k < count; ++k) vertex_local[local[k]] = kNoLocal;
  return last_finite;
}

// The fallback of fill_cavity for cavities with many corners: the new faces through the
// new vertex keyed by their boundary edge in vertex ids; sorted, the two faces through
// each edge are next to each other.
void Triangulation::link_sorted(Inserter& w) {
  const std::size_t nb = w.boundary.size();
  std::vector<std::pair<std::uint64_t, FaceRef>> keyed;
  keyed.reserve(3 * nb);
  for (std::size_t i = 0; i < nb; ++i) {
    const TetId t = w.cavity[i];
    const VertexId* tv = &tet_v[4 * std::size_t(t)];
    const std::uint32_t f = tv[3] == GHOST ? 2 : 3;  // the new vertex's corner
    for (std::uint32_t k = 0; k < 3; ++k) {
      const std::uint32_t j = kOther[f][k];
      const VertexId x = tv[kOutEdge[f][j][0]], y = tv[kOutEdge[f][j][1]];
      keyed.push_back({(std::uint64_t(std::min(x, y)) << 32) | std::max(x, y), 4 * t + j});
    }
  }
  std::sort(keyed.begin(), keyed.end());
  for (std::size_t i = 0; i + 1 < keyed.size(); i += 2) {
    tet_adj[keyed[i].second] = keyed[i + 1].second;
    tet_adj[keyed[i + 1].second] = keyed[i].second;
  }
}

// p equals a vertex only if that vertex is a corner of the closed finite tet containing p.
[[gnu::always_inline]] inline bool Triangulation::corner_at(TetId t, const double* p, VertexId& u) const {
  if (is_ghost(t)) return false;
  for (int k = 0; k < 4; ++k) {
    const VertexId c = tet_v[4 * std::size_t(t) + k];
    const double* q = point(c);
    if (q[0] == p[0] && q[1] == p[1] && q[2] == p[2]) {
      u = c;
      return true;
    }
  }
  return false;
}

// The walk starts from the last tet w created, close to p in insertion order. Sequential
// insertion falls back on any live finite tet; a thread without an owned start defers.
[[gnu::always_inline]] inline TetId Triangulation::locate(Inserter& w, const double* p) {
  TetId start = w.last_tet;
  if (w.owns_all && (start == NO_TET || !is_live(start) || is_ghost(start))) start = live_finite_tet(start);
  return start == NO_TET ? NO_TET : locate_point(w, p, start);
}

Triangulation::InsertResult Triangulation::insert_vertex(Inserter& w, VertexId v) {
  PhaseClock clock(w.cycles);
  const double* p = point(v);
  // 1. Locate the tet containing p (a ghost tet when p is outside the hull).
  const TetId t = locate(w, p);
  clock.lap(kLocate);
  if (t == NO_TET) return {InsertOutcome::deferred, 0};
  VertexId existing;
  if (corner_at(t, p, existing)) {
    w.last_tet = t;
    return {InsertOutcome::duplicate, existing};
  }
  // 2. The cavity: every tet whose circumsphere contains p.
  const bool owned = find_cavity(w, v, t);
  clock.lap(kCavity);
  if (!owned || !reserve_fill_slots(w)) return {InsertOutcome::deferred, 0};
  // 3. Fill it: p joined to each boundary face.
  const TetId created = fill_cavity(w, v);
  if (created != NO_TET) w.last_tet = created;
  clock.lap(kFill);
  ++w.inserted;
  return {InsertOutcome::inserted, 0};
}

void Triangulation::insert_one(VertexId v, std::vector<Duplicate>& dups) {
  const InsertResult r = insert_vertex(seq_, v);
  if (r.outcome == InsertOutcome::duplicate) dups.push_back({0, v, r.existing});
}

}  // namespace vseg
