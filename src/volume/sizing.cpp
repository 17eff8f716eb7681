// Sizing field by propagation of minimising edge points (eq. 4.5), normalisation (eq. 5.1)
// and the control-space pipeline; see sizing.hpp for the math and the error bound.
#include "volume/sizing.hpp"

#include <omp.h>
#ifdef __linux__
#include <sys/mman.h>
#include <unistd.h>
#endif

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <utility>

#include "core/report.hpp"
#include "volume/edt.hpp"
#include "volume/lfs.hpp"

namespace vseg {

namespace detail {

// Sorts voxel indices below 2^bits ascending: std::sort for short lists, else an LSD radix
// sort in passes of at most 11 bits (a 2048-entry count table stays in L1) through `tmp`.
// Integers, so the order is the one std::sort gives; the radix passes cost O(n) where the
// buckets of a large volume hold 10^5-10^6 entries.
void sort_voxel_indices(std::vector<std::uint32_t>& v, std::vector<std::uint32_t>& tmp, int bits) {
  const std::size_t n = v.size();
  if (n < 4096) {
    std::sort(v.begin(), v.end());
    return;
  }
  const int passes = std::max(1, (bits + 10) / 11);
  const int width = (bits + passes - 1) / passes;
  const std::uint32_t mask = (std::uint32_t(1) << width) - 1;
  std::vector<std::uint32_t> count(std::size_t(mask) + 2);
  tmp.resize(n);
  for (int pass = 0; pass < passes; ++pass) {
    const int shift = pass * width;
    std::fill(count.begin(), count.end(), 0);
    for (std::uint32_t x : v) ++count[((x >> shift) & mask) + 1];
    for (std::size_t d = 1; d < count.size(); ++d) count[d] += count[d - 1];
    for (std::uint32_t x : v) tmp[count[(x >> shift) & mask]++] = x;
    v.swap(tmp);
  }
}

}  // namespace detail

namespace {

constexpr std::uint32_t NONE = std::numeric_limits<std::uint32_t>::max();

// Gives the whole pages inside [p, p + bytes) back to the system: for a buffer that is only
// freed afterwards, never read again (its pages would read as zeros). Keeps the peak memory
// of a copy out of a big buffer near the size of the larger of the two (Linux; elsewhere a
// no-op).
void release_pages(void* p, std::size_t bytes) {
#ifdef __linux__
  const std::uintptr_t page = std::uintptr_t(sysconf(_SC_PAGESIZE));
  const std::uintptr_t a = (std::uintptr_t(p) + page - 1) / page * page;
  const std::uintptr_t b = (std::uintptr_t(p) + bytes) / page * page;
  if (b > a) madvise(reinterpret_cast<void*>(a), b - a, MADV_DONTNEED);
#else
  (void)p, (void)bytes;
#endif
}

// rho = max over directions of (shortest 26-path length) / (Euclidean length): the path
// uses min(|a|,|b|,|c|) body diagonals, then face diagonals, then axis steps.
double chamfer26_ratio(Vec3 s) {
  double best = 1;
  const int n = 64;
  for (int u = 0; u <= n; ++u)
    for (int v = 0; v <= n; ++v) {
      // direction in index units, all components >= 0 (the grid is symmetric)
      const double d[3] = {1.0, double(u) / n, double(v) / n};
      for (int perm = 0; perm < 3; ++perm) {
        const double a[3] = {d[perm], d[(perm + 1) % 3], d[(perm + 2) % 3]};
        int o[3] = {0, 1, 2};
        std::sort(o, o + 3, [&](int x, int y) { return a[x] > a[y]; });
        const double lo = a[o[2]], mid = a[o[1]], hi = a[o[0]];
        auto len = [&](std::initializer_list<int> axes) {
          double q = 0;
          for (int ax : axes) q += s[ax] * s[ax];
          return std::sqrt(q);
        };
        const double L = lo * len({o[0], o[1], o[2]}) + (mid - lo) * len({o[0], o[1]}) + (hi - mid) * len({o[0]});
        const double E = std::sqrt(std::pow(a[0] * s[0], 2) + std::pow(a[1] * s[1], 2) + std::pow(a[2] * s[2], 2));
        best = std::max(best, L / E);
      }
    }
  return best;
}

// Label-correcting propagation of minimising sources with a bucket queue (Dial's
// algorithm with buckets of width w, re-insertion on every improvement). A popped voxel
// offers its source S to its 26 neighbours P, which take it when
//   K |S - P| + lfs(S) < h(P).
// Every improvement re-queues the voxel, so at the end every voxel has offered its final
// source to all its neighbours: h(P) <= K |S(Q) - P| + lfs(S(Q)) <= h(Q) + K |PQ| for all
// 26-neighbours, the fixed point behind the error bound in sizing.hpp. Bucket order is
// only approximately increasing (within w); that costs re-insertions, not accuracy.
// The queue replaced repeated rounds of six-direction row sweeps, which on a real edge mask
// needed many rounds to converge and far more CPU time (figures:
// paper/measurements_from_code_comments.md).
struct EdgePoint {
  double x, y, z, lfs;  // mm (grid frame), packed: one cache line fetch per relaxation
};

// Value and source of one voxel side by side: a relaxation reads both, so one cache line
// serves 8 voxels instead of two arrays (double h + u32 source) serving 8 and 16. h is
// stored in float, the output type; candidates are evaluated and compared in double, and
// float rounding (< 2^-24 h) is far below the propagation tolerance (1e-3 s_min).
struct Cell {
  float h;
  std::uint32_t src;
};

struct Propagator {
  std::int64_t nx, ny, nz;
  double sx, sy, sz, K;
  const EdgePoint* ep;
  Cell* C;
  bool seeded_nearest = false;  // every voxel holds its nearest edge voxel (initial queue filter)
  int threads = 0;              // of the slab phases; 0: every OpenMP thread
  std::uint64_t pushes = 0;

  // Offers the source e of voxel q (at i, j, k) to neighbour p (at pi, pj, pk); queues p
  // on improvement.
  template <class Push>
  inline void offer(std::uint32_t e, const EdgePoint& S, std::size_t p, std::int64_t pi, std::int64_t pj,
                    std::int64_t pk, float hq, double tol, Push&& push) {
    // Only "downstream" neighbours (h(P) > h(Q)) are offered Q's source: for the others
    // h(P) <= h(Q) <= h(Q) + K |PQ| holds already, so the fixed point (and the bound) is
    // unchanged, and the skipped offers make `vseg sizing --mask` markedly cheaper with the
    // same field (figures: paper/measurements_from_code_comments.md).
    const Cell cp = C[p];
    if (cp.h <= hq || cp.src == e) return;
    // Reject without a square root: K d + lfs < H - tol  <=>  K^2 d^2 < (H - tol - lfs)^2.
    const double room = double(cp.h) - tol - S.lfs;
    if (!(room > 0)) return;
    const double dx = S.x - double(pi) * sx, dy = S.y - double(pj) * sy, dz = S.z - double(pk) * sz;
    const double d2 = dx * dx + dy * dy + dz * dz;
    if (K * K * d2 >= room * room) return;
    const double v = K * std::sqrt(d2) + S.lfs;
    if (v < double(cp.h) - tol) {
      const float hv = float(v);
      C[p] = {hv, e};
      push(p, hv);
    }
  }

  // One slab of z-slices [z0, z1) with its own bucket queue, and an outbox of the
  // insertions it makes into other slabs (delivered between phases).
  struct Slab {
    std::int64_t z0 = 0, z1 = 0;
    std::vector<std::vector<std::uint32_t>> buckets;
    std::vector<std::uint32_t> cur, scratch;
    std::vector<std::pair<std::uint32_t, std::uint32_t>> outbox;  // (voxel, bucket)
    std::uint64_t pushes = 0;
    void add(std::size_t bucket, std::uint32_t p) {
      if (bucket >= buckets.size()) buckets.resize(bucket + 1);
      buckets[bucket].push_back(p);
      ++pushes;
    }
    bool has(std::size_t bucket) const { return bucket < buckets.size() && !buckets[bucket].empty(); }
  };

  // Slab-parallel form of the queue: the volume is cut into NS slabs of >= 2 slices along z,
  // NS a function of nz only. Bucket b is drained in rounds of two phases, the even slabs
  // then the odd ones; within a phase every slab drains its own bucket b sequentially, in
  // index order. A pop in slab s writes cells of slabs s-1, s, s+1 only, and with slabs of
  // >= 2 slices the cells read or written by two slabs of the same parity are disjoint, so
  // the slabs of a phase run concurrently and the result is the same for any number of
  // threads. Insertions into another slab go to the writer's outbox and are delivered, in
  // slab order, after the phase. The fixed point at the end is the one of the sequential
  // queue (every improved voxel is popped and offers its final source), hence the same
  // error bound.
  void run(double w, double tol) {
    // The bucket of a stored (float) value, so that the stale-entry test below agrees.
    auto bucket_of = [&](float h) { return std::size_t(double(h) / w); };
    const int nt = threads > 0 ? threads : omp_get_max_threads();
    const std::uint32_t unx = std::uint32_t(nx), uny = std::uint32_t(ny);
    const std::int64_t nv = nx * ny * nz, slice = nx * ny;
    int index_bits = 1;
    while (index_bits < 32 && (std::int64_t(1) << index_bits) < nv) ++index_bits;
    const std::int64_t NS = std::max<std::int64_t>(1, std::min<std::int64_t>(16, nz / 2));
    std::vector<Slab> slabs(static_cast<std::size_t>(NS));
    std::vector<std::uint8_t> slab_of_z(static_cast<std::size_t>(nz));
    for (std::int64_t s = 0; s < NS; ++s) {
      slabs[std::size_t(s)].z0 = nz * s / NS;
      slabs[std::size_t(s)].z1 = nz * (s + 1) / NS;
      for (std::int64_t z = slabs[std::size_t(s)].z0; z < slabs[std::size_t(s)].z1; ++z) slab_of_z[std::size_t(z)] = std::uint8_t(s);
    }
    // Initial queue: only voxels with a 26-neighbour of another source (a voxel inside its
    // source's region has nothing to offer). This alone saves few queue insertions on a real
    // edge mask, since most voxels border another source's region (figures:
    // paper/measurements_from_code_comments.md). When every voxel was seeded with its
    // nearest edge voxel (exact EDT), a neighbour P of Q is also passed over when its source's
    // lfs is <= that of Q's source S_Q: P's seed S_P is nearest to P, so
    //   K |S_Q - P| + lfs(S_Q) >= K |S_P - P| + lfs(S_P) = seeded h(P) >= h(P) now,
    // and Q's offer would be refused (it must win by tol, far above the float rounding of the
    // seed). Then only voxels next to a source of larger lfs are queued; the others are
    // queued later if and when they improve, as before.
#pragma omp parallel for schedule(dynamic, 1) num_threads(nt)
    for (std::int64_t s = 0; s < NS; ++s) {
      Slab& S = slabs[std::size_t(s)];
      for (std::int64_t k = S.z0; k < S.z1; ++k)
        for (std::int64_t j = 0; j < ny; ++j)
          for (std::int64_t i = 0; i < nx; ++i) {
            const std::size_t n = std::size_t(i + nx * (j + ny * k));
            const std::uint32_t e = C[n].src;
            if (e == NONE) continue;
            bool f = false;
            for (std::int64_t dk = -1; dk <= 1 && !f; ++dk)
              for (std::int64_t dj = -1; dj <= 1 && !f; ++dj)
                for (std::int64_t di = -1; di <= 1; ++di) {
                  const std::int64_t a = i + di, b = j + dj, c = k + dk;
                  if (a < 0 || b < 0 || c < 0 || a >= nx || b >= ny || c >= nz) continue;
                  const std::uint32_t o = C[std::size_t(a + nx * (b + ny * c))].src;
                  if (o != e && (!seeded_nearest || o == NONE || ep[o].lfs > ep[e].lfs)) {
                    f = true;
                    break;
                  }
                }
            if (f) S.add(bucket_of(C[n].h), std::uint32_t(n));
          }
    }
    // The 26 neighbour offsets, as (di, dj, dk) and as a linear index delta.
    int od[26][3];
    std::int64_t ol[26];
    int no = 0;
    for (int dk = -1; dk <= 1; ++dk)
      for (int dj = -1; dj <= 1; ++dj)
        for (int di = -1; di <= 1; ++di)
          if (di || dj || dk) {
            od[no][0] = di;
            od[no][1] = dj;
            od[no][2] = dk;
            ol[no] = di + nx * (dj + ny * dk);
            ++no;
          }
    // Software prefetch of the 3x3 rows of cells around a voxel popped PREFETCH entries
    // later (bucket order is scattered in space).
    constexpr std::size_t PREFETCH = 8;
    auto prefetch_around = [&](std::uint32_t q) {
      for (std::int64_t dk = -slice; dk <= slice; dk += slice)
        for (std::int64_t dj = -nx; dj <= nx; dj += nx) {
          const std::int64_t c = std::clamp<std::int64_t>(std::int64_t(q) + dk + dj, 1, nv - 2);
          __builtin_prefetch(C + c - 1);
          __builtin_prefetch(C + c + 1);
        }
    };
    // Drains bucket b of slab s (re-insertions into b of the same slab included).
    auto drain = [&](Slab& S, std::size_t b, std::int64_t s) {
      auto push = [&](std::size_t p, float v) {
        const std::size_t nb = std::max(bucket_of(v), b);
        const std::int64_t ps = slab_of_z[p / std::size_t(slice)];
        if (ps == s)
          S.add(nb, std::uint32_t(p));
        else
          S.outbox.emplace_back(std::uint32_t(p), std::uint32_t(nb));
      };
      while (S.has(b)) {
        S.cur.swap(S.buckets[b]);
        S.buckets[b].clear();
        // A bucket is processed in index order: neighbouring pops then touch neighbouring
        // cells, most of them still in cache, which makes the propagation faster than in pop
        // order (figures: paper/measurements_from_code_comments.md).
        detail::sort_voxel_indices(S.cur, S.scratch, index_bits);
        const std::size_t ncur = S.cur.size();
        for (std::size_t t = 0; t < ncur; ++t) {
          if (t + PREFETCH < ncur) prefetch_around(S.cur[t + PREFETCH]);
          // The edge point of a pop a few entries ahead (its cell was prefetched above):
          // sources are scattered over #E x 32 bytes.
          if (t + PREFETCH / 2 < ncur) {
            const std::uint32_t e = C[S.cur[t + PREFETCH / 2]].src;
            if (e != NONE) __builtin_prefetch(ep + e);
          }
          const std::uint32_t q = S.cur[t];
          const Cell cq = C[q];
          if (bucket_of(cq.h) != b) continue;  // improved since it was queued here: stale entry
          const std::uint32_t e = cq.src;
          const EdgePoint E = ep[e];
          const float hq = cq.h;
          const std::uint32_t row = q / unx;
          const std::int64_t qi = q - row * unx, qj = row % uny, qk = row / uny;
          if (qi > 0 && qj > 0 && qk > 0 && qi + 1 < nx && qj + 1 < ny && qk + 1 < nz) {
            for (int o = 0; o < 26; ++o)
              offer(e, E, std::size_t(std::int64_t(q) + ol[o]), qi + od[o][0], qj + od[o][1], qk + od[o][2], hq, tol, push);
          } else {
            for (int o = 0; o < 26; ++o) {
              const std::int64_t i = qi + od[o][0], j = qj + od[o][1], k = qk + od[o][2];
              if (i < 0 || j < 0 || k < 0 || i >= nx || j >= ny || k >= nz) continue;
              offer(e, E, std::size_t(i + nx * (j + ny * k)), i, j, k, hq, tol, push);
            }
          }
        }
        S.cur.clear();
      }
    };
    auto deliver = [&] {
      for (Slab& S : slabs) {
        for (const auto& [p, nb] : S.outbox) slabs[slab_of_z[p / std::size_t(slice)]].add(nb, p);
        S.outbox.clear();
      }
    };
    constexpr std::size_t PARALLEL_ROUND = 16384;  // queue entries of a round worth two threads
    std::size_t nbuckets = 0;
    for (const Slab& S : slabs) nbuckets = std::max(nbuckets, S.buckets.size());
    for (std::size_t b = 0; b < nbuckets; ++b) {
      while (true) {
        bool any = false;
        for (const Slab& S : slabs) any = any || S.has(b);
        if (!any) break;
        // A round with little work runs its phases on one thread: most rounds re-drain a few
        // re-insertions, and there the fork and the barrier of a parallel phase (threads that
        // spin while waiting) cost more CPU time than the work. The phases' result does not
        // depend on the number of threads, so neither does the field.
        std::size_t work = 0;
        for (const Slab& S : slabs) work += S.has(b) ? S.buckets[b].size() : 0;
        const bool parallel = nt > 1 && work >= PARALLEL_ROUND;
        for (int parity = 0; parity < 2; ++parity) {
#pragma omp parallel for schedule(dynamic, 1) num_threads(nt) if (parallel)
          for (std::int64_t s = parity; s < NS; s += 2) drain(slabs[std::size_t(s)], b, s);
          deliver();
        }
      }
      for (Slab& S : slabs) {
        if (b < S.buckets.size()) std::vector<std::uint32_t>().swap(S.buckets[b]);
        nbuckets = std::max(nbuckets, S.buckets.size());
      }
    }
    for (const Slab& S : slabs) pushes += S.pushes;
  }
};

}  // namespace

namespace {

// sizing_field_eq45, with the nearest-edge map released (when release_nearest) once the
// voxels are seeded.
Volume<float> eq45(const Grid& g, const std::vector<std::uint32_t>& edge_voxels, const std::vector<float>& lfs,
                   double K, SizingStats* stats, const std::vector<std::uint32_t>* nearest_edge,
                   std::vector<std::uint32_t>* release_nearest) {
  if (edge_voxels.size() != lfs.size())
    throw Error("sizing_field: " + std::to_string(edge_voxels.size()) + " edge voxels but " +
                std::to_string(lfs.size()) + " lfs values");
  if (!(K >= 0) || !std::isfinite(K)) throw Error("sizing_field: K must be finite and >= 0, got " + std::to_string(K));
  if (g.num_voxels() >= (std::size_t(1) << 32))
    throw Error("sizing_field: volume exceeds 32-bit indices");
  const std::size_t nv = g.num_voxels(), ne = edge_voxels.size();
  const std::int64_t nx = g.nx(), ny = g.ny();
  std::vector<EdgePoint> ep(ne);
  const std::int64_t nz = g.nz();
  VoxelVector<Cell> C(nv);  // written in full below, in parallel
#pragma omp parallel for schedule(static)
  for (std::int64_t n = 0; n < std::int64_t(nv); ++n) C[std::size_t(n)] = {std::numeric_limits<float>::infinity(), NONE};
  for (std::size_t e = 0; e < ne; ++e) {
    const std::int64_t n = edge_voxels[e];
    if (std::size_t(n) >= nv) throw Error("sizing_field: edge voxel index " + std::to_string(n) + " outside the volume");
    ep[e] = {double(n % nx) * g.spacing.x, double((n / nx) % ny) * g.spacing.y, double(n / (nx * ny)) * g.spacing.z,
             double(lfs[e])};
    if (lfs[e] < C[std::size_t(n)].h) C[std::size_t(n)] = {lfs[e], std::uint32_t(e)};  // duplicates: keep the smaller lfs
  }
  if (nearest_edge) {
    if (nearest_edge->size() != nv)
      throw Error("sizing_field: nearest-edge map has " + std::to_string(nearest_edge->size()) + " voxels, expected " +
                  std::to_string(nv));
    // Seed every non-edge voxel n with the edge number of its nearest edge voxel f (the one
    // kept above for that voxel; edge voxels are final: their source is themselves). In
    // place, without a copy of the edge numbers: a cell is written only when it has no
    // source yet and its f is a source of the transform (nearest[f] == f) with a source
    // cell; such an f never has nearest[f] != f, and a cell with nearest[n] == n is never
    // written (its own source, NONE, is what it would read), so no thread reads a cell that
    // another one writes.
    const std::uint32_t* F = nearest_edge->data();
#pragma omp parallel for schedule(static)
    for (std::int64_t k = 0; k < nz; ++k)
      for (std::int64_t j = 0; j < ny; ++j)
        for (std::int64_t i = 0; i < nx; ++i) {
          const std::size_t n = std::size_t(i + nx * (j + ny * k));
          if (C[n].src != NONE) continue;
          const std::uint32_t f = F[n];
          if (f == NONE || f >= nv || F[f] != f) continue;
          const std::uint32_t e = C[f].src;
          if (e == NONE) continue;
          const double dx = ep[e].x - double(i) * g.spacing.x, dy = ep[e].y - double(j) * g.spacing.y,
                       dz = ep[e].z - double(k) * g.spacing.z;
          C[n] = {float(K * std::sqrt(dx * dx + dy * dy + dz * dz) + ep[e].lfs), e};
        }
  }
  if (release_nearest) std::vector<std::uint32_t>().swap(*release_nearest);
  Propagator P{nx, ny, nz, g.spacing.x, g.spacing.y, g.spacing.z, K, ep.data(), C.data(), nearest_edge != nullptr};
  const double hmin = std::min({g.spacing.x, g.spacing.y, g.spacing.z});
  // Improvements below tol = 1e-3 * (smallest spacing) are not propagated: near-ties between
  // many edge points (a flat edge sheet with equal lfs) otherwise re-queue voxels for gains
  // at the rounding level. This adds at most tol per voxel step to the bound in sizing.hpp,
  // i.e. 1e-3 d(S*, P) / s_min.
  // Bucket width K s_min (one axis step of the field's growth): sorted buckets make wide
  // buckets cheap, and the extra re-insertions are few, so it beats width K s_min / 2
  // (figures: paper/measurements_from_code_comments.md).
  if (ne > 0) P.run(std::max(K, 0.05) * hmin, 1e-3 * hmin);

  // h out of the cells, block by block; each block of cells is given back to the system
  // once copied (release_pages), so the copy adds no 4 bytes a voxel to the peak.
  Volume<float> h(g, uninitialized);
  constexpr std::int64_t BLOCK = std::int64_t(1) << 18;  // cells: 2 MiB
  const std::int64_t nblocks = (std::int64_t(nv) + BLOCK - 1) / BLOCK;
#pragma omp parallel for schedule(static)
  for (std::int64_t b = 0; b < nblocks; ++b) {
    const std::int64_t n0 = b * BLOCK, n1 = std::min<std::int64_t>(std::int64_t(nv), n0 + BLOCK);
    for (std::int64_t n = n0; n < n1; ++n) h.data[std::size_t(n)] = C[std::size_t(n)].h;
    release_pages(C.data() + n0, std::size_t(n1 - n0) * sizeof(Cell));
  }
  if (stats) {
    stats->pushes = P.pushes;
    stats->rho = chamfer26_ratio(g.spacing);
  }
  return h;
}

}  // namespace

Volume<float> sizing_field_eq45(const Grid& g, const std::vector<std::uint32_t>& edge_voxels,
                                const std::vector<float>& lfs, double K, SizingStats* stats,
                                const std::vector<std::uint32_t>* nearest_edge) {
  return eq45(g, edge_voxels, lfs, K, stats, nearest_edge, nullptr);
}

Volume<float> sizing_field_eq45(const Grid& g, const std::vector<std::uint32_t>& edge_voxels,
                                const std::vector<float>& lfs, double K, std::vector<std::uint32_t>&& nearest_edge,
                                SizingStats* stats) {
  return eq45(g, edge_voxels, lfs, K, stats, &nearest_edge, &nearest_edge);
}

CoarseSizingGrid coarse_sizing_grid(const Grid& g, double cell_mm) {
  CoarseSizingGrid c;
  const double s[3] = {g.spacing.x, g.spacing.y, g.spacing.z};
  double d2 = 0;
  for (int a = 0; a < 3; ++a) {
    const std::int64_t n = std::int64_t(g.dims[std::size_t(a)]);
    const double r = cell_mm > 0 ? std::floor(cell_mm / s[a] + 0.5) : 1.0;
    c.factor[a] = int(std::clamp(r, 1.0, double(std::max<std::int64_t>(1, n - 1))));
    c.nodes[a] = n <= 1 ? 1 : (n - 1 + c.factor[a] - 1) / c.factor[a] + 1;
    d2 += (c.factor[a] * s[a]) * (c.factor[a] * s[a]);
  }
  c.diagonal = std::sqrt(d2);
  return c;
}

double auto_sizing_cell_mm(const Grid& g, double L_min) {
  const double s = std::min({g.spacing.x, g.spacing.y, g.spacing.z});
  return L_min > 0 && s <= 0.5 * L_min ? L_min : 0.0;
}

Volume<float> sizing_field_eq45_coarse(const Grid& g, const std::vector<std::uint32_t>& edge_voxels,
                                       const std::vector<float>& lfs, double K, double cell_mm, SizingStats* stats,
                                       const std::vector<std::uint32_t>* nearest_edge) {
  if (edge_voxels.size() != lfs.size())
    throw Error("sizing_field: " + std::to_string(edge_voxels.size()) + " edge voxels but " +
                std::to_string(lfs.size()) + " lfs values");
  if (!(K >= 0) || !std::isfinite(K)) throw Error("sizing_field: K must be finite and >= 0, got " + std::to_string(K));
  if (g.num_voxels() >= (std::size_t(1) << 32))
    throw Error("sizing_field: volume exceeds 32-bit indices");
  const std::size_t nv = g.num_voxels(), ne = edge_voxels.size();
  if (nearest_edge && nearest_edge->size() != nv)
    throw Error("sizing_field: nearest-edge map has " + std::to_string(nearest_edge->size()) + " voxels, expected " +
                std::to_string(nv));
  const std::int64_t nx = g.nx(), ny = g.ny(), nz = g.nz();
  const CoarseSizingGrid cg = coarse_sizing_grid(g, cell_mm);
  const std::int64_t fx = cg.factor[0], fy = cg.factor[1], fz = cg.factor[2];
  const std::int64_t cx = cg.nodes[0], cy = cg.nodes[1], cz = cg.nodes[2];
  const double sx = g.spacing.x, sy = g.spacing.y, sz = g.spacing.z;
  // The edge number of every voxel (NONE off the edges; duplicates: the smaller lfs).
  VoxelVector<std::uint32_t> edge_of(nv);
#pragma omp parallel for schedule(static)
  for (std::int64_t n = 0; n < std::int64_t(nv); ++n) edge_of[std::size_t(n)] = NONE;
  std::vector<EdgePoint> ep(ne);
  for (std::size_t e = 0; e < ne; ++e) {
    const std::int64_t n = edge_voxels[e];
    if (std::size_t(n) >= nv) throw Error("sizing_field: edge voxel index " + std::to_string(n) + " outside the volume");
    ep[e] = {double(n % nx) * sx, double((n / nx) % ny) * sy, double(n / (nx * ny)) * sz, double(lfs[e])};
    std::uint32_t& o = edge_of[std::size_t(n)];
    if (o == NONE || lfs[e] < lfs[o]) o = std::uint32_t(e);
  }
  // Coarse nodes: voxel (fx I, fy J, fz K) of the fine grid (the last node may lie one
  // cell beyond the grid), same frame.
  const std::size_t ncn = std::size_t(cx * cy * cz);
  std::vector<Cell> C(ncn, Cell{std::numeric_limits<float>::infinity(), NONE});
  auto value = [&](std::uint32_t e, double x, double y, double z) {
    const double dx = ep[e].x - x, dy = ep[e].y - y, dz = ep[e].z - z;
    return K * std::sqrt(dx * dx + dy * dy + dz * dz) + ep[e].lfs;
  };
  auto offer_node = [&](std::int64_t I, std::int64_t J, std::int64_t L, std::uint32_t e) {
    Cell& c = C[std::size_t(I + cx * (J + cy * L))];
    const double v = value(e, double(I * fx) * sx, double(J * fy) * sy, double(L * fz) * sz);
    if (v < double(c.h)) c = {float(v), e};
  };
  // Every edge point is offered to the 8 corners of its coarse cell (in edge order, so the
  // result does not depend on threads) ...
  for (std::size_t e = 0; e < ne; ++e) {
    if (edge_of[edge_voxels[e]] != e) continue;
    const std::int64_t n = edge_voxels[e];
    const std::int64_t i = n % nx, j = (n / nx) % ny, k = n / (nx * ny);
    const std::int64_t I = i / fx, J = j / fy, L = k / fz;
    for (std::int64_t c = 0; c <= 1; ++c)
      for (std::int64_t b = 0; b <= 1; ++b)
        for (std::int64_t a = 0; a <= 1; ++a)
          offer_node(std::min(I + a, cx - 1), std::min(J + b, cy - 1), std::min(L + c, cz - 1), std::uint32_t(e));
  }
  // ... and every node inside the grid its voxel's nearest edge voxel.
  if (nearest_edge) {
#pragma omp parallel for schedule(static)
    for (std::int64_t L = 0; L < cz; ++L)
      for (std::int64_t J = 0; J < cy; ++J)
        for (std::int64_t I = 0; I < cx; ++I) {
          if (I * fx >= nx || J * fy >= ny || L * fz >= nz) continue;
          const std::uint32_t f = (*nearest_edge)[std::size_t(I * fx + nx * (J * fy + ny * L * fz))];
          if (f == NONE || f >= nv || edge_of[f] == NONE) continue;
          offer_node(I, J, L, edge_of[f]);
        }
  }
  Propagator P{cx, cy, cz, double(fx) * sx, double(fy) * sy, double(fz) * sz, K, ep.data(), C.data(), false};
  // A coarse grid of a few million nodes or less runs on one thread: its queue drains bucket
  // by bucket in rounds of two parallel phases, thousands of them, each a barrier; on the
  // 2-core machine under load the barriers cost more than the work (bench_mesher_labels'
  // image at 2 mm cells, 0.9M nodes: 0.46 s on 1 thread, 1.5-1.8 s on 2; load average 4).
  // The result does not depend on it.
  P.threads = ncn < (std::size_t(1) << 22) ? 1 : 0;
  const double hmin = std::min({double(fx) * sx, double(fy) * sy, double(fz) * sz});
  if (ne > 0) P.run(std::max(K, 0.05) * hmin, 1e-3 * hmin);

  // Fine pass: every voxel takes the best of the sources of its cell's 8 corners, of its
  // nearest edge voxel and of itself when it is an edge voxel, evaluated exactly.
  Volume<float> h(g, uninitialized);
#pragma omp parallel for schedule(dynamic, 1)
  for (std::int64_t k = 0; k < nz; ++k) {
    const std::int64_t L = k / fz;
    for (std::int64_t j = 0; j < ny; ++j) {
      const std::int64_t J = j / fy;
      for (std::int64_t I = 0; I * fx < nx; ++I) {
        std::uint32_t cand[8];
        int nc = 0;
        for (std::int64_t c = 0; c <= 1; ++c)
          for (std::int64_t b = 0; b <= 1; ++b)
            for (std::int64_t a = 0; a <= 1; ++a) {
              const std::uint32_t e =
                  C[std::size_t(std::min(I + a, cx - 1) + cx * (std::min(J + b, cy - 1) + cy * std::min(L + c, cz - 1)))].src;
              if (e == NONE) continue;
              bool dup = false;
              for (int t = 0; t < nc; ++t) dup = dup || cand[t] == e;
              if (!dup) cand[nc++] = e;
            }
        const std::int64_t i1 = std::min(nx, (I + 1) * fx);
        for (std::int64_t i = I * fx; i < i1; ++i) {
          const std::size_t n = std::size_t(i + nx * (j + ny * k));
          const double x = double(i) * sx, y = double(j) * sy, z = double(k) * sz;
          double best = std::numeric_limits<double>::infinity();
          for (int t = 0; t < nc; ++t) best = std::min(best, value(cand[t], x, y, z));
          if (nearest_edge) {
            const std::uint32_t f = (*nearest_edge)[n];
            if (f != NONE && f < nv && edge_of[f] != NONE) best = std::min(best, value(edge_of[f], x, y, z));
          }
          if (edge_of[n] != NONE) best = std::min(best, double(lfs[edge_of[n]]));
          h.data[n] = float(best);
        }
      }
    }
  }
  if (stats) {
    stats->pushes = P.pushes;
    stats->rho = chamfer26_ratio({double(fx) * sx, double(fy) * sy, double(fz) * sz});
    stats->coarse_diagonal = cg.diagonal;
  }
  return h;
}

double normalize_sizing(Volume<float>& h, double T_avg, double L_min) {
  double sum = 0;
  for (float v : h.data) sum += double(v);
  const double mean = h.data.empty() ? 0 : sum / double(h.data.size());
  if (T_avg > 0) {
    if (!(mean > 0) || !std::isfinite(mean))
      throw Error("normalize_sizing: mean of the sizing field is " + std::to_string(mean) + ", cannot normalise");
    const double f = T_avg / mean;
    for (float& v : h.data) v = float(double(v) * f);
  }
  const float lmin = float(L_min);
  for (float& v : h.data) v = std::max(v, lmin);
  return mean;
}

ControlSpace control_space(const Volume<std::uint8_t>& edges, const SizingParams& p) {
  ControlSpace cs;
  for (std::size_t n = 0; n < edges.data.size(); ++n)
    if (edges.data[n]) cs.edge_voxels.push_back(std::uint32_t(n));
  if (cs.edge_voxels.empty()) throw Error("control_space: the edge mask has no edge voxel");
  std::vector<std::uint32_t> nearest;
  {
    StageTimer t("edge distance");
    cs.edge_distance = edt(edges, &nearest);
  }
  {
    StageTimer t("medial axis");
    cs.medial = medial_axis(cs.edge_distance, nearest, p.medial);
  }
  if (!p.keep_intermediates) cs.edge_distance = Volume<float>();
  {
    StageTimer t("lfs");
    cs.lfs = local_feature_size(cs.medial, cs.edge_voxels);
  }
  if (!p.keep_intermediates) cs.medial = Volume<std::uint8_t>();
  {
    StageTimer t("sizing eq. 4.5");
    const double cell = p.coarse_cell_mm < 0 ? auto_sizing_cell_mm(edges.grid(), p.L_min) : p.coarse_cell_mm;
    cs.h_raw = cell > 0
                   ? sizing_field_eq45_coarse(edges.grid(), cs.edge_voxels, cs.lfs, p.K, cell, &cs.stats, &nearest)
                   : p.keep_intermediates
                         ? sizing_field_eq45(edges.grid(), cs.edge_voxels, cs.lfs, p.K, &cs.stats, &nearest)
                         : sizing_field_eq45(edges.grid(), cs.edge_voxels, cs.lfs, p.K, std::move(nearest), &cs.stats);
  }
  if (p.keep_intermediates)
    cs.h = cs.h_raw;
  else
    cs.h = std::move(cs.h_raw), cs.h_raw = Volume<float>();
  cs.stats.mean_raw = normalize_sizing(cs.h, p.T_avg, p.L_min);
  return cs;
}

}  // namespace vseg
