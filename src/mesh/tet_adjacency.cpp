#include "mesh/tet_adjacency.hpp"

#include <omp.h>

#include <algorithm>
#include <string>

#include "core/error.hpp"
#include "core/uninit_vector.hpp"

namespace vseg {

namespace {

// One face filed under its smallest vertex: the other two vertex ids lo < hi and the parity of
// the face's outward order, as key = lo << 33 | hi << 1 | parity (parity 0: the outward order
// is (min, lo, hi) up to rotation, 1: (min, hi, lo)). The two sides of a triangle differ
// only in the parity bit, so they are adjacent once a bucket is sorted by key; a conforming
// mesh has no equal keys, so the sorted order is unique.
struct FaceEntry {
  std::uint64_t key;
  std::uint32_t ref;  // 4 t + i
};

std::string face_name(const TetMesh& mesh, std::uint32_t ref) {
  const std::uint32_t t = ref / 4, i = ref % 4;
  std::string s = "face " + std::to_string(i) + " of tet " + std::to_string(t) + " (vertices";
  for (int k = 0; k < 3; ++k) s += " " + std::to_string(mesh.tet[4 * std::size_t(t) + std::size_t(kTetFace[i][k])]);
  return s + ")";
}

void sort_bucket(FaceEntry* b, FaceEntry* e) {
  if (e - b > 48) {
    std::sort(b, e, [](const FaceEntry& p, const FaceEntry& q) { return p.key < q.key; });
    return;
  }
  for (FaceEntry* i = b + 1; i < e; ++i) {  // insertion sort: a bucket holds ~25 faces
    const FaceEntry x = *i;
    FaceEntry* j = i;
    for (; j > b && (j - 1)->key > x.key; --j) *j = *(j - 1);
    *j = x;
  }
}

}  // namespace

TetAdjacency tet_adjacency(const TetMesh& mesh) {
  if (mesh.tet.size() % 4) throw Error("tet_adjacency: the tet array holds " + std::to_string(mesh.tet.size()) +
                                       " ids, not a multiple of 4");
  const std::size_t nt = mesh.num_tets(), nv = mesh.num_points();
  if (nt >= (std::size_t(1) << 30))
    throw Error("tet_adjacency: " + std::to_string(nt) + " tets, more than the 2^30 - 1 supported");
  if (nv >= (std::size_t(1) << 31))
    throw Error("tet_adjacency: " + std::to_string(nv) + " points, more than the 2^31 - 1 supported");
  const std::uint32_t* tv = mesh.tet.data();
  const std::int64_t T = std::int64_t(nt);

  // Both passes below split the buckets, not the tets, among the threads: each thread reads
  // every tet and handles the faces whose smallest vertex falls in its range of vertex ids.
  // No two threads touch the same counter, so there are no atomics (a locked increment per
  // face cost more than the rest of the pass), and a bucket is filled in tet order.
  std::vector<std::uint32_t> start(nv + 1, 0);
  std::uint32_t max_id = 0;
#pragma omp parallel for schedule(static) reduction(max : max_id)
  for (std::int64_t t = 0; t < T; ++t)
    max_id = std::max({max_id, tv[4 * t], tv[4 * t + 1], tv[4 * t + 2], tv[4 * t + 3]});
  if (nt && max_id >= nv)
    throw Error("tet_adjacency: vertex id " + std::to_string(max_id) + " out of range (" + std::to_string(nv) +
                " points)");
  UninitVector<FaceEntry> entries(4 * nt);
#pragma omp parallel
  {
    const std::size_t nth = std::size_t(omp_get_num_threads()), me = std::size_t(omp_get_thread_num());
    const std::uint32_t lo = std::uint32_t(nv * me / nth), hi = std::uint32_t(nv * (me + 1) / nth);
    // Bucket sizes. With the corners sorted s0 < s1 < s2 < s3, the face opposite s0 has
    // smallest vertex s1 and the other three have s0.
    for (std::int64_t t = 0; t < T; ++t) {
      const std::uint32_t* c = tv + 4 * t;
      std::uint32_t s0 = std::min(c[0], c[1]), s1 = std::max(c[0], c[1]);
      const std::uint32_t u0 = std::min(c[2], c[3]), u1 = std::max(c[2], c[3]);
      s1 = std::min({s1, u1, std::max(s0, u0)});  // second smallest
      s0 = std::min(s0, u0);
      if (s0 >= lo && s0 < hi) start[s0 + 1] += 3;
      if (s1 >= lo && s1 < hi) start[s1 + 1] += 1;
    }
#pragma omp barrier
#pragma omp single
    for (std::size_t v = 0; v < nv; ++v) start[v + 1] += start[v];
    // File the faces, keys computed here so that the matching below reads each bucket as
    // one contiguous run.
    std::vector<std::uint32_t> cursor(start.begin() + lo, start.begin() + hi);
    for (std::int64_t t = 0; t < T; ++t) {
      const std::uint32_t* c = tv + 4 * t;
      for (int i = 0; i < 4; ++i) {
        std::uint32_t x = c[kTetFace[i][0]], y = c[kTetFace[i][1]], z = c[kTetFace[i][2]];
        // rotate (cyclic: keeps the orientation) so that the smallest comes first
        if (y < x && y < z) std::swap(x, y), std::swap(y, z);       // (y, z, x)
        else if (z < x && z < y) std::swap(x, z), std::swap(y, z);  // (z, x, y)
        if (x < lo || x >= hi) continue;
        const std::uint64_t key = y < z ? std::uint64_t(y) << 33 | std::uint64_t(z) << 1
                                        : std::uint64_t(z) << 33 | std::uint64_t(y) << 1 | 1u;
        entries[cursor[x - lo]++] = {key, std::uint32_t(4 * t + i)};
      }
    }
  }

  TetAdjacency adj;
  adj.neighbor.resize(4 * nt);
  std::size_t hull = 0, interior = 0;
  std::uint32_t bad = ~0u;  // smallest reference of a face that breaks conformity
  int bad_kind = 0;         // 1: more than two tets, 2: two tets on the same side
  const std::int64_t V = std::int64_t(nv);
#pragma omp parallel for schedule(dynamic, 1024) reduction(+ : hull, interior)
  for (std::int64_t v = 0; v < V; ++v) {
    FaceEntry* e = entries.data() + start[std::size_t(v)];
    const std::size_t n_e = start[std::size_t(v) + 1] - start[std::size_t(v)];
    sort_bucket(e, e + n_e);
    for (std::size_t s = 0; s < n_e;) {
      std::size_t n = 1;
      std::uint32_t low = e[s].ref;
      while (s + n < n_e && e[s + n].key >> 1 == e[s].key >> 1) low = std::min(low, e[s + n].ref), ++n;
      int kind = 0;
      if (n == 1) {
        adj.neighbor[e[s].ref] = -1;
        ++hull;
      } else if (n == 2 && e[s].key != e[s + 1].key) {
        adj.neighbor[e[s].ref] = std::int32_t(e[s + 1].ref / 4);
        adj.neighbor[e[s + 1].ref] = std::int32_t(e[s].ref / 4);
        ++interior;
      } else {
        kind = n > 2 ? 1 : 2;
      }
      if (kind) {
#pragma omp critical(vseg_tet_adjacency_error)
        if (low < bad) bad = low, bad_kind = kind;
      }
      s += n;
    }
  }
  if (bad != ~0u)
    throw Error("tet_adjacency: " + face_name(mesh, bad) +
                (bad_kind == 1 ? " is shared by more than two tets" : " is shared by two tets on the same side"));
  adj.hull_faces = hull;
  adj.interior_faces = interior;
  return adj;
}

}  // namespace vseg
