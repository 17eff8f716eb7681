// One step of the stochastic visibility walk, shared by Triangulation::locate_point
// (insert.cpp) and Triangulation::preview_insertion (triangulation.cpp): from tet t, entered
// through face `entry` (4: none yet), cross a face whose plane separates t from p (orient3d
// of the face with p in place of the opposite corner is negative). The faces are tried from a
// random one on (xorshift of `rng`), the entry face not at all (p is strictly on t's side of
// it). Returns the face reference 4 u + g of the tet u behind the crossed face, or ~0 when no
// face separates: p lies in the closure of t.
#pragma once
#include <cstdint>

#include "delaunay/predicates.hpp"
#include "delaunay/triangulation.hpp"

namespace vseg::detail {

inline std::uint32_t xorshift(std::uint32_t& s) {
  s ^= s << 13;
  s ^= s >> 17;
  s ^= s << 5;
  return s;
}

[[gnu::always_inline]] inline FaceRef walk_step(const Triangulation& tri, TetId t, std::uint32_t entry,
                                                const double* p, std::uint32_t& rng) {
  const VertexId* tv = &tri.tet_v[4 * std::size_t(t)];
  const double* q[4] = {tri.point(tv[0]), tri.point(tv[1]), tri.point(tv[2]), tri.point(tv[3])};
  const std::uint32_t count = entry == 4 ? 4 : 3, base = entry == 4 ? 0 : entry + 1;
  const std::uint32_t first = std::uint32_t((std::uint64_t(xorshift(rng)) * count) >> 32);
  for (std::uint32_t k = 0; k < count; ++k) {
    std::uint32_t j = first + k;
    j -= j >= count ? count : 0;
    const std::uint32_t f = (base + j) & 3u;
    const double* save = q[f];
    q[f] = p;
    const double o = orient3d(q[0], q[1], q[2], q[3]);
    q[f] = save;
    if (o < 0) return tri.tet_adj[4 * std::size_t(t) + f];
  }
  return ~FaceRef(0);
}

}  // namespace vseg::detail
