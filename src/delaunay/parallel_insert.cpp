// Parallel Bowyer-Watson insertion of one BRIO round by T threads (slab partitioning).
//
// The round's points are split at the T-quantiles of their coordinate along the longest
// axis of their bounding box: slab k holds lo_k <= c < hi_k. Thread k inserts the points of
// slab k, in their Hilbert order, into the shared triangulation, under one rule:
//
//   thread k modifies only tets it OWNS: tets whose finite corners all lie in slab k.
//
// Its walk gives up on entering a tet it does not own, and so does its cavity search on
// meeting a tet in conflict that it does not own; the point is then deferred (nothing has
// been changed but stamps) and inserted after the round by one thread. Why this is safe
// without locks: a tet owned by k has no corner outside slab k, so a tet that has a corner
// in slab k is never owned, hence never written, by another thread. Everything thread k
// reads is such a tet: the tets it owns, their neighbours (they share a face, i.e. at least
// two finite corners, with an owned tet), and for a ghost neighbour (a, b, c, G) the finite
// tet behind a b c (which shares those corners). The only writes outside its own tets are
// the back-links tet_adj[r] of faces r on its cavity boundary, and those faces have three
// (or, with G, two) corners in slab k, so no other thread reads or writes them. Two threads'
// cavities are thus disjoint and not even adjacent, every insertion is an ordinary Bowyer-
// Watson step on a consistent triangulation, and the result is the Delaunay triangulation
// of the points (unique under the simulation of simplicity: the same tet set as one thread).
//
// The deferred points, which lie near the cuts, get a second parallel pass with slabs
// across another axis; the few deferred again (near where the cuts cross) go in by one
// thread.
//
// Shared state is split per thread: scratch arrays, stamps (thread k uses the values
// base + 2k + 2T i, so the marks of two threads never collide), the random walk seed, free
// slots (a thread reuses only slots it freed), and new slots (taken in chunks from a range
// pre-sized before the round with one atomic counter; a thread whose chunk request fails
// defers the rest of its points).
#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>

#include "core/report.hpp"
#include "delaunay/triangulation.hpp"

namespace vseg {

namespace {
constexpr std::size_t kSecondPass = 4096;  // fewer deferred points: one thread
}  // namespace

// A start tet for w's walks: the owned finite tet containing a point of w's slab near its
// middle `mid` along the cut axis (the slab's first points along the curve often lie on
// its boundary), else one of its first points'. NO_TET if none is owned (w defers then).
TetId Triangulation::slab_start(const Inserter& w, const std::vector<VertexId>& mine, double mid) {
  std::vector<VertexId> tries(mine.begin(), mine.begin() + std::ptrdiff_t(std::min<std::size_t>(mine.size(), 16)));
  if (!mine.empty())
    tries.insert(tries.begin(), *std::min_element(mine.begin(), mine.end(), [&](VertexId x, VertexId y) {
      return std::fabs(point(x)[w.axis] - mid) < std::fabs(point(y)[w.axis] - mid);
    }));
  for (VertexId v : tries) {
    const TetId t = locate_point(seq_, point(v), live_finite_tet(seq_.last_tet));
    if (t != NO_TET && !is_ghost(t)) {
      seq_.last_tet = t;
      if (owns(w, t)) return t;
    }
  }
  return NO_TET;
}

// One thread's share of a round: its slab's points in order; the ones it may not insert
// go to `deferred`, duplicates to `found`. Once the slot supply is used up, the rest is
// deferred.
void Triangulation::insert_slab(Inserter& w, const std::vector<VertexId>& mine, std::vector<VertexId>& deferred,
                                std::vector<Duplicate>& found) {
  for (VertexId v : mine) {
    if (vertex_tet[v] != NO_TET) continue;  // a corner of the initial tet
    const InsertResult r = w.exhausted ? InsertResult{InsertOutcome::deferred, 0} : insert_vertex(w, v);
    if (r.outcome == InsertOutcome::deferred) deferred.push_back(v);
    if (r.outcome == InsertOutcome::duplicate) found.push_back({0, v, r.existing});
  }
}

// After a round: the threads' unused slots (chunk remainders, free lists) go to free_tets,
// the arrays shrink to the chunks granted out of [base, supply_end) (top: the counter's
// final value), and the sequential inserter takes stamps past every thread's.
void Triangulation::close_slot_supply(TetId base, TetId top, TetId supply_end) {
  const TetId granted = TetId(base + 512 * std::min<std::size_t>((top - base) / 512, (supply_end - base) / 512));
  std::uint32_t max_stamp = seq_.stamp_base;
  for (Inserter& w : workers_) {
    for (TetId t = w.chunk_next; t < w.chunk_end; ++t) {
      tet_v[4 * std::size_t(t)] = DEAD;
      free_tets.push_back(t);
    }
    free_tets.insert(free_tets.end(), w.free.begin(), w.free.end());
    w.free.clear();
    w.chunk_next = w.chunk_end = 0;
    w.supply = nullptr;
    max_stamp = std::max(max_stamp, w.stamp_base + 1);
  }
  tet_v.resize(4 * std::size_t(granted));
  tet_adj.resize(4 * std::size_t(granted));
  stamp.resize(granted);
  seq_.stamp_base = max_stamp;
  if (workers_[0].last_tet != NO_TET) seq_.last_tet = workers_[0].last_tet;
}

void Triangulation::insert_round_parallel(const VertexId* ids, std::size_t n, int threads,
                                          std::vector<Duplicate>& dups, int skip_axis) {
  const int T = threads;
  const std::size_t base = num_slots();
  const std::size_t extra = std::size_t(7.0 * double(n)) + 4096 * std::size_t(T);
  if (base + extra >= (std::size_t(1) << 30)) {  // FaceRef range: insert sequentially
    for (std::size_t k = 0; k < n; ++k)
      if (vertex_tet[ids[k]] == NO_TET) insert_one(ids[k], dups);
    return;
  }
  const double t_setup = wall_seconds();
  // Slabs along the longest axis of the round's bounding box, split at the quantiles.
  double lo[3], hi[3];
  for (int c = 0; c < 3; ++c) {
    lo[c] = std::numeric_limits<double>::infinity();
    hi[c] = -lo[c];
  }
  for (std::size_t k = 0; k < n; ++k)
    for (int c = 0; c < 3; ++c) {
      lo[c] = std::min(lo[c], point(ids[k])[c]);
      hi[c] = std::max(hi[c], point(ids[k])[c]);
    }
  int axis = skip_axis == 0 ? 1 : 0;
  for (int c = 0; c < 3; ++c)
    if (c != skip_axis && hi[c] - lo[c] > hi[axis] - lo[axis]) axis = c;
  std::vector<double> coord(n);
  for (std::size_t k = 0; k < n; ++k) coord[k] = point(ids[k])[axis];
  std::vector<double> split(std::size_t(T) + 1);
  split[0] = -std::numeric_limits<double>::infinity();
  split[std::size_t(T)] = std::numeric_limits<double>::infinity();
  for (int k = 1; k < T; ++k) {
    auto q = coord.begin() + std::ptrdiff_t(n * std::size_t(k) / std::size_t(T));
    std::nth_element(coord.begin(), q, coord.end());
    split[std::size_t(k)] = *q;
  }
  std::sort(split.begin(), split.end());
  const std::size_t nt = std::size_t(T);
  std::vector<std::vector<VertexId>> list(nt), deferred(nt);
  std::vector<std::vector<Duplicate>> found(nt);
  for (std::size_t k = 0; k < n; ++k) {
    const double c = point(ids[k])[axis];
    const std::size_t s = std::size_t(std::upper_bound(split.begin() + 1, split.end() - 1, c) - (split.begin() + 1));
    list[s].push_back(ids[k]);
  }

  // The slot supply (a range of slots past the arrays' end, claimed in chunks through one
  // atomic counter) and the stamp ranges.
  tet_v.resize(4 * (base + extra));
  tet_adj.resize(4 * (base + extra));
  stamp.resize(base + extra, 0u);
  std::atomic<TetId> supply{TetId(base)};
  const TetId supply_end = TetId(base + extra);
  std::uint32_t stamp0 = seq_.stamp_base;
  if (double(stamp0) + 2.0 * T * (double(n) + 2) > double(0xfffffff0u)) {
    std::fill(stamp.begin(), stamp.end(), 0u);
    stamp0 = 0;
  }
  workers_.resize(std::size_t(T));
  for (int k = 0; k < T; ++k) {
    Inserter& w = workers_[std::size_t(k)];
    w.owns_all = false;
    w.axis = axis;
    w.lo = split[std::size_t(k)];
    w.hi = split[std::size_t(k) + 1];
    w.stamp_base = stamp0 + 2 * std::uint32_t(k);
    w.stamp_step = 2 * std::uint32_t(T);
    w.rng = 0x9e3779b9u + 0x632be5abu * std::uint32_t(k + 1);
    w.supply = &supply;
    w.supply_end = supply_end;
    w.exhausted = false;
    w.chunk_next = w.chunk_end = 0;
    w.free.clear();
    const double mid = 0.5 * (std::max(w.lo, lo[axis]) + std::min(w.hi, hi[axis]));
    w.last_tet = slab_start(w, list[std::size_t(k)], mid);
  }
  // Free slots: each thread gets an equal share.
  for (std::size_t i = 0; i < free_tets.size(); ++i) workers_[i % std::size_t(T)].free.push_back(free_tets[i]);
  free_tets.clear();

  const double t_insert = wall_seconds();
#pragma omp parallel for num_threads(T) schedule(static, 1)
  for (int k = 0; k < T; ++k)
    insert_slab(workers_[std::size_t(k)], list[std::size_t(k)], deferred[std::size_t(k)], found[std::size_t(k)]);

  const double t_back = wall_seconds();
  close_slot_supply(TetId(base), supply.load(), supply_end);

  const double t_deferred = wall_seconds();
  times.parallel_setup += (t_insert - t_setup) + (t_deferred - t_back);
  times.parallel_insert += t_deferred - t_insert;
  // The deferred points, in insertion order. They lie near the cut(s): a second parallel
  // pass with slabs across another axis takes most of them; what is left (near where the
  // cuts cross) goes in by one thread.
  std::vector<VertexId> rest;
  for (const auto& d : deferred) rest.insert(rest.end(), d.begin(), d.end());
  std::sort(rest.begin(), rest.end());
  for (const auto& f : found) dups.insert(dups.end(), f.begin(), f.end());
  if (skip_axis < 0 && rest.size() >= kSecondPass) {
    insert_round_parallel(rest.data(), rest.size(), threads, dups, axis);
    return;
  }
  times.deferred += rest.size();
  for (VertexId v : rest) insert_one(v, dups);
  times.parallel_deferred += wall_seconds() - t_deferred;
}

}  // namespace vseg
