// Lab 03, reference solution: a textbook median-split kd-tree over flat arrays.
#include <algorithm>
#include <cmath>
#include <queue>
#include <vector>

#include "common/lab.hpp"
#include "lab.hpp"

namespace lab03 {
namespace {

struct Builder {
  const vseg::Points& p;
  KdTree& t;
  std::vector<std::uint32_t> idx;

  double coord(std::uint32_t i, int a) const { return a == 0 ? p.x[i] : a == 1 ? p.y[i] : p.z[i]; }

  std::uint32_t build(std::size_t begin, std::size_t end) {
    const std::uint32_t u = std::uint32_t(t.nodes.size());
    t.nodes.emplace_back();
    if (end - begin <= t.leaf_size) {
      KdTree::Node leaf;
      leaf.first = std::uint32_t(t.ids.size());
      leaf.count = std::uint32_t(end - begin);
      for (std::size_t s = begin; s < end; ++s) {
        const std::uint32_t i = idx[s];
        t.ids.push_back(i);
        t.xyz.insert(t.xyz.end(), {p.x[i], p.y[i], p.z[i]});
      }
      t.nodes[u] = leaf;
      return u;
    }
    double lo[3], hi[3];
    for (int a = 0; a < 3; ++a) lo[a] = hi[a] = coord(idx[begin], a);
    for (std::size_t s = begin + 1; s < end; ++s)
      for (int a = 0; a < 3; ++a) {
        lo[a] = std::min(lo[a], coord(idx[s], a));
        hi[a] = std::max(hi[a], coord(idx[s], a));
      }
    int axis = 0;
    for (int a = 1; a < 3; ++a)
      if (hi[a] - lo[a] > hi[axis] - lo[axis]) axis = a;
    const std::size_t mid = begin + (end - begin) / 2;
    std::nth_element(idx.begin() + std::ptrdiff_t(begin), idx.begin() + std::ptrdiff_t(mid),
                     idx.begin() + std::ptrdiff_t(end), [&](std::uint32_t a, std::uint32_t b) {
                       const double ca = coord(a, axis), cb = coord(b, axis);
                       return ca < cb || (ca == cb && a < b);
                     });
    KdTree::Node n;
    n.axis = axis;
    n.split = coord(idx[mid], axis);
    n.left = build(begin, mid);
    n.right = build(mid, end);
    t.nodes[u] = n;
    return u;
  }
};

struct Search {
  const KdTree& t;
  double q[3];

  void scan(const KdTree::Node& n, vseg::Neighbor& best) const {
    for (std::uint32_t s = n.first; s < n.first + n.count; ++s) {
      const double* c = &t.xyz[3 * std::size_t(s)];
      const vseg::Neighbor cand{t.ids[s], vseg::sq_dist(c[0], c[1], c[2], q[0], q[1], q[2])};
      if (vseg::neighbor_less(cand, best)) best = cand;
    }
  }
  void nearest(std::uint32_t u, vseg::Neighbor& best) const {
    const KdTree::Node& n = t.nodes[u];
    if (n.axis < 0) return scan(n, best);
    const double gap = q[n.axis] - n.split;
    const std::uint32_t near = gap < 0 ? n.left : n.right, far = gap < 0 ? n.right : n.left;
    nearest(near, best);
    if (gap * gap <= best.d2) nearest(far, best);
  }
  // k best, a max-heap under neighbor_less
  void knn(std::uint32_t u, std::uint32_t k, std::vector<vseg::Neighbor>& heap) const {
    const KdTree::Node& n = t.nodes[u];
    if (n.axis < 0) {
      for (std::uint32_t s = n.first; s < n.first + n.count; ++s) {
        const double* c = &t.xyz[3 * std::size_t(s)];
        const vseg::Neighbor cand{t.ids[s], vseg::sq_dist(c[0], c[1], c[2], q[0], q[1], q[2])};
        if (heap.size() < k) {
          heap.push_back(cand);
          std::push_heap(heap.begin(), heap.end(), vseg::neighbor_less);
        } else if (vseg::neighbor_less(cand, heap.front())) {
          std::pop_heap(heap.begin(), heap.end(), vseg::neighbor_less);
          heap.back() = cand;
          std::push_heap(heap.begin(), heap.end(), vseg::neighbor_less);
        }
      }
      return;
    }
    const double gap = q[n.axis] - n.split;
    const std::uint32_t near = gap < 0 ? n.left : n.right, far = gap < 0 ? n.right : n.left;
    knn(near, k, heap);
    if (heap.size() < k || gap * gap <= heap.front().d2) knn(far, k, heap);
  }
};

}  // namespace

KdTree build_kdtree(const vseg::Points& points, std::uint32_t leaf_size) {
  KdTree t;
  t.leaf_size = std::max<std::uint32_t>(leaf_size, 1);
  if (points.size() == 0) return t;
  Builder b{points, t, {}};
  b.idx.resize(points.size());
  for (std::uint32_t i = 0; i < b.idx.size(); ++i) b.idx[i] = i;
  t.nodes.reserve(4 * points.size() / t.leaf_size + 1);
  b.build(0, points.size());
  return t;
}

vseg::Neighbor nearest(const KdTree& tree, vseg::Vec3 q) {
  vseg::Neighbor best;
  if (tree.nodes.empty()) return best;
  Search{tree, {q.x, q.y, q.z}}.nearest(0, best);
  return best;
}

std::vector<vseg::Neighbor> knn(const KdTree& tree, vseg::Vec3 q, std::uint32_t k) {
  std::vector<vseg::Neighbor> heap;
  if (tree.nodes.empty() || k == 0) return heap;
  heap.reserve(k);
  Search{tree, {q.x, q.y, q.z}}.knn(0, k, heap);
  std::sort_heap(heap.begin(), heap.end(), vseg::neighbor_less);
  return heap;
}

std::vector<std::uint32_t> morton_order(const vseg::Points& queries) {
  const std::size_t m = queries.size();
  std::vector<std::uint32_t> order(m);
  if (m == 0) return order;
  const std::vector<double>* c[3] = {&queries.x, &queries.y, &queries.z};
  double lo[3], scale[3];
  for (int a = 0; a < 3; ++a) {
    const auto [mn, mx] = std::minmax_element(c[a]->begin(), c[a]->end());
    lo[a] = *mn;
    scale[a] = *mx > *mn ? 1023.0 / (*mx - *mn) : 0.0;
  }
  std::vector<std::uint64_t> key(m);
  for (std::size_t i = 0; i < m; ++i) {
    std::uint64_t code = 0;
    for (int a = 0; a < 3; ++a) {
      const auto g = std::uint64_t(std::min(1023.0, std::max(0.0, ((*c[a])[i] - lo[a]) * scale[a])));
      for (int b = 0; b < 10; ++b) code |= ((g >> b) & 1u) << (3 * b + a);
    }
    key[i] = code << 32 | i;  // (code, index)
  }
  std::sort(key.begin(), key.end());
  for (std::size_t i = 0; i < m; ++i) order[i] = std::uint32_t(key[i] & 0xffffffffu);
  return order;
}

}  // namespace lab03
