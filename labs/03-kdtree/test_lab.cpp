// Lab 03 tests: the student's kd-tree against the engine's vseg::KdTree and the brute-force
// twins vseg::brute_nearest / vseg::brute_knn (same distance expression, same tie rule).
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <vector>

#include "common/lab.hpp"
#include "lab.hpp"
#include "spatial/kdtree.hpp"

namespace {

using Rng = lab::Rng;

vseg::Points random_points(std::size_t n, std::uint64_t seed, double scale = 100) {
  Rng r{seed};
  vseg::Points p;
  for (std::size_t i = 0; i < n; ++i) p.push_back({scale * r.uniform(), scale * r.uniform(), 0.3 * scale * r.uniform()});
  return p;
}

// Integer lattice, every point twice: many exact ties.
vseg::Points lattice_twice(int n) {
  vseg::Points p;
  for (int rep = 0; rep < 2; ++rep)
    for (int k = 0; k < n; ++k)
      for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) p.push_back({double(i), double(j), double(k)});
  return p;
}

vseg::Points lattice_queries(int n) {
  vseg::Points q;
  for (int k = -1; k <= 2 * n; ++k)
    for (int j = -1; j <= 2 * n; j += 3)
      for (int i = -1; i <= 2 * n; i += 2) q.push_back({0.5 * i, 0.5 * j, 0.5 * k});
  return q;
}

}  // namespace

TEST_CASE("step1: build: every point in one leaf, leaves of at most leaf_size, splits separate, balanced") {
  for (std::uint32_t leaf : {1u, 4u, 16u}) {
    const auto p = random_points(3000, leaf);
    const lab03::KdTree t = lab03::build_kdtree(p, leaf);
    REQUIRE(t.ids.size() == p.size());
    REQUIRE(t.xyz.size() == 3 * p.size());
    std::vector<int> seen(p.size(), 0);
    for (std::size_t s = 0; s < t.ids.size(); ++s) {
      REQUIRE(t.ids[s] < p.size());
      ++seen[t.ids[s]];
      CHECK(t.xyz[3 * s] == p.x[t.ids[s]]);
      CHECK(t.xyz[3 * s + 2] == p.z[t.ids[s]]);
    }
    CHECK(std::count(seen.begin(), seen.end(), 1) == long(p.size()));
    // walk the tree: slot ranges of subtrees, split property, depth
    int max_depth = 0;
    std::size_t leaves_slots = 0;
    std::function<void(std::uint32_t, std::vector<std::uint32_t>&)> slots = [&](std::uint32_t u, std::vector<std::uint32_t>& out) {
      const auto& n = t.nodes[u];
      if (n.axis < 0) {
        for (std::uint32_t s = n.first; s < n.first + n.count; ++s) out.push_back(s);
      } else {
        slots(n.left, out);
        slots(n.right, out);
      }
    };
    std::function<void(std::uint32_t, int)> check = [&](std::uint32_t u, int depth) {
      REQUIRE(u < t.nodes.size());
      const auto& n = t.nodes[u];
      max_depth = std::max(max_depth, depth);
      if (n.axis < 0) {
        CHECK(n.count >= 1);
        CHECK(n.count <= leaf);
        leaves_slots += n.count;
        return;
      }
      REQUIRE(n.axis <= 2);
      std::vector<std::uint32_t> l, r;
      slots(n.left, l);
      slots(n.right, r);
      for (auto s : l) CHECK(t.xyz[3 * s + n.axis] <= n.split);
      for (auto s : r) CHECK(t.xyz[3 * s + n.axis] >= n.split);
      const std::size_t a = l.size(), b = r.size();
      CHECK(std::max(a, b) <= std::min(a, b) + 1);  // median split
      check(n.left, depth + 1);
      check(n.right, depth + 1);
    };
    check(0, 0);
    CHECK(leaves_slots == p.size());
    CHECK(max_depth <= int(std::ceil(std::log2(double(p.size()) / leaf))) + 1);
  }
}

TEST_CASE("step2: nearest equals the engine's KdTree and brute force, ties included") {
  auto compare = [](const vseg::Points& p, const vseg::Points& q, std::uint32_t leaf) {
    const lab03::KdTree t = lab03::build_kdtree(p, leaf);
    const vseg::KdTree engine(p);
    for (std::size_t i = 0; i < q.size(); ++i) {
      const vseg::Neighbor a = lab03::nearest(t, q[i]);
      REQUIRE(a == vseg::brute_nearest(p, q[i]));
      REQUIRE(a == engine.nearest(q[i]));
    }
  };
  compare(random_points(5000, 1), random_points(2000, 2), 16);
  compare(random_points(5000, 1), random_points(500, 3, 300), 5);  // queries mostly outside
  compare(lattice_twice(8), lattice_queries(8), 16);               // ties by id, duplicates
  compare(lattice_twice(5), lattice_queries(5), 1);
  vseg::Points one;
  one.push_back({1, 2, 3});
  compare(one, random_points(10, 4), 16);
  const lab03::KdTree empty = lab03::build_kdtree(vseg::Points{}, 16);
  CHECK(lab03::nearest(empty, {0, 0, 0}).id == vseg::NO_POINT);
}

TEST_CASE("step3: k nearest equal the engine's and brute force, sorted by (d2, id)") {
  auto compare = [](const vseg::Points& p, const vseg::Points& q, std::uint32_t k) {
    const lab03::KdTree t = lab03::build_kdtree(p, 8);
    const vseg::KdTree engine(p);
    std::vector<vseg::Neighbor> ref;
    for (std::size_t i = 0; i < q.size(); ++i) {
      const auto a = lab03::knn(t, q[i], k);
      REQUIRE(a == vseg::brute_knn(p, q[i], k));
      engine.knn(q[i], k, ref);
      REQUIRE(a == ref);
    }
  };
  compare(random_points(3000, 5), random_points(300, 6), 1);
  compare(random_points(3000, 5), random_points(300, 6), 8);
  compare(lattice_twice(6), lattice_queries(6), 33);
  compare(random_points(20, 7), random_points(20, 8), 50);  // k > n: all points
}

TEST_CASE("step4: Morton order: a permutation along the curve, consecutive queries close") {
  const auto q = random_points(20000, 9);
  const auto order = lab03::morton_order(q);
  REQUIRE(order.size() == q.size());
  std::vector<char> seen(q.size(), 0);
  for (auto i : order) {
    REQUIRE(i < q.size());
    seen[i] = 1;
  }
  CHECK(std::count(seen.begin(), seen.end(), 1) == long(q.size()));
  // the slow twin of the key: bit by bit from the definition
  double lo[3] = {1e300, 1e300, 1e300}, hi[3] = {-1e300, -1e300, -1e300};
  for (std::size_t i = 0; i < q.size(); ++i) {
    const double c[3] = {q.x[i], q.y[i], q.z[i]};
    for (int a = 0; a < 3; ++a) lo[a] = std::min(lo[a], c[a]), hi[a] = std::max(hi[a], c[a]);
  }
  auto code = [&](std::uint32_t i) {
    const double c[3] = {q.x[i], q.y[i], q.z[i]};
    std::uint64_t g[3], key = 0;
    for (int a = 0; a < 3; ++a) g[a] = std::uint64_t(std::min(1023.0, std::max(0.0, (c[a] - lo[a]) * (1023.0 / (hi[a] - lo[a])))));
    for (int b = 9; b >= 0; --b)
      for (int a = 2; a >= 0; --a) key = key << 1 | ((g[a] >> b) & 1u);
    return key;
  };
  for (std::size_t i = 1; i < order.size(); ++i) {
    const auto c0 = code(order[i - 1]), c1 = code(order[i]);
    REQUIRE((c0 < c1 || (c0 == c1 && order[i - 1] < order[i])));
  }
  double path_input = 0, path_morton = 0;
  for (std::size_t i = 1; i < q.size(); ++i) {
    path_input += std::sqrt(vseg::sq_dist(q.x[i - 1], q.y[i - 1], q.z[i - 1], q.x[i], q.y[i], q.z[i]));
    const auto a = order[i - 1], b = order[i];
    path_morton += std::sqrt(vseg::sq_dist(q.x[a], q.y[a], q.z[a], q.x[b], q.y[b], q.z[b]));
  }
  MESSAGE("path through the queries: input order " << path_input << ", Morton order " << path_morton);
  CHECK(path_morton < 0.1 * path_input);
}
