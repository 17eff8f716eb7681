// Spatial sort for incremental Delaunay insertion: BRIO rounds along a Hilbert curve.
//
// Biased randomized insertion order (Amenta, Choi, Rote 2003): every point joins the last
// round with probability 1/2, the one before it with 1/4, and so on (a hash of its id and
// the seed decides), the first round expecting at most `min_round` points. Each round is
// ordered along a 3-D Hilbert curve so that consecutive insertions are close in space
// (short walks, warm caches) while the rounds keep the randomness that bounds the
// expected work.
//
// Hilbert order: coordinates are quantised on a 2^L grid over the bounding box of all
// points (L for the largest round, so that its grid has about 8 cells per point,
// 2 <= L <= 21) and sorted by the index of their cell along the curve (3L bits, from a
// table-driven automaton derived from Skilling's transform), ties by position in ids. All
// points are sorted once; a stable partition by round then keeps every round in curve order. The
// sorts are LSD radix sorts, so the whole order is a deterministic function of (points,
// ids, seed), the same for any thread count.
#pragma once
#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

namespace vseg {

struct SpatialSortOptions {
  std::uint64_t seed = 0x5eed5eedULL;  // for the draw of the rounds
  std::size_t min_round = 1000;        // the first round expects at most this many points
  bool brio = true;                    // false: a single Hilbert-sorted round
  int threads = 1;                     // for the keys and the radix sort; same order for any count
};

// Coordinates of point i: x[i * stride], y[i * stride], z[i * stride] (packed xyz: stride 3
// with y = x + 1, z = x + 2; separate arrays: stride 1).
struct PointView {
  const double *x, *y, *z;
  std::size_t stride;
  static PointView packed(const double* xyz) { return {xyz, xyz + 1, xyz + 2, 3}; }
  double operator()(std::size_t i, int c) const { return (c == 0 ? x : c == 1 ? y : z)[i * stride]; }
};

// (p, r): point p has the same coordinates as point r, the member of their group of equal
// points with the smallest rank. Sorted by p.
using Twins = std::vector<std::pair<std::uint32_t, std::uint32_t>>;

// What brio_sort reports besides the order.
struct BrioRounds {
  std::vector<std::size_t> ends;  // end of each round in the sorted ids (the last is n)
  Twins twins;                    // the exact duplicates among the points (see brio_sort)
};

// Reorders ids[0..n) (indices of points) into insertion order. With `rounds`, also
// reports the rounds and finds the exact duplicates among the points, as exact_duplicates
// would with the same ranks (rank == nullptr: a point's rank is its id); the sort finds
// them almost for free, since equal points share a Hilbert cell.
void brio_sort(const PointView& points, std::vector<std::uint32_t>& ids, const SpatialSortOptions& options = {},
               BrioRounds* rounds = nullptr, const std::uint32_t* rank = nullptr);

// Sorts ids[first, last) along the Hilbert curve of a 2^bits grid over [lo, hi]^3.
void hilbert_sort(const PointView& points, std::uint32_t* first, std::uint32_t* last, const double lo[3],
                  const double hi[3], int bits, int threads = 1);

// Exact duplicates among the points ids[0..n): (p, r) for every point p that has the same
// coordinates as another, r being the one of its group with the smallest rank[] (so the
// choice does not depend on the order of ids). Sorted by p. O(n) passes (hash + radix sort).
Twins exact_duplicates(const PointView& points, const std::uint32_t* ids, std::size_t n, const std::uint32_t* rank,
                       int threads = 1);

// The low 21 bits of x spread to every third bit (bit b -> bit 3b): Morton interleaving.
std::uint64_t spread_bits3(std::uint32_t x);

// Index of cell (x, y, z), each coordinate < 2^bits, along the 3-D Hilbert curve (3*bits
// bits): a table-driven automaton, one lookup per level.
std::uint64_t hilbert_index(std::uint32_t x, std::uint32_t y, std::uint32_t z, int bits);

// The same index by Skilling's transform, from which the automaton's table is derived (for
// tests: the two must agree on every cell).
std::uint64_t hilbert_index_reference(std::uint32_t x, std::uint32_t y, std::uint32_t z, int bits);

}  // namespace vseg
