// BRIO + Hilbert-curve ordering (see spatial_sort.hpp).
#include "delaunay/spatial_sort.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <omp.h>

namespace vseg {

// Skilling, "Programming the Hilbert curve" (AIP Conf. Proc. 707, 2004): convert the axes
// to the "transposed" Hilbert index by undoing the excess work of the reflected Gray code
// level by level, then Gray-encode; the index is the bits of X[0], X[1], X[2] interleaved
// from the most significant level down.
std::uint64_t hilbert_index(std::uint32_t x, std::uint32_t y, std::uint32_t z, int bits) {
  std::uint32_t X[3] = {x, y, z};
  const std::uint32_t top = 1u << (bits - 1);
  for (std::uint32_t q = top; q > 1; q >>= 1) {
    const std::uint32_t p = q - 1;
    for (int i = 0; i < 3; ++i) {
      if (X[i] & q) {
        X[0] ^= p;  // invert the low bits of X[0]
      } else {      // exchange the low bits of X[0] and X[i]
        const std::uint32_t t = (X[0] ^ X[i]) & p;
        X[0] ^= t;
        X[i] ^= t;
      }
    }
  }
  X[1] ^= X[0];
  X[2] ^= X[1];
  std::uint32_t t = 0;
  for (std::uint32_t q = top; q > 1; q >>= 1)
    if (X[2] & q) t ^= q - 1;
  for (auto& c : X) c ^= t;
  std::uint64_t key = 0;
  for (int b = bits - 1; b >= 0; --b)
    for (int i = 0; i < 3; ++i) key = (key << 1) | ((X[i] >> b) & 1u);
  return key;
}

namespace {

struct Keyed {
  std::uint64_t key;
  std::uint32_t id;
};

// Stable LSD radix sort on the low `key_bits` bits, 11 bits per pass. With several threads
// each pass splits the array into equal contiguous chunks, one histogram per chunk; chunk c
// writes bucket b after chunks < c, so the result is the same for every thread count.
void radix_sort(std::vector<Keyed>& a, std::vector<Keyed>& tmp, int key_bits, int threads) {
  constexpr int kDigit = 11;
  constexpr std::size_t kBuckets = std::size_t(1) << kDigit;
  const std::size_t n = a.size();
  tmp.resize(n);
  const int T = n < 65536 ? 1 : std::max(1, threads);
  std::vector<std::size_t> count(kBuckets * std::size_t(T));
  for (int shift = 0; shift < key_bits; shift += kDigit) {
#pragma omp parallel num_threads(T) if (T > 1)
    {
      const int c = T > 1 ? omp_get_thread_num() : 0;
      const std::size_t lo = n * std::size_t(c) / std::size_t(T), hi = n * std::size_t(c + 1) / std::size_t(T);
      std::size_t* h = &count[kBuckets * std::size_t(c)];
      std::fill(h, h + kBuckets, 0);
      for (std::size_t i = lo; i < hi; ++i) ++h[(a[i].key >> shift) & (kBuckets - 1)];
#pragma omp barrier
#pragma omp single
      {
        std::size_t sum = 0;
        for (std::size_t b = 0; b < kBuckets; ++b)
          for (int t = 0; t < T; ++t) {
            std::size_t& x = count[kBuckets * std::size_t(t) + b];
            const std::size_t m = x;
            x = sum;
            sum += m;
          }
      }
      for (std::size_t i = lo; i < hi; ++i) tmp[h[(a[i].key >> shift) & (kBuckets - 1)]++] = a[i];
    }
    a.swap(tmp);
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
  const double cells = double((std::uint32_t(1) << bits) - 1);
  double scale[3];
  for (int i = 0; i < 3; ++i) scale[i] = hi[i] > lo[i] ? cells / (hi[i] - lo[i]) : 0.0;
  std::vector<Keyed> keyed(n), tmp;
  const std::int64_t nk = std::int64_t(n);
#pragma omp parallel for schedule(static) num_threads(threads) if (threads > 1 && n >= 65536)
  for (std::int64_t ks = 0; ks < nk; ++ks) {
    const std::size_t k = std::size_t(ks);
    const std::size_t v = first[k];
    std::uint32_t c[3];
    for (int i = 0; i < 3; ++i) {
      double q = (pts(v, i) - lo[i]) * scale[i];
      q = std::min(std::max(q, 0.0), cells);
      c[i] = std::uint32_t(q);
    }
    keyed[k] = {hilbert_index(c[0], c[1], c[2], bits), first[k]};
  }
  radix_sort(keyed, tmp, 3 * bits, threads);
  for (std::size_t k = 0; k < n; ++k) first[k] = keyed[k].id;
}

void brio_sort(const PointView& pts, std::vector<std::uint32_t>& ids, const SpatialSortOptions& options) {
  const std::size_t n = ids.size();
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
  if (!options.brio) {
    hilbert_sort(pts, ids.data(), ids.data() + n, lo, hi, bits_for(n), options.threads);
    return;
  }
  std::uint64_t state = options.seed;
  for (std::size_t i = n - 1; i > 0; --i) {  // Fisher-Yates
    const std::size_t j = std::size_t(splitmix64(state) % (i + 1));
    std::swap(ids[i], ids[j]);
  }
  std::size_t end = n;
  while (end > options.min_round) {
    const std::size_t mid = end / 2;
    hilbert_sort(pts, ids.data() + mid, ids.data() + end, lo, hi, bits_for(end - mid), options.threads);
    end = mid;
  }
  hilbert_sort(pts, ids.data(), ids.data() + end, lo, hi, bits_for(end));
}

}  // namespace vseg
