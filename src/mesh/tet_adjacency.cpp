#include "mesh/tet_adjacency.hpp"

#include <omp.h>

#include <algorithm>
#include <atomic>
#include <string>

#include "core/error.hpp"
#include "core/uninit_vector.hpp"

namespace vseg {

namespace {

// One face in its bucket: the two vertex ids after the smallest, as one key, and whether the
// face's outward order lists them decreasing (the parity of its orientation).
struct FaceEntry {
  std::uint64_t key;
  std::uint32_t ref;     // 4 t + i
  std::uint32_t parity;  // 0: outward order is (min, lo, hi) rotated; 1: (min, hi, lo)
};

std::string face_name(const TetMesh& mesh, std::uint32_t ref) {
  const std::uint32_t t = ref / 4, i = ref % 4;
  std::string s = "face " + std::to_string(i) + " of tet " + std::to_string(t) + " (vertices";
  for (int k = 0; k < 3; ++k) s += " " + std::to_string(mesh.tet[4 * std::size_t(t) + std::size_t(kTetFace[i][k])]);
  return s + ")";
}

}  // namespace

TetAdjacency tet_adjacency(const TetMesh& mesh) {
  if (mesh.tet.size() % 4) throw Error("tet_adjacency: the tet array holds " + std::to_string(mesh.tet.size()) +
                                       " ids, not a multiple of 4");
  const std::size_t nt = mesh.num_tets(), nv = mesh.num_points();
  if (nt >= (std::size_t(1) << 30))
    throw Error("tet_adjacency: " + std::to_string(nt) + " tets, more than the 2^30 - 1 supported");
  const std::uint32_t* tv = mesh.tet.data();
  const std::int64_t T = std::int64_t(nt);

  // Bucket sizes. With the corners sorted s0 < s1 < s2 < s3, the face opposite s0 has
  // smallest vertex s1 and the other three have s0.
  std::vector<std::uint32_t> start(nv + 1, 0);
  std::uint32_t max_id = 0;
#pragma omp parallel for schedule(static) reduction(max : max_id)
  for (std::int64_t t = 0; t < T; ++t) {
    std::uint32_t s[4] = {tv[4 * t], tv[4 * t + 1], tv[4 * t + 2], tv[4 * t + 3]};
    std::sort(s, s + 4);
    max_id = std::max(max_id, s[3]);
    if (s[3] >= nv) continue;  // reported below
    std::atomic_ref<std::uint32_t>(start[s[0] + 1]).fetch_add(3, std::memory_order_relaxed);
    std::atomic_ref<std::uint32_t>(start[s[1] + 1]).fetch_add(1, std::memory_order_relaxed);
  }
  if (nt && max_id >= nv)
    throw Error("tet_adjacency: vertex id " + std::to_string(max_id) + " out of range (" + std::to_string(nv) +
                " points)");
  for (std::size_t v = 0; v < nv; ++v) start[v + 1] += start[v];

  // File the face references; the order inside a bucket is fixed by the sort below.
  UninitVector<std::uint32_t> refs(4 * nt);
  std::vector<std::uint32_t> cursor(start.begin(), start.end() - 1);
#pragma omp parallel for schedule(static)
  for (std::int64_t t = 0; t < T; ++t) {
    const std::uint32_t* c = tv + 4 * t;
    for (int i = 0; i < 4; ++i) {
      const std::uint32_t m = std::min({c[kTetFace[i][0]], c[kTetFace[i][1]], c[kTetFace[i][2]]});
      const std::uint32_t slot = std::atomic_ref<std::uint32_t>(cursor[m]).fetch_add(1, std::memory_order_relaxed);
      refs[slot] = std::uint32_t(4 * t + i);
    }
  }

  TetAdjacency adj;
  adj.neighbor.resize(4 * nt);
  std::size_t hull = 0, interior = 0;
  std::uint32_t bad = ~0u;  // smallest reference of a face that breaks conformity
  int bad_kind = 0;         // 1: more than two tets, 2: two tets on the same side
  const std::int64_t V = std::int64_t(nv);
#pragma omp parallel reduction(+ : hull, interior)
  {
    std::vector<FaceEntry> e;
#pragma omp for schedule(dynamic, 1024)
    for (std::int64_t v = 0; v < V; ++v) {
      const std::uint32_t b = start[std::size_t(v)], end = start[std::size_t(v) + 1];
      e.clear();
      for (std::uint32_t s = b; s < end; ++s) {
        const std::uint32_t r = refs[s];
        const std::uint32_t* c = tv + 4 * std::size_t(r / 4);
        const int* f = kTetFace[r % 4];
        std::uint32_t x = c[f[0]], y = c[f[1]], z = c[f[2]];
        // rotate (cyclic: keeps the orientation) so that the smallest comes first
        if (y == std::uint32_t(v)) std::swap(x, y), std::swap(y, z);       // (y, z, x)
        else if (z == std::uint32_t(v)) std::swap(x, z), std::swap(y, z);  // (z, x, y)
        e.push_back(y < z ? FaceEntry{std::uint64_t(y) << 32 | z, r, 0u} : FaceEntry{std::uint64_t(z) << 32 | y, r, 1u});
      }
      std::sort(e.begin(), e.end(),
                [](const FaceEntry& p, const FaceEntry& q) { return p.key != q.key ? p.key < q.key : p.ref < q.ref; });
      for (std::size_t s = 0; s < e.size();) {
        std::size_t n = 1;
        while (s + n < e.size() && e[s + n].key == e[s].key) ++n;
        int kind = 0;
        if (n == 1) {
          adj.neighbor[e[s].ref] = -1;
          ++hull;
        } else if (n == 2 && e[s].parity != e[s + 1].parity) {
          adj.neighbor[e[s].ref] = std::int32_t(e[s + 1].ref / 4);
          adj.neighbor[e[s + 1].ref] = std::int32_t(e[s].ref / 4);
          ++interior;
        } else {
          kind = n > 2 ? 1 : 2;
        }
        if (kind) {
#pragma omp critical(vseg_tet_adjacency_error)
          if (e[s].ref < bad) bad = e[s].ref, bad_kind = kind;
        }
        s += n;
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
