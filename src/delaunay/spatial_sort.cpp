// BRIO + Hilbert-curve ordering (see spatial_sort.hpp).
#include "delaunay/spatial_sort.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include <omp.h>

#include "core/uninit_vector.hpp"

namespace vseg {

std::uint64_t spread_bits3(std::uint32_t x) {
  std::uint64_t v = x & 0x1fffffu;
  v = (v | v << 32) & 0x1f00000000ffffULL;
  v = (v | v << 16) & 0x1f0000ff0000ffULL;
  v = (v | v << 8) & 0x100f00f00f00f00fULL;
  v = (v | v << 4) & 0x10c30c30c30c30c3ULL;
  v = (v | v << 2) & 0x1249249249249249ULL;
  return v;
}

// Skilling, "Programming the Hilbert curve" (AIP Conf. Proc. 707, 2004): convert the axes
// to the "transposed" Hilbert index by undoing the excess work of the reflected Gray code
// level by level, then Gray-encode; the index is the bits of X[0], X[1], X[2] interleaved
// from the most significant level down.
constexpr std::uint64_t skilling_index(std::uint32_t x, std::uint32_t y, std::uint32_t z, int bits) {
  std::uint32_t X[3] = {x, y, z};
  const std::uint32_t top = 1u << (bits - 1);
  for (std::uint32_t q = top; q > 1; q >>= 1) {
    const std::uint32_t p = q - 1;
    for (int i = 0; i < 3; ++i) {
      // if bit q of X[i] is set, invert the low bits of X[0]; else exchange the low bits of
      // X[0] and X[i]. Branch-free: the bit is random, a branch would mispredict half the time.
      const std::uint32_t set = 0u - std::uint32_t((X[i] & q) != 0);
      const std::uint32_t t = (X[0] ^ X[i]) & p & ~set;
      X[0] ^= (p & set) | t;
      X[i] ^= t;
    }
  }
  X[1] ^= X[0];
  X[2] ^= X[1];
  std::uint32_t t = 0;
  for (std::uint32_t q = top; q > 1; q >>= 1) t ^= (q - 1) & (0u - std::uint32_t((X[2] & q) != 0));
  std::uint64_t h = 0;  // interleave from the top level down, X[0] first
  for (int b = bits - 1; b >= 0; --b)
    for (int i = 0; i < 3; ++i) h = h << 1 | (((X[i] ^ t) >> b) & 1u);
  return h;
}

std::uint64_t hilbert_index_reference(std::uint32_t x, std::uint32_t y, std::uint32_t z, int bits) {
  return skilling_index(x, y, z, bits);
}

namespace {

// The same curve as a finite automaton, one table lookup per level. A Hilbert curve is
// self-similar: inside the child cell of octant o the curve is the whole curve seen
// through a symmetry of the cube S_o (an axis permutation and reflections, acting alike on
// the octant bits of every level). So after some levels the rest of the index is the whole
// curve's index of the remaining octants mapped through the product T of the symmetries
// met so far: the state. With o = 4 x_bit + 2 y_bit + z_bit, level by level:
//   digit = D(T(o)), T <- S_{T(o)} T,
// D being the top-level digit. D and S_o are read off the 1- and 2-level curves of
// skilling_index at compile time; the test compares both forms on every cell up to 2^7.
struct Symmetry {
  std::uint8_t axis[3];  // output bit i (0: x) is input bit axis[i], flipped by bit i of flip
  std::uint8_t flip;
};

constexpr std::uint32_t apply(const Symmetry& s, std::uint32_t o) {
  std::uint32_t r = 0;
  for (int i = 0; i < 3; ++i) r |= ((((o >> (2 - s.axis[i])) & 1u) ^ ((s.flip >> i) & 1u)) << (2 - i));
  return r;
}

constexpr Symmetry compose(const Symmetry& second, const Symmetry& first) {  // second after first
  Symmetry r{};
  for (int i = 0; i < 3; ++i) {
    r.axis[i] = first.axis[second.axis[i]];
    r.flip = std::uint8_t(r.flip | ((((first.flip >> second.axis[i]) ^ (second.flip >> i)) & 1u) << i));
  }
  return r;
}

constexpr bool same_symmetry(const Symmetry& a, const Symmetry& b) {
  for (std::uint32_t o = 0; o < 8; ++o)
    if (apply(a, o) != apply(b, o)) return false;
  return true;
}

constexpr std::uint64_t skilling_octants(std::uint32_t top, std::uint32_t sub) {  // the 2-level index
  auto bit = [](std::uint32_t o, int i) { return (o >> (2 - i)) & 1u; };
  return skilling_index(bit(top, 0) << 1 | bit(sub, 0), bit(top, 1) << 1 | bit(sub, 1), bit(top, 2) << 1 | bit(sub, 2), 2);
}

struct HilbertAutomaton {
  static constexpr int kMaxStates = 48;
  std::uint8_t step[kMaxStates][8] = {};  // digit | next state << 3
  int states = 0;
};

constexpr HilbertAutomaton make_automaton() {
  std::uint32_t digit[8] = {};  // D
  for (std::uint32_t o = 0; o < 8; ++o) digit[o] = std::uint32_t(skilling_octants(o, 0) >> 3);
  Symmetry child[8] = {};  // S_o: sub-octant s is visited as the whole curve visits S_o(s)
  for (std::uint32_t o = 0; o < 8; ++o) {
    bool found = false;
    for (int perm = 0; perm < 6 && !found; ++perm)
      for (std::uint32_t flip = 0; flip < 8 && !found; ++flip) {
        constexpr std::uint8_t kPerm[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
        const Symmetry s{{kPerm[perm][0], kPerm[perm][1], kPerm[perm][2]}, std::uint8_t(flip)};
        bool all = true;
        for (std::uint32_t sub = 0; sub < 8; ++sub) all = all && (skilling_octants(o, sub) & 7u) == digit[apply(s, sub)];
        if (all) child[o] = s, found = true;
      }
    if (!found) throw "not self-similar";  // a compile-time error
  }
  HilbertAutomaton a;
  Symmetry state[HilbertAutomaton::kMaxStates] = {{{0, 1, 2}, 0}};
  a.states = 1;
  for (int k = 0; k < a.states; ++k)
    for (std::uint32_t o = 0; o < 8; ++o) {
      const std::uint32_t m = apply(state[k], o);
      const Symmetry next = compose(child[m], state[k]);
      int j = 0;
      while (j < a.states && !same_symmetry(state[j], next)) ++j;
      if (j == a.states) state[a.states++] = next;
      a.step[k][o] = std::uint8_t(digit[m] | std::uint32_t(j) << 3);
    }
  return a;
}

constexpr HilbertAutomaton kHilbert = make_automaton();
static_assert(kHilbert.states <= 32, "states must fit in the 5 high bits of a step");

}  // namespace

std::uint64_t hilbert_index(std::uint32_t x, std::uint32_t y, std::uint32_t z, int bits) {
  std::uint64_t h = 0;
  std::uint32_t state = 0;
  for (int b = bits - 1; b >= 0; --b) {
    const std::uint32_t o = ((x >> b) & 1u) << 2 | ((y >> b) & 1u) << 1 | ((z >> b) & 1u);
    const std::uint32_t step = kHilbert.step[state][o];
    h = h << 3 | (step & 7u);
    state = step >> 3;
  }
  return h;
}

namespace {

// A point's id and its sort key. Keys of at most 32 bits (Hilbert levels <= 10: up to
// 2^27 points per round) use 8-byte records, halving the sort's memory and traffic.
template <typename Key>
struct KeyedT {
  Key key;
  std::uint32_t id;
};
using Keyed = KeyedT<std::uint64_t>;

// Stable LSD radix sort of a on the low `key_bits` bits, in passes of at most 12 bits
// (24-bit keys: two passes); tmp is scratch, and the two may be swapped. With several
// threads each pass splits the range into equal contiguous chunks, one histogram per
// chunk; chunk c writes bucket b after chunks < c, so the result is the same for every
// thread count.
template <typename Record>
void radix_sort(UninitVector<Record>& a, UninitVector<Record>& tmp, int key_bits, int threads) {
  const std::size_t n = a.size();
  tmp.resize(n);
  const int passes = std::max(1, (key_bits + 11) / 12), digit = (key_bits + passes - 1) / passes;
  const std::size_t buckets = std::size_t(1) << digit;
  const int T = n < 65536 ? 1 : std::max(1, threads);
  std::vector<std::size_t> count(buckets * std::size_t(T));
  Record* src = a.data();
  Record* dst = tmp.data();
  for (int shift = 0; shift < key_bits; shift += digit) {
#pragma omp parallel num_threads(T) if (T > 1)
    {
      const int c = T > 1 ? omp_get_thread_num() : 0;
      const std::size_t lo = n * std::size_t(c) / std::size_t(T), hi = n * std::size_t(c + 1) / std::size_t(T);
      std::size_t* h = &count[buckets * std::size_t(c)];
      std::fill(h, h + buckets, 0);
      for (std::size_t i = lo; i < hi; ++i) ++h[(src[i].key >> shift) & (buckets - 1)];
#pragma omp barrier
#pragma omp single
      {
        std::size_t sum = 0;
        for (std::size_t b = 0; b < buckets; ++b)
          for (int t = 0; t < T; ++t) {
            std::size_t& x = count[buckets * std::size_t(t) + b];
            const std::size_t m = x;
            x = sum;
            sum += m;
          }
      }
      for (std::size_t i = lo; i < hi; ++i) dst[h[(src[i].key >> shift) & (buckets - 1)]++] = src[i];
    }
    std::swap(src, dst);
  }
  if (src != a.data()) std::swap(a, tmp);
}

// Keys are computed once, at the finest level F any round needs: the cell of coordinate c
// is floor(2^F (c - lo) / (hi - lo)) (clamped), and the level-L cell is that >> (F - L).
// Because a Hilbert index's top 3L bits depend only on the top L bits of each coordinate
// (Skilling's transform works from the top level down), the level-L index is the level-F
// index >> 3 (F - L): one pass over the points in input order, none per round.
template <typename Record>
void finest_keys(const PointView& pts, const std::uint32_t* ids, std::size_t n, const double lo[3],
                 const double hi[3], int finest, Record* out, int threads) {
  const double cells = double(std::uint32_t(1) << finest);
  double scale[3];
  for (int i = 0; i < 3; ++i) scale[i] = hi[i] > lo[i] ? cells / (hi[i] - lo[i]) : 0.0;
  const std::int64_t nk = std::int64_t(n);
#pragma omp parallel for schedule(static) num_threads(threads) if (threads > 1 && n >= 65536)
  for (std::int64_t ks = 0; ks < nk; ++ks) {
    const std::size_t k = std::size_t(ks);
    const std::uint32_t v = ids[k];
    std::uint32_t c[3];
    for (int i = 0; i < 3; ++i) {
      const double q = std::min(std::max((pts(v, i) - lo[i]) * scale[i], 0.0), cells - 1);
      c[i] = std::uint32_t(q);
    }
    out[k] = {decltype(Record::key)(hilbert_index(c[0], c[1], c[2], finest)), v};
  }
}

std::uint64_t splitmix64(std::uint64_t& s) {
  std::uint64_t z = (s += 0x9e3779b97f4a7c15ULL);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

int bits_for(std::size_t n) {
  // about 8 cells per point: 2^(3L) >= 8 n
  int L = 2;
  while (L < 21 && (std::uint64_t(1) << (3 * L)) < 8 * std::uint64_t(n)) ++L;
  return L;
}

}  // namespace

void hilbert_sort(const PointView& pts, std::uint32_t* first, std::uint32_t* last, const double lo[3],
                  const double hi[3], int bits, int threads) {
  const std::size_t n = std::size_t(last - first);
  if (n < 2) return;
  UninitVector<Keyed> keyed(n), tmp;
  bits = std::max(1, std::min(bits, 21));
  finest_keys(pts, first, n, lo, hi, bits, keyed.data(), threads);
  radix_sort(keyed, tmp, 3 * bits, threads);
  for (std::size_t k = 0; k < n; ++k) first[k] = keyed[k].id;
}

namespace {
// Points a and b have equal coordinates (-0 == +0).
bool same_point(const PointView& pts, std::uint32_t a, std::uint32_t b) {
  return pts(a, 0) == pts(b, 0) && pts(a, 1) == pts(b, 1) && pts(a, 2) == pts(b, 2);
}
}  // namespace

Twins exact_duplicates(const PointView& pts, const std::uint32_t* ids, std::size_t n, const std::uint32_t* rank,
                       int threads) {
  // Sort by a 64-bit hash of the coordinate bits, then compare exactly inside equal runs.
  UninitVector<Keyed> keyed(n), tmp;
  const std::int64_t nk = std::int64_t(n);
#pragma omp parallel for schedule(static) num_threads(threads) if (threads > 1 && n >= 65536)
  for (std::int64_t ks = 0; ks < nk; ++ks) {
    const std::uint32_t v = ids[std::size_t(ks)];
    std::uint64_t h = 0x9e3779b97f4a7c15ULL;
    for (int c = 0; c < 3; ++c) {
      double x = pts(v, c);
      if (x == 0) x = 0;  // -0 == +0
      std::uint64_t bits;
      std::memcpy(&bits, &x, sizeof bits);
      h = (h ^ bits) * 0xff51afd7ed558ccdULL;
      h ^= h >> 33;
    }
    keyed[std::size_t(ks)] = {h >> 31, v};  // 33 bits: three radix passes, rare collisions
  }
  radix_sort(keyed, tmp, 33, threads);
  Twins out;
  for (std::size_t i = 0; i < n;) {
    std::size_t j = i + 1;
    while (j < n && keyed[j].key == keyed[i].key) ++j;
    for (std::size_t a = i; a < j; ++a) {  // runs are tiny: quadratic is fine
      const std::uint32_t va = keyed[a].id;
      std::uint32_t rep = va;
      bool seen = false;
      for (std::size_t b = i; b < j; ++b)
        if (b != a && same_point(pts, va, keyed[b].id)) {
          seen = true;
          if (rank[keyed[b].id] < rank[rep]) rep = keyed[b].id;
        }
      if (seen && rep != va) out.emplace_back(va, rep);
    }
    i = j;
  }
  std::sort(out.begin(), out.end());
  return out;
}

namespace {

// The exact duplicates among the points of sorted[0, n): equal points have equal cells,
// hence equal keys, so each group lies in one run of equal keys. A run (usually one
// point; about one point in eight shares its cell with another) is sorted by coordinates
// then rank, and every member of a group of equal points but the first is paired with it.
template <typename Record>
void twins_in_runs(const PointView& pts, const Record* sorted, std::size_t n, const std::uint32_t* rank,
                   Twins& twins) {
  twins.clear();
  auto rank_of = [&](std::uint32_t v) { return rank ? rank[v] : v; };
  auto before = [&](std::uint32_t a, std::uint32_t b) {
    for (int c = 0; c < 3; ++c)
      if (pts(a, c) != pts(b, c)) return pts(a, c) < pts(b, c);  // -0 == +0: equal here
    return rank_of(a) < rank_of(b);
  };
  std::vector<std::uint32_t> run;
  for (std::size_t i = 0; i < n;) {
    std::size_t j = i + 1;
    while (j < n && sorted[j].key == sorted[i].key) ++j;
    if (j - i > 1) {
      run.clear();
      for (std::size_t k = i; k < j; ++k) run.push_back(sorted[k].id);
      std::sort(run.begin(), run.end(), before);
      for (std::size_t k = 1, first = 0; k < run.size(); ++k) {
        if (!same_point(pts, run[k], run[first])) {
          first = k;
          continue;
        }
        twins.emplace_back(run[k], run[first]);
      }
    }
    i = j;
  }
  std::sort(twins.begin(), twins.end());
}

template <typename Key>
void brio_sort_keyed(const PointView& pts, std::vector<std::uint32_t>& ids, const SpatialSortOptions& options,
                     const double lo[3], const double hi[3], int finest, BrioRounds* rounds, const std::uint32_t* rank) {
  const std::size_t n = ids.size();
  const int threads = options.threads;
  // One radix sort of every point by its finest-level key. A round's own, coarser index
  // is a prefix of that key (see finest_keys), so every subset of this order is ordered
  // along the round's curve too, ties broken by the finer levels.
  UninitVector<KeyedT<Key>> keyed(n), tmp;
  finest_keys(pts, ids.data(), n, lo, hi, finest, keyed.data(), threads);
  radix_sort(keyed, tmp, 3 * finest, threads);
  if (rounds) twins_in_runs(pts, keyed.data(), n, rank, rounds->twins);
  // Rounds: R of them, so that the first expects at most min_round points. Each point
  // flips coins, a hash of (its id, seed): it joins the last round with probability 1/2,
  // the one before with 1/4, ..., the first with what remains. Then a stable partition by
  // round (counts per chunk, as in radix_sort) keeps every round in curve order. Hashing
  // ids (rather than shuffling) makes the draw a pure function of (id, seed), computed in
  // parallel.
  int R = 1;
  if (options.brio)
    for (std::size_t e = n; e > options.min_round && R < 60; e /= 2) ++R;
  std::vector<std::size_t> ends(std::size_t(R), n);
  tmp = {};
  const int T = threads > 1 && n >= 65536 ? threads : 1;
  std::vector<std::size_t> count(64 * std::size_t(T), 0);
#pragma omp parallel num_threads(T) if (T > 1)
  {
    const int c = T > 1 ? omp_get_thread_num() : 0;
    const std::size_t first = n * std::size_t(c) / std::size_t(T), last = n * std::size_t(c + 1) / std::size_t(T);
    std::size_t* h = &count[64 * std::size_t(c)];
    for (std::size_t k = first; k < last; ++k) {
      std::uint64_t draw = options.seed ^ (std::uint64_t(keyed[k].id) * 0x9e3779b97f4a7c15ULL);
      const int level = std::min(__builtin_ctzll(splitmix64(draw) | (std::uint64_t(1) << 62)), R - 1);  // 0: last
      keyed[k].key = Key(R - 1 - level);
      ++h[R - 1 - level];
    }
#pragma omp barrier
#pragma omp single
    {
      std::size_t sum = 0;  // chunk c writes round r after chunks < c: a stable partition
      for (int r = 0; r < R; ++r) {
        for (int t = 0; t < T; ++t) {
          std::size_t& x = count[64 * std::size_t(t) + std::size_t(r)];
          const std::size_t m = x;
          x = sum;
          sum += m;
        }
        ends[std::size_t(r)] = sum;
      }
    }
    for (std::size_t k = first; k < last; ++k) ids[h[keyed[k].key]++] = keyed[k].id;
  }
  if (rounds) rounds->ends = std::move(ends);
}

}  // namespace

void brio_sort(const PointView& pts, std::vector<std::uint32_t>& ids, const SpatialSortOptions& options,
               BrioRounds* rounds, const std::uint32_t* rank) {
  const std::size_t n = ids.size();
  if (rounds) {
    rounds->twins.clear();
    rounds->ends.assign(1, n);
  }
  if (n < 2) return;
  double lo[3], hi[3];
  for (int i = 0; i < 3; ++i) {
    lo[i] = std::numeric_limits<double>::infinity();
    hi[i] = -lo[i];
  }
  for (std::uint32_t v : ids)
    for (int i = 0; i < 3; ++i) {
      lo[i] = std::min(lo[i], pts(v, i));
      hi[i] = std::max(hi[i], pts(v, i));
    }
  // The largest round: all points without BRIO, else the last half (or all below min_round).
  const int finest = bits_for(!options.brio || n <= options.min_round ? n : n - n / 2);
  if (3 * finest <= 32)
    brio_sort_keyed<std::uint32_t>(pts, ids, options, lo, hi, finest, rounds, rank);
  else
    brio_sort_keyed<std::uint64_t>(pts, ids, options, lo, hi, finest, rounds, rank);
}

}  // namespace vseg
