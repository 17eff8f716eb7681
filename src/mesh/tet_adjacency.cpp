#include "mesh/tet_adjacency.hpp"

#include <omp.h>

#include <algorithm>
#include <string>

#include "core/error.hpp"
#include "core/uninit_vector.hpp"

namespace vseg {

namespace {

// One face filed under its largest vertex: the other two vertex ids lo < hi and the parity of
// the face's outward order, as key = lo << 33 | hi << 1 | parity (parity 0: the outward order
// is (max, lo, hi) up to rotation, 1: (max, hi, lo)). The two sides of a triangle differ
// only in the parity bit.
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

// Matches the faces of one bucket by their key without sorting them: an open-addressing
// table over the key without its parity bit, sized for the bucket (a bucket holds ~27 faces
// on average, but the average face sits in a bucket of ~50, where an insertion sort already
// costs a dozen moves per face). partner[j]: the entry matched with entry j, -1 if none.
// Returns 0, or 1 (a triangle in more than two tets) / 2 (two tets on its same side) with
// bad_ref the smallest reference involved.
struct BucketMatcher {
  std::vector<std::int32_t> slot, partner;
  int match(const FaceEntry* e, std::size_t n, std::uint32_t& bad_ref) {
    std::size_t cap = 64;
    while (cap < 2 * n) cap *= 2;
    if (slot.size() < cap) slot.assign(cap, -1);
    partner.assign(n, -1);
    const std::size_t mask = cap - 1;
    int kind = 0;
    for (std::size_t j = 0; j < n; ++j) {
      const std::uint64_t k = e[j].key >> 1;
      std::size_t h = std::size_t((k * 0x9E3779B97F4A7C15ull) >> 40) & mask;
      for (; slot[h] >= 0; h = (h + 1) & mask) {
        const std::size_t q = std::size_t(slot[h]);
        if (e[q].key >> 1 != k) continue;
        int bad = 0;
        if (partner[q] >= 0) bad = 1;
        else if (e[q].key == e[j].key) bad = 2;
        if (bad) {
          const std::uint32_t r = std::min(e[q].ref, e[j].ref);
          if (!kind || r < bad_ref) bad_ref = r, kind = bad;
        } else {
          partner[q] = std::int32_t(j), partner[j] = std::int32_t(q);
        }
        break;
      }
      if (slot[h] < 0) slot[h] = std::int32_t(j);
    }
    for (std::size_t j = 0; j < n; ++j) {  // clear the used slots for the next bucket
      std::size_t h = std::size_t(((e[j].key >> 1) * 0x9E3779B97F4A7C15ull) >> 40) & mask;
      while (slot[h] >= 0) slot[h] = -1, h = (h + 1) & mask;
    }
    return kind;
  }
};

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
  // every tet and handles the faces whose largest vertex falls in its range of vertex ids.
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
    // Bucket sizes. With the corners sorted s0 < s1 < s2 < s3, the face opposite s3 has
    // largest vertex s2 and the other three have s3.
    for (std::int64_t t = 0; t < T; ++t) {
      const std::uint32_t* c = tv + 4 * t;
      const std::uint32_t a0 = std::min(c[0], c[1]), a1 = std::max(c[0], c[1]);
      const std::uint32_t b0 = std::min(c[2], c[3]), b1 = std::max(c[2], c[3]);
      const std::uint32_t s3 = std::max(a1, b1), s2 = std::max({a0, b0, std::min(a1, b1)});
      if (s3 >= lo && s3 < hi) start[s3 + 1] += 3;
      if (s2 >= lo && s2 < hi) start[s2 + 1] += 1;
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
        // rotate (cyclic: keeps the orientation) so that the largest comes first
        if (y > x && y > z) std::swap(x, y), std::swap(y, z);       // (y, z, x)
        else if (z > x && z > y) std::swap(x, z), std::swap(y, z);  // (z, x, y)
        if (x < lo || x >= hi) continue;
        const std::uint64_t key = y < z ? std::uint64_t(y) << 33 | std::uint64_t(z) << 1
                                        : std::uint64_t(z) << 33 | std::uint64_t(y) << 1 | 1u;
        entries[cursor[x - lo]++] = {key, std::uint32_t(4 * t + i)};
      }
    }
  }

  TetAdjacency adj;
  adj.neighbor.resize(4 * nt);  // every entry is written below
  std::size_t hull = 0, interior = 0;
  std::uint32_t bad = ~0u;  // smallest reference of a face that breaks conformity
  int bad_kind = 0;         // 1: more than two tets, 2: two tets on the same side
  const std::int64_t V = std::int64_t(nv);
#pragma omp parallel reduction(+ : hull, interior)
  {
    BucketMatcher matcher;
#pragma omp for schedule(dynamic, 1024)
    for (std::int64_t v = 0; v < V; ++v) {
      const FaceEntry* e = entries.data() + start[std::size_t(v)];
      const std::size_t n = start[std::size_t(v) + 1] - start[std::size_t(v)];
      std::uint32_t bad_ref = 0;
      if (const int kind = matcher.match(e, n, bad_ref)) {
#pragma omp critical(vseg_tet_adjacency_error)
        if (bad_ref < bad) bad = bad_ref, bad_kind = kind;
      }
      for (std::size_t j = 0; j < n; ++j) {
        const std::int32_t q = matcher.partner[j];
        adj.neighbor[e[j].ref] = q < 0 ? -1 : std::int32_t(e[q].ref / 4);
        if (q < 0) ++hull;
        else interior += std::size_t(q) > j;
      }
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
