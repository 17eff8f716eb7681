// KdTree build and queries; the contract and the tie rule are in kdtree.hpp.
//
// Search (Arya & Mount's incremental cell distance, as in FLANN-style kd-trees): descend to
// the child on q's side first; on the way back visit the far child only if the lower bound
//   D(cell) = (o_0^2 + o_1^2) + o_2^2,   o_a = gap between q and the cell along axis a
// does not exceed the current worst accepted distance. o_a is replaced (not accumulated)
// when an axis is split again, and every o_a is a rounded difference q_a - c with c a stored
// point coordinate, so by monotonicity of IEEE rounding D(cell) <= sq_dist(q, p) for every
// point p of the cell, bit for bit: pruning with "D > worst" never loses an exact tie.
// Node bounds are floats rounded outwards, so lo > hi can happen when the children touch;
// a gap of the wrong sign is clamped to 0 (q is then inside the far slab).
//
// Node shape does not depend on the data: a node of `count` points splits into count/2 and
// count - count/2, so subtree sizes (in nodes) are known before a subtree is built, every
// node's index is fixed in advance, and the top levels are built by OpenMP tasks into
// pre-sized arrays without changing the result.
//
// The search is memory-latency bound (in a profile most samples sit on the first load of a
// node and of a leaf's first point), so the layout choices aim at fewer and earlier loads:
// the right child is prefetched on entering a node, node bounds are floats (16-byte nodes
// instead of 24), and a leaf's points are packed x,y,z (one memory stream per leaf; three
// SoA arrays were no faster). The default leaf size, 16, is the smallest of the fastest in
// bench_kdtree --sweep (single-thread random-order nearest queries on uniform points). The
// figures behind these choices are in paper/measurements_from_code_comments.md (src/spatial).
#include "spatial/kdtree.hpp"

#include <omp.h>

#include <cmath>
#include <string>

#include "core/error.hpp"

namespace vseg {

namespace {

using Node = KdTree::Node;
constexpr std::uint32_t LEAF = KdTree::LEAF;

struct BuildItem {
  double c[3];
  PointId id;
};

// Number of nodes of the subtree over `count` points (count >= 1).
std::uint64_t subtree_nodes(std::uint64_t count, std::uint32_t leaf) {
  if (count <= leaf) return 1;
  std::uint64_t l = count / 2;
  return 1 + subtree_nodes(l, leaf) + subtree_nodes(count - l, leaf);
}

// Float rounding towards +inf / -inf: node bounds stay on the safe side of the points.
float float_up(double v) {
  float f = float(v);
  return double(f) < v ? std::nextafter(f, std::numeric_limits<float>::infinity()) : f;
}
float float_down(double v) {
  float f = float(v);
  return double(f) > v ? std::nextafter(f, -std::numeric_limits<float>::infinity()) : f;
}

// Subtrees with more points than this are built as separate OpenMP tasks.
constexpr std::size_t TASK_MIN_POINTS = 1 << 16;

struct Builder {
  BuildItem* items;
  Node* nodes;
  std::uint32_t leaf;

  void build(std::uint32_t u, std::size_t begin, std::size_t end) {
    std::size_t count = end - begin;
    if (count <= leaf) {
      nodes[u] = Node{0, 0, std::uint32_t(begin), LEAF | std::uint32_t(count)};
      return;
    }
    double lo[3], hi[3];
    for (int a = 0; a < 3; ++a) lo[a] = hi[a] = items[begin].c[a];
    for (std::size_t i = begin + 1; i < end; ++i)
      for (int a = 0; a < 3; ++a) {
        double v = items[i].c[a];
        lo[a] = v < lo[a] ? v : lo[a];
        hi[a] = v > hi[a] ? v : hi[a];
      }
    int ax = 0;  // widest extent; ties to the lowest axis
    for (int a = 1; a < 3; ++a)
      if (hi[a] - lo[a] > hi[ax] - lo[ax]) ax = a;
    std::size_t mid = begin + count / 2;
    std::nth_element(items + begin, items + mid, items + end,
                     [ax](const BuildItem& p, const BuildItem& q) {
                       return p.c[ax] < q.c[ax] || (p.c[ax] == q.c[ax] && p.id < q.id);
                     });
    double left_max = items[begin].c[ax];
    for (std::size_t i = begin + 1; i < mid; ++i)
      left_max = items[i].c[ax] > left_max ? items[i].c[ax] : left_max;
    std::uint32_t right = u + 1 + std::uint32_t(subtree_nodes(mid - begin, leaf));
    nodes[u] = Node{float_up(left_max), float_down(items[mid].c[ax]), right, std::uint32_t(ax)};
    if (count >= TASK_MIN_POINTS) {
#pragma omp task default(shared) firstprivate(u, begin, mid)
      build(u + 1, begin, mid);
      build(right, mid, end);
#pragma omp taskwait
    } else {
      build(u + 1, begin, mid);
      build(right, mid, end);
    }
  }
};

int resolve_threads(int threads) { return threads > 0 ? threads : omp_get_max_threads(); }

// ---- nearest: recursive near-first descent ----------------------------------------------
template <bool Exclude>
struct NearestSearch {
  const Node* nodes;
  const double* xyz;
  const PointId* ids;
  double q0, q1, q2;
  PointId ex;
  double off2[3];  // squared per-axis gap between q and the current cell
  double bd;       // best squared distance so far
  PointId bid;     // its id

  void scan_leaf(const Node& n) {
    std::uint32_t s = n.a, e = n.a + (n.b & ~LEAF);
    for (; s < e; ++s) {
      const double* p = xyz + 3 * std::size_t(s);
      double d2 = sq_dist(p[0], p[1], p[2], q0, q1, q2);
      if (d2 <= bd) {
        PointId id = ids[s];
        if ((d2 < bd || id < bid) && (!Exclude || id != ex)) {
          bd = d2;
          bid = id;
        }
      }
    }
  }

  void visit(std::uint32_t u) {
    const Node& n = nodes[u];
    if (n.b & LEAF) {
      scan_leaf(n);
      return;
    }
    __builtin_prefetch(nodes + n.a);
    const KdTree::Descent dsc = KdTree::descend(n, u, q0, q1, q2);
    const int ax = dsc.axis;
    const std::uint32_t near_c = dsc.near, far_c = dsc.far;
    const double cut = dsc.gap;
    visit(near_c);
    double save = off2[ax];
    off2[ax] = cut * cut;
    double bound = (off2[0] + off2[1]) + off2[2];
    if (bound <= bd) visit(far_c);
    off2[ax] = save;
  }
};

// Squared gap per axis between q and the box [lo, hi] (0 inside).
void box_gaps(const double q[3], const double lo[3], const double hi[3], double off2[3]) {
  for (int a = 0; a < 3; ++a) {
    double g = q[a] < lo[a] ? q[a] - lo[a] : (q[a] > hi[a] ? q[a] - hi[a] : 0.0);
    off2[a] = g * g;
  }
}

// ---- k nearest: the same descent, a sorted array of the k best --------------------------
struct KnnSearch {
  const Node* nodes;
  const double* xyz;
  const PointId* ids;
  double q0, q1, q2;
  std::uint32_t k;
  Neighbor* best;      // best[0 .. count), sorted by (d2, id)
  std::uint32_t count;
  double off2[3];

  double worst() const {
    return count < k ? std::numeric_limits<double>::infinity() : best[k - 1].d2;
  }
  void offer(Neighbor c) {
    if (count == k && !neighbor_less(c, best[k - 1])) return;
    std::uint32_t i = count < k ? count++ : k - 1;
    while (i > 0 && neighbor_less(c, best[i - 1])) {
      best[i] = best[i - 1];
      --i;
    }
    best[i] = c;
  }
  void visit(std::uint32_t u) {
    const Node& n = nodes[u];
    if (n.b & LEAF) {
      std::uint32_t s = n.a, e = n.a + (n.b & ~LEAF);
      for (; s < e; ++s) {
        const double* p = xyz + 3 * std::size_t(s);
        double d2 = sq_dist(p[0], p[1], p[2], q0, q1, q2);
        if (d2 <= worst()) offer({ids[s], d2});
      }
      return;
    }
    const KdTree::Descent dsc = KdTree::descend(n, u, q0, q1, q2);
    const int ax = dsc.axis;
    const std::uint32_t near_c = dsc.near, far_c = dsc.far;
    const double cut = dsc.gap;
    visit(near_c);
    double save = off2[ax];
    off2[ax] = cut * cut;
    double bound = (off2[0] + off2[1]) + off2[2];
    if (bound <= worst()) visit(far_c);
    off2[ax] = save;
  }
};

// ---- radius: every point with d2 <= r2 ---------------------------------------------------
struct RadiusSearch {
  const Node* nodes;
  const double* xyz;
  const PointId* ids;
  double q0, q1, q2;
  double r2;
  std::vector<Neighbor>* out;
  double off2[3];

  void visit(std::uint32_t u) {
    const Node& n = nodes[u];
    if (n.b & LEAF) {
      std::uint32_t s = n.a, e = n.a + (n.b & ~LEAF);
      for (; s < e; ++s) {
        const double* p = xyz + 3 * std::size_t(s);
        double d2 = sq_dist(p[0], p[1], p[2], q0, q1, q2);
        if (d2 <= r2) out->push_back({ids[s], d2});
      }
      return;
    }
    const KdTree::Descent dsc = KdTree::descend(n, u, q0, q1, q2);
    const int ax = dsc.axis;
    const std::uint32_t near_c = dsc.near, far_c = dsc.far;
    const double cut = dsc.gap;
    visit(near_c);
    double save = off2[ax];
    off2[ax] = cut * cut;
    double bound = (off2[0] + off2[1]) + off2[2];
    if (bound <= r2) visit(far_c);
    off2[ax] = save;
  }
};

}  // namespace

// ---- construction --------------------------------------------------------------------------

KdTree::KdTree(const Points& pts, KdTreeOptions opt) : leaf_size_(opt.leaf_size) {
  build(pts.x.data(), pts.y.data(), pts.z.data(), pts.size());
}

KdTree::KdTree(const double* x, const double* y, const double* z, std::size_t n,
               KdTreeOptions opt)
    : leaf_size_(opt.leaf_size) {
  build(x, y, z, n);
}

void KdTree::build(const double* x, const double* y, const double* z, std::size_t n) {
  if (leaf_size_ == 0) throw Error("KdTree: leaf_size must be at least 1");
  if (n >= std::size_t(NO_POINT))
    throw Error("KdTree: " + std::to_string(n) + " points exceed the 32-bit id limit");
  if (n == 0) return;
  std::uint64_t num_nodes = subtree_nodes(n, leaf_size_);
  if (num_nodes >= std::uint64_t(NO_POINT))
    throw Error("KdTree: too many nodes for 32-bit indices; raise leaf_size");

  std::vector<BuildItem> items(n);
  bool finite = true;
#pragma omp parallel for schedule(static) reduction(&& : finite)
  for (std::size_t i = 0; i < n; ++i) {
    items[i] = BuildItem{{x[i], y[i], z[i]}, PointId(i)};
    finite = finite && std::isfinite(x[i]) && std::isfinite(y[i]) && std::isfinite(z[i]);
  }
  if (!finite) throw Error("KdTree: input points contain NaN or infinite coordinates");
  for (int a = 0; a < 3; ++a) bmin_[a] = bmax_[a] = items[0].c[a];
  for (std::size_t i = 1; i < n; ++i)
    for (int a = 0; a < 3; ++a) {
      bmin_[a] = std::min(bmin_[a], items[i].c[a]);
      bmax_[a] = std::max(bmax_[a], items[i].c[a]);
    }

  nodes_.assign(num_nodes, Node{});
  Builder b{items.data(), nodes_.data(), leaf_size_};
#pragma omp parallel
#pragma omp single nowait
  b.build(0, 0, n);

  xyz_.resize(3 * n);
  id_.resize(n);
  slot_.resize(n);
#pragma omp parallel for schedule(static)
  for (std::size_t s = 0; s < n; ++s) {
    xyz_[3 * s + 0] = items[s].c[0];
    xyz_[3 * s + 1] = items[s].c[1];
    xyz_[3 * s + 2] = items[s].c[2];
    id_[s] = items[s].id;
    slot_[items[s].id] = std::uint32_t(s);
  }
}

Vec3 KdTree::point(PointId id) const {
  if (id >= size()) throw Error("KdTree::point: id " + std::to_string(id) + " out of range");
  std::size_t s = slot_[id];
  return {xyz_[3 * s], xyz_[3 * s + 1], xyz_[3 * s + 2]};
}

// ---- single queries ------------------------------------------------------------------------

template <bool Exclude>
Neighbor KdTree::nearest_impl(const double q[3], PointId exclude) const {
  if (empty()) return {};
  NearestSearch<Exclude> s{nodes_.data(), xyz_.data(), id_.data(), q[0], q[1], q[2], exclude,
                           {0, 0, 0}, std::numeric_limits<double>::infinity(), NO_POINT};
  box_gaps(q, bmin_, bmax_, s.off2);
  s.visit(0);
  return {s.bid, s.bd};
}

Neighbor KdTree::nearest(Vec3 q) const {
  double qq[3] = {q.x, q.y, q.z};
  return nearest_impl<false>(qq, NO_POINT);
}

Neighbor KdTree::nearest_excluding(Vec3 q, PointId exclude) const {
  double qq[3] = {q.x, q.y, q.z};
  return nearest_impl<true>(qq, exclude);
}

void KdTree::knn_impl(const double q[3], std::uint32_t k, Neighbor* best) const {
  std::uint32_t got = 0;
  if (!empty() && k > 0) {
    KnnSearch s{nodes_.data(), xyz_.data(), id_.data(), q[0], q[1], q[2], k, best, 0, {0, 0, 0}};
    box_gaps(q, bmin_, bmax_, s.off2);
    s.visit(0);
    got = s.count;
  }
  for (std::uint32_t i = got; i < k; ++i) best[i] = Neighbor{};
}

void KdTree::knn(Vec3 q, std::uint32_t k, std::vector<Neighbor>& out) const {
  double qq[3] = {q.x, q.y, q.z};
  std::uint32_t kk = std::uint32_t(std::min<std::size_t>(k, size()));
  out.resize(kk);
  knn_impl(qq, kk, out.data());
}

void KdTree::radius_impl(const double q[3], double r2, std::vector<Neighbor>& out) const {
  if (empty()) return;
  RadiusSearch s{nodes_.data(), xyz_.data(), id_.data(), q[0], q[1], q[2], r2, &out, {0, 0, 0}};
  box_gaps(q, bmin_, bmax_, s.off2);
  if ((s.off2[0] + s.off2[1]) + s.off2[2] <= r2) s.visit(0);
}

void KdTree::radius(Vec3 q, double r, std::vector<Neighbor>& out, bool sorted) const {
  out.clear();
  if (!(r >= 0)) return;
  double qq[3] = {q.x, q.y, q.z};
  radius_impl(qq, r * r, out);
  if (sorted) std::sort(out.begin(), out.end(), neighbor_less);
}

// ---- batch queries -------------------------------------------------------------------------

std::uint32_t KdTree::leaf_of(const double q[3]) const {
  std::uint32_t u = 0;
  const Node* nodes = nodes_.data();
  while (!(nodes[u].b & LEAF)) {
    const Node& n = nodes[u];
    double qa = q[n.b];
    u = (qa - double(n.lo)) + (qa - double(n.hi)) < 0 ? u + 1 : n.a;
  }
  return u;
}

void KdTree::spatial_order(const double* qx, const double* qy, const double* qz,
                           std::size_t m, std::vector<std::uint32_t>& order,
                           int threads) const {
  if (m >= std::size_t(NO_POINT))
    throw Error("KdTree::spatial_order: " + std::to_string(m) + " queries exceed 32-bit ids");
  order.resize(m);
  if (empty()) {
    for (std::size_t i = 0; i < m; ++i) order[i] = std::uint32_t(i);
    return;
  }
  // Key = pre-order index of the leaf holding the query; a counting sort by key is stable,
  // so queries inside one leaf keep the caller's order.
  std::vector<std::uint32_t> key(m);
  int nt = resolve_threads(threads);
#pragma omp parallel for schedule(static) num_threads(nt)
  for (std::size_t i = 0; i < m; ++i) {
    double q[3] = {qx[i], qy[i], qz[i]};
    key[i] = leaf_of(q);
  }
  std::vector<std::uint32_t> start(nodes_.size() + 1, 0);
  for (std::size_t i = 0; i < m; ++i) ++start[key[i] + 1];
  for (std::size_t u = 0; u < nodes_.size(); ++u) start[u + 1] += start[u];
  for (std::size_t i = 0; i < m; ++i) order[start[key[i]]++] = std::uint32_t(i);
}

void KdTree::nearest_batch(const double* qx, const double* qy, const double* qz,
                           std::size_t m, Neighbor* out, const PointId* exclude,
                           int threads) const {
  std::vector<std::uint32_t> order;
  spatial_order(qx, qy, qz, m, order, threads);
  int nt = resolve_threads(threads);
#pragma omp parallel for schedule(dynamic, 1024) num_threads(nt)
  for (std::size_t j = 0; j < m; ++j) {
    std::uint32_t i = order[j];
    double q[3] = {qx[i], qy[i], qz[i]};
    out[i] = exclude ? nearest_impl<true>(q, exclude[i]) : nearest_impl<false>(q, NO_POINT);
  }
}

void KdTree::knn_batch(const double* qx, const double* qy, const double* qz, std::size_t m,
                       std::uint32_t k, Neighbor* out, int threads) const {
  std::vector<std::uint32_t> order;
  spatial_order(qx, qy, qz, m, order, threads);
  std::uint32_t kk = std::uint32_t(std::min<std::size_t>(k, size()));
  int nt = resolve_threads(threads);
#pragma omp parallel for schedule(dynamic, 512) num_threads(nt)
  for (std::size_t j = 0; j < m; ++j) {
    std::uint32_t i = order[j];
    double q[3] = {qx[i], qy[i], qz[i]};
    Neighbor* row = out + std::size_t(i) * k;
    knn_impl(q, kk, row);
    for (std::uint32_t c = kk; c < k; ++c) row[c] = Neighbor{};
  }
}

void KdTree::radius_batch(const double* qx, const double* qy, const double* qz,
                          std::size_t m, double r, std::vector<std::uint64_t>& offsets,
                          std::vector<Neighbor>& out, bool sorted, int threads) const {
  offsets.assign(m + 1, 0);
  out.clear();
  if (!(r >= 0) || m == 0) return;
  double r2 = r * r;
  std::vector<std::uint32_t> order;
  spatial_order(qx, qy, qz, m, order, threads);
  int nt = resolve_threads(threads);
  // Pass 1: each thread answers a contiguous block of the spatial order into its own buffer
  // and records per-query counts; pass 2 copies the buffers into caller order.
  std::vector<std::vector<Neighbor>> buf(nt);
  std::vector<std::uint64_t> first(m);  // index of query order[j]'s answers in its buffer
  std::vector<int> owner(m);
#pragma omp parallel num_threads(nt)
  {
    int t = omp_get_thread_num();
    std::vector<Neighbor>& b = buf[t];
#pragma omp for schedule(static)
    for (std::size_t j = 0; j < m; ++j) {
      std::uint32_t i = order[j];
      double q[3] = {qx[i], qy[i], qz[i]};
      std::size_t before = b.size();
      radius_impl(q, r2, b);
      if (sorted) std::sort(b.begin() + std::ptrdiff_t(before), b.end(), neighbor_less);
      first[i] = before;
      owner[i] = t;
      offsets[i + 1] = b.size() - before;
    }
  }
  for (std::size_t i = 0; i < m; ++i) offsets[i + 1] += offsets[i];
  out.resize(offsets[m]);
#pragma omp parallel for schedule(static) num_threads(nt)
  for (std::size_t i = 0; i < m; ++i) {
    const Neighbor* src = buf[owner[i]].data() + first[i];
    std::copy(src, src + (offsets[i + 1] - offsets[i]), out.begin() + std::ptrdiff_t(offsets[i]));
  }
}

}  // namespace vseg
