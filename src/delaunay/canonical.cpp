// Canonical tet numbering: the arrays become a function of the tet set alone.
//
// 1. Each live tet is rotated by an even permutation of its corners (orientation kept):
//    finite tets put the largest vertex id at corner 0 (a double transposition) and then
//    the largest of the other three at corner 1 (a 3-cycle of corners 1..3); ghost tets
//    keep GHOST at corner 3 and rotate (a, b, c) cyclically to put the largest first.
//    With distinct ids this representative is unique.
// 2. Tets are ordered by their corner lists: a counting sort on corner 0 (buckets are about
//    six tets), then insertion sort on corners 1..3 within each bucket. Free slots go last
//    and are dropped. Why the largest id first: a tet is created when its newest corner is
//    inserted, so this order is close to the creation order and to the slot order, and the
//    gather below reads the old arrays almost sequentially (smallest-first spreads the tets
//    of the oldest vertices over the whole domain: much slower, paper/delaunay_measurements.md).
// 3. The arrays are gathered into the new order, the adjacency rewritten through the
//    old -> new slot map and each tet's corner permutation (in parallel: every new slot is
//    written by one iteration).
// Extra memory: one 16-byte array per live tet plus 5 bytes per slot (the stamp array,
// which holds no information between insertions, stores the slot map). Gathering rather
// than permuting in place by cycles: the cycle walk is a chain of dependent cache misses
// (several times slower, paper/delaunay_measurements.md).
#include <algorithm>
#include <array>
#include <cstring>

#include "delaunay/triangulation.hpp"

namespace vseg {

void Triangulation::canonicalize() {
  const std::size_t S = num_slots();
  const std::size_t V = num_vertices();
  // newpos[t]: for each old corner f, its new corner (2 bits each).
  PagedVector<std::uint8_t> newpos(S, 0);
  PagedVector<std::uint32_t> count(V + 1, 0);
  const std::int64_t nslots = std::int64_t(S);
#pragma omp parallel for schedule(static)
  for (std::int64_t ts = 0; ts < nslots; ++ts) {
    const TetId t = TetId(ts);
    VertexId* tv = &tet_v[4 * std::size_t(t)];
    if (tv[0] == DEAD) continue;
    int p[4];  // new corner j holds old corner p[j]
    if (tv[3] == GHOST) {
      const int m = tv[0] > tv[1] ? (tv[0] > tv[2] ? 0 : 2) : (tv[1] > tv[2] ? 1 : 2);
      p[0] = m;
      p[1] = (m + 1) % 3;
      p[2] = (m + 2) % 3;
      p[3] = 3;
    } else {
      int m = 0;
      for (int k = 1; k < 4; ++k)
        if (tv[k] > tv[m]) m = k;
      static constexpr int kFirst[4][4] = {{0, 1, 2, 3}, {1, 0, 3, 2}, {2, 3, 0, 1}, {3, 2, 1, 0}};
      const int* b = kFirst[m];
      int r = 1;  // the largest of corners b[1..3] goes to corner 1, cyclically
      for (int k = 2; k < 4; ++k)
        if (tv[b[k]] > tv[b[r]]) r = k;
      p[0] = b[0];
      p[1] = b[r];
      p[2] = b[r % 3 + 1];
      p[3] = b[(r + 1) % 3 + 1];
    }
    const VertexId old[4] = {tv[0], tv[1], tv[2], tv[3]};
    std::uint8_t code = 0;
    for (int j = 0; j < 4; ++j) {
      tv[j] = old[p[j]];
      code = std::uint8_t(code | (j << (2 * p[j])));
    }
    newpos[t] = code;
  }
  std::size_t live = 0;
  for (TetId t = 0; t < S; ++t) {
    const VertexId v0 = tet_v[4 * std::size_t(t)];
    if (v0 == DEAD) continue;
    ++live;
    ++count[v0];
  }
  // Counting sort on corner 0, then by corners 1..3 inside each bucket.
  std::uint32_t sum = 0;
  for (std::size_t v = 0; v <= V; ++v) {
    const std::uint32_t c = count[v];
    count[v] = sum;
    sum += c;
  }
  // Bucket contents carry their sort keys, so the insertion sorts run on contiguous data.
  struct Item {
    VertexId v1, v2, v3;
    TetId t;
  };
  UninitVector<TetId> order;
  {
    UninitVector<Item> items(live);
    for (TetId t = 0; t < S; ++t) {
      const VertexId* tv = &tet_v[4 * std::size_t(t)];
      if (tv[0] != DEAD) items[count[tv[0]]++] = Item{tv[1], tv[2], tv[3], t};
    }
    auto less = [](const Item& x, const Item& y) {
      if (x.v1 != y.v1) return x.v1 < y.v1;
      if (x.v2 != y.v2) return x.v2 < y.v2;
      return x.v3 < y.v3;
    };
    const std::int64_t nv = std::int64_t(V);
#pragma omp parallel for schedule(dynamic, 4096)
    for (std::int64_t v = 0; v < nv; ++v) {  // count[v] is now the end of bucket v
      const std::size_t lo = v == 0 ? 0 : count[std::size_t(v) - 1], hi = count[std::size_t(v)];
      for (std::size_t i = lo + 1; i < hi; ++i)
        for (std::size_t j = i; j > lo && less(items[j], items[j - 1]); --j) std::swap(items[j], items[j - 1]);
    }
    order.resize(live);
    const std::int64_t L = std::int64_t(live);
#pragma omp parallel for schedule(static)
    for (std::int64_t i = 0; i < L; ++i) order[std::size_t(i)] = items[std::size_t(i)].t;
  }
  count = {};
  // newid[old slot] (in the stamp array, which holds nothing between insertions).
  PagedVector<std::uint32_t>& newid = stamp;
  newid.assign(S, 0);
  const std::int64_t L = std::int64_t(live);
#pragma omp parallel for schedule(static)
  for (std::int64_t i = 0; i < L; ++i) newid[order[std::size_t(i)]] = TetId(i);
  // Gather into the new order, one array at a time (the extra memory is one 16-byte array).
  // Old corner f of t is new corner newpos(t, f).
  auto pos = [&](TetId t, std::uint32_t f) { return FaceRef((newpos[t] >> (2 * f)) & 3u); };
  {
    UninitVector<FaceRef> adj(4 * live);
#pragma omp parallel for schedule(static)
    for (std::int64_t i = 0; i < L; ++i) {
      const TetId t = order[std::size_t(i)];
      for (std::uint32_t f = 0; f < 4; ++f) {
        const FaceRef r = tet_adj[4 * std::size_t(t) + f];
        adj[4 * std::size_t(i) + pos(t, f)] = 4 * newid[r >> 2] + pos(r >> 2, r & 3u);
      }
    }
    tet_adj.swap(adj);
  }
  {
    UninitVector<VertexId> v(4 * live);
#pragma omp parallel for schedule(static)
    for (std::int64_t i = 0; i < L; ++i)
      std::memcpy(&v[4 * std::size_t(i)], &tet_v[4 * std::size_t(order[std::size_t(i)])], 4 * sizeof(VertexId));
    tet_v.swap(v);
  }
  order = {};
  newpos = {};
  stamp.assign(live, 0u);
  free_tets.clear();
  seq_.stamp_base = 0;
  for (Inserter& w : workers_) w.stamp_base = 0;
  seq_.last_tet = live ? live_finite_tet(0) : NO_TET;
  std::fill(vertex_tet.begin(), vertex_tet.end(), NO_TET);
  update_vertex_tets();
}

}  // namespace vseg
