// Tests of src/spatial/kdtree: every query against the brute-force twins on point sets
// with and without exact ties, the (d2, id) tie rule, batch == single queries, and thread
// count independence.
#include <doctest/doctest.h>

#include <omp.h>

#include <algorithm>
#include <cstdint>
#include <random>
#include <vector>

#include "core/error.hpp"
#include "spatial/kdtree.hpp"

using namespace vseg;

namespace {

Points uniform_points(std::size_t n, std::uint32_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Points p;
  for (std::size_t i = 0; i < n; ++i) p.push_back({u(rng), u(rng), u(rng)});
  return p;
}

// A few tight Gaussian blobs plus a thin shell: very uneven leaf sizes in space.
Points clustered_points(std::size_t n, std::uint32_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  std::uniform_int_distribution<int> pick(0, 4);
  Vec3 centres[4] = {{0, 0, 0}, {5, 0, 0}, {0, 5, 1}, {2, 2, 8}};
  Points p;
  for (std::size_t i = 0; i < n; ++i) {
    int c = pick(rng);
    if (c < 4) {
      p.push_back(centres[c] + 0.05 * Vec3{g(rng), g(rng), g(rng)});
    } else {
      Vec3 d = normalized(Vec3{g(rng), g(rng), g(rng)});
      p.push_back(Vec3{3, 3, 3} + 10.0 * d);
    }
  }
  return p;
}

// Integer lattice: countless exactly equal distances.
Points grid_points(int nx, int ny, int nz) {
  Points p;
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) p.push_back({double(i), double(j), double(k)});
  return p;
}

// Each point repeated `copies` times, the copies scattered over the id range.
Points duplicated_points(std::size_t distinct, int copies, std::uint32_t seed) {
  Points base = uniform_points(distinct, seed);
  Points p;
  for (int c = 0; c < copies; ++c)
    for (std::size_t i = 0; i < distinct; ++i) p.push_back(base[(i * 7 + std::size_t(c) * 3) % distinct]);
  return p;
}

// Queries: random in a slightly larger box, plus points of the set itself, plus lattice
// half-points (equidistant from 2, 4 or 8 grid points).
std::vector<Vec3> make_queries(const Points& p, std::size_t m, std::uint32_t seed) {
  std::mt19937_64 rng(seed);
  double lo[3] = {1e300, 1e300, 1e300}, hi[3] = {-1e300, -1e300, -1e300};
  for (std::size_t i = 0; i < p.size(); ++i)
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::min(lo[a], p[i][a]);
      hi[a] = std::max(hi[a], p[i][a]);
    }
  std::vector<Vec3> q;
  for (std::size_t i = 0; i < m; ++i) {
    Vec3 v;
    for (int a = 0; a < 3; ++a) {
      double w = hi[a] - lo[a] + 1;
      std::uniform_real_distribution<double> u(lo[a] - 0.2 * w, hi[a] + 0.2 * w);
      v[a] = u(rng);
    }
    q.push_back(v);
  }
  if (p.size() > 0) {
    std::uniform_int_distribution<std::size_t> pick(0, p.size() - 1);
    for (std::size_t i = 0; i < m / 2; ++i) q.push_back(p[pick(rng)]);
    for (std::size_t i = 0; i < m / 2; ++i) {
      Vec3 v = p[pick(rng)];
      int mask = int(i % 7) + 1;
      for (int a = 0; a < 3; ++a)
        if (mask & (1 << a)) v[a] = std::round(v[a]) + 0.5;
      q.push_back(v);
    }
  }
  return q;
}

void check_against_brute(const Points& p, const std::vector<Vec3>& qs, std::uint32_t leaf) {
  KdTree t(p, KdTreeOptions{leaf});
  CAPTURE(leaf);
  CAPTURE(p.size());
  std::vector<Neighbor> got;
  std::mt19937 rng(17);
  for (std::size_t i = 0; i < qs.size(); ++i) {
    Vec3 q = qs[i];
    CAPTURE(i);
    REQUIRE(t.nearest(q) == brute_nearest(p, q));
    PointId ex = p.size() ? PointId(rng() % p.size()) : NO_POINT;
    REQUIRE(t.nearest_excluding(q, ex) == brute_nearest(p, q, ex));
    std::uint32_t k = 1 + rng() % 20;
    t.knn(q, k, got);
    REQUIRE(got == brute_knn(p, q, k));
    // Radius: a radius equal to an exact point distance (inclusive boundary), and a
    // generic one.
    double r = std::sqrt(brute_knn(p, q, 9).back().d2);
    std::vector<Neighbor> want = brute_radius(p, q, r);
    t.radius(q, r, got, true);
    REQUIRE(got == want);
    t.radius(q, r, got, false);
    std::sort(got.begin(), got.end(), neighbor_less);
    REQUIRE(got == want);
  }
}

}  // namespace

TEST_CASE("kdtree: nearest, knn, radius equal brute force on uniform random points") {
  for (std::uint32_t seed : {1u, 2u}) {
    CAPTURE(seed);
    Points p = uniform_points(3000, seed);
    check_against_brute(p, make_queries(p, 300, seed + 100), 8);
  }
}

TEST_CASE("kdtree: clustered points (tight blobs and a shell) equal brute force") {
  Points p = clustered_points(4000, 3);
  check_against_brute(p, make_queries(p, 300, 103), 8);
  check_against_brute(p, make_queries(p, 100, 104), 1);
}

TEST_CASE("kdtree: far-from-float coordinates (offset 1e7, scale 1e-42, beyond FLT_MAX)") {
  // Node bounds are stored as outward-rounded floats; exactness must survive coordinates
  // that floats cannot resolve, denormal floats and float overflow.
  Points base = grid_points(7, 6, 5);
  Points r = uniform_points(400, 61);
  for (std::size_t i = 0; i < r.size(); ++i) base.push_back(3.0 * r[i] + Vec3{3, 3, 2});
  for (double scale : {1e-3, 1e-42, 1e38}) {
    for (double offset : {0.0, 1e7}) {
      CAPTURE(scale);
      CAPTURE(offset);
      Points p;
      for (std::size_t i = 0; i < base.size(); ++i) p.push_back(scale * base[i] + Vec3{offset, 0, 0});
      check_against_brute(p, make_queries(p, 80, 63), 4);
    }
  }
}

TEST_CASE("kdtree: integer grid with exact ties follows the (d2, id) rule like brute force") {
  Points p = grid_points(13, 11, 9);
  for (std::uint32_t leaf : {1u, 3u, 8u, 16u}) check_against_brute(p, make_queries(p, 200, 5), leaf);
  // A query at a cell centre is equidistant from 8 lattice points: the answer is the
  // smallest id among them, which is the corner (i, j, k) with the lowest coordinates.
  KdTree t(p);
  Neighbor n = t.nearest({4.5, 3.5, 2.5});
  CHECK(n.id == PointId(4 + 13 * (3 + 11 * 2)));
  CHECK(n.d2 == 0.75);
  std::vector<Neighbor> k8;
  t.knn({4.5, 3.5, 2.5}, 8, k8);
  REQUIRE(k8.size() == 8);
  for (std::size_t i = 0; i < 8; ++i) CHECK(k8[i].d2 == 0.75);
  for (std::size_t i = 1; i < 8; ++i) CHECK(k8[i - 1].id < k8[i].id);
}

TEST_CASE("kdtree: duplicated points return the smallest id; excluding one returns a copy") {
  Points p = duplicated_points(500, 4, 9);
  check_against_brute(p, make_queries(p, 200, 11), 8);
  KdTree t(p, KdTreeOptions{4});
  for (std::size_t i = 0; i < 200; ++i) {
    Neighbor n = t.nearest(p[i]);
    CHECK(n.d2 == 0.0);
    CHECK(n.id <= PointId(i));
    CHECK(p[n.id] == p[i]);
    Neighbor e = t.nearest_excluding(p[i], n.id);
    CHECK(e.d2 == 0.0);  // another copy at distance 0
    CHECK(e.id != n.id);
  }
  // All points identical: the tree still answers with id 0, excluding 0 gives id 1.
  Points same;
  for (int i = 0; i < 50; ++i) same.push_back({1, 2, 3});
  KdTree ts(same, KdTreeOptions{2});
  CHECK(ts.nearest({0, 0, 0}).id == 0);
  CHECK(ts.nearest_excluding({1, 2, 3}, 0).id == 1);
  std::vector<Neighbor> r;
  ts.radius({1, 2, 3}, 0.0, r, true);
  CHECK(r.size() == 50);
}

TEST_CASE("kdtree: empty and single-point trees") {
  KdTree e;
  CHECK(e.empty());
  CHECK(e.nearest({0, 0, 0}).id == NO_POINT);
  std::vector<Neighbor> out;
  e.knn({0, 0, 0}, 3, out);
  CHECK(out.empty());
  e.radius({0, 0, 0}, 1e9, out);
  CHECK(out.empty());
  Points none;
  KdTree e2(none);
  CHECK(e2.nearest({1, 1, 1}).id == NO_POINT);
  double qx[2] = {0, 1}, qy[2] = {0, 1}, qz[2] = {0, 1};
  Neighbor nb[2];
  e2.nearest_batch(qx, qy, qz, 2, nb);
  CHECK(nb[0].id == NO_POINT);
  CHECK(nb[1].id == NO_POINT);

  Points one;
  one.push_back({1, 2, 3});
  KdTree t(one);
  Neighbor n = t.nearest({1, 2, 5});
  CHECK(n.id == 0);
  CHECK(n.d2 == 4.0);
  CHECK(t.nearest_excluding({1, 2, 5}, 0).id == NO_POINT);
  t.knn({0, 0, 0}, 5, out);
  REQUIRE(out.size() == 1);
  CHECK(out[0].id == 0);
  t.radius({1, 2, 5}, 1.999, out);
  CHECK(out.empty());
  t.radius({1, 2, 5}, 2.0, out);
  CHECK(out.size() == 1);
  CHECK(t.point(0) == Vec3{1, 2, 3});
}

TEST_CASE("kdtree: tree structure invariants (leaf sizes, split gaps, permutation)") {
  Points p = clustered_points(2000, 21);
  for (std::uint32_t leaf : {1u, 5u, 12u}) {
    CAPTURE(leaf);
    KdTree t(p, KdTreeOptions{leaf});
    std::vector<int> seen(p.size(), 0);
    for (PointId id : t.leaf_ids()) ++seen[id];
    CHECK(std::all_of(seen.begin(), seen.end(), [](int c) { return c == 1; }));
    for (std::size_t u = 0; u < t.num_nodes(); ++u) {
      const KdTree::Node& n = t.nodes()[u];
      if (n.b & KdTree::LEAF) {
        std::uint32_t c = n.b & ~KdTree::LEAF;
        CHECK(c >= 1);
        CHECK(c <= leaf);
      } else {
        REQUIRE(n.b < 3);
        // Every point of the left subtree is <= lo, every point of the right one >= hi.
        auto range = [&](std::uint32_t v) {  // slots [first, last) under node v
          std::uint32_t w = v;
          while (!(t.nodes()[w].b & KdTree::LEAF)) w = w + 1;
          std::uint32_t first = t.nodes()[w].a;
          w = v;
          while (!(t.nodes()[w].b & KdTree::LEAF)) w = t.nodes()[w].a;
          return std::pair{first, t.nodes()[w].a + (t.nodes()[w].b & ~KdTree::LEAF)};
        };
        auto [l0, l1] = range(std::uint32_t(u + 1));
        auto [r0, r1] = range(n.a);
        CHECK(l1 == r0);
        CHECK(l1 - l0 == (r1 - l0) / 2);  // the left child holds the first count / 2 slots
        for (std::uint32_t s = l0; s < l1; ++s) CHECK(p[t.leaf_ids()[s]][int(n.b)] <= double(n.lo));
        for (std::uint32_t s = r0; s < r1; ++s) CHECK(p[t.leaf_ids()[s]][int(n.b)] >= double(n.hi));
      }
    }
    for (std::size_t i = 0; i < p.size(); ++i) CHECK(t.point(PointId(i)) == p[i]);
    // leaf_xyz: slot s holds point leaf_ids()[s]; id_slots inverts leaf_ids.
    REQUIRE(t.leaf_xyz().size() == 3 * p.size());
    REQUIRE(t.id_slots().size() == p.size());
    for (std::size_t s = 0; s < p.size(); ++s) {
      PointId id = t.leaf_ids()[s];
      CHECK(t.id_slots()[id] == s);
      CHECK(Vec3{t.leaf_xyz()[3 * s], t.leaf_xyz()[3 * s + 1], t.leaf_xyz()[3 * s + 2]} == p[id]);
    }
  }
}

TEST_CASE("kdtree: task-parallel build of a large tree is identical for 1 and 2 threads") {
  // 150k points: above the size where subtrees are built as OpenMP tasks.
  Points p = clustered_points(150000, 51);
  for (std::size_t i = 0; i < 20000; ++i) p.push_back(p[i * 3]);  // exact duplicates too
  omp_set_num_threads(1);
  KdTree t1(p);
  omp_set_num_threads(2);
  KdTree t2(p);
  REQUIRE(t1.num_nodes() == t2.num_nodes());
  CHECK(t1.leaf_ids() == t2.leaf_ids());
  bool same_nodes = true;
  for (std::size_t u = 0; u < t1.num_nodes(); ++u) {
    const KdTree::Node &a = t1.nodes()[u], &b = t2.nodes()[u];
    same_nodes = same_nodes && a.lo == b.lo && a.hi == b.hi && a.a == b.a && a.b == b.b;
  }
  CHECK(same_nodes);
  std::vector<Vec3> qs = make_queries(p, 40, 53);
  for (std::size_t i = 0; i < qs.size(); ++i) {
    CAPTURE(i);
    CHECK(t2.nearest(qs[i]) == brute_nearest(p, qs[i]));
  }
}

TEST_CASE("kdtree: batch queries equal single queries, for 1 and 2 threads") {
  Points p = grid_points(12, 12, 12);
  Points r = uniform_points(3000, 31);
  for (std::size_t i = 0; i < r.size(); ++i) p.push_back(6.0 * r[i] + Vec3{5, 5, 5});
  KdTree t(p);
  std::vector<Vec3> qs = make_queries(p, 1500, 33);
  std::size_t m = qs.size();
  std::vector<double> qx(m), qy(m), qz(m);
  std::vector<PointId> ex(m);
  for (std::size_t i = 0; i < m; ++i) {
    qx[i] = qs[i].x; qy[i] = qs[i].y; qz[i] = qs[i].z;
    ex[i] = i % 3 == 0 ? NO_POINT : PointId((i * 2654435761u) % p.size());
  }
  const std::uint32_t k = 6;
  const double rad = 0.9;
  std::vector<Neighbor> nb1, nb2, ne1, kb1, kb2, rb1, rb2;
  std::vector<std::uint64_t> off1, off2;
  for (int threads : {1, 2}) {
    CAPTURE(threads);
    std::vector<Neighbor>& nb = threads == 1 ? nb1 : nb2;
    std::vector<Neighbor>& kb = threads == 1 ? kb1 : kb2;
    std::vector<Neighbor>& rb = threads == 1 ? rb1 : rb2;
    std::vector<std::uint64_t>& off = threads == 1 ? off1 : off2;
    nb.resize(m);
    kb.resize(m * k);
    t.nearest_batch(qx.data(), qy.data(), qz.data(), m, nb.data(), nullptr, threads);
    t.knn_batch(qx.data(), qy.data(), qz.data(), m, k, kb.data(), threads);
    t.radius_batch(qx.data(), qy.data(), qz.data(), m, rad, off, rb, true, threads);
    ne1.resize(m);
    t.nearest_batch(qx.data(), qy.data(), qz.data(), m, ne1.data(), ex.data(), threads);
    std::vector<Neighbor> one;
    for (std::size_t i = 0; i < m; ++i) {
      CAPTURE(i);
      REQUIRE(nb[i] == t.nearest(qs[i]));
      REQUIRE(ne1[i] == (ex[i] == NO_POINT ? t.nearest(qs[i]) : t.nearest_excluding(qs[i], ex[i])));
      t.knn(qs[i], k, one);
      REQUIRE(std::equal(one.begin(), one.end(), kb.begin() + std::ptrdiff_t(i * k)));
      t.radius(qs[i], rad, one, true);
      REQUIRE(one.size() == off[i + 1] - off[i]);
      REQUIRE(std::equal(one.begin(), one.end(), rb.begin() + std::ptrdiff_t(off[i])));
    }
  }
  CHECK(nb1 == nb2);
  CHECK(kb1 == kb2);
  CHECK(off1 == off2);
  CHECK(rb1 == rb2);
}

TEST_CASE("kdtree: spatial_order is a permutation grouping queries by leaf") {
  Points p = uniform_points(5000, 41);
  KdTree t(p);
  Points q = uniform_points(4000, 43);
  std::vector<std::uint32_t> o1, o2;
  t.spatial_order(q.x.data(), q.y.data(), q.z.data(), q.size(), o1, 1);
  t.spatial_order(q.x.data(), q.y.data(), q.z.data(), q.size(), o2, 2);
  CHECK(o1 == o2);
  std::vector<std::uint32_t> s = o1;
  std::sort(s.begin(), s.end());
  for (std::size_t i = 0; i < s.size(); ++i) REQUIRE(s[i] == i);
  // Consecutive queries are close: the mean step along the order is a small fraction of
  // the mean step in the caller's (random) order (~1.3 in the cube [-1,1]^3).
  double step = 0, random_step = 0;
  for (std::size_t i = 1; i < o1.size(); ++i) {
    step += norm(q[o1[i]] - q[o1[i - 1]]);
    random_step += norm(q[i] - q[i - 1]);
  }
  CHECK(step < 0.25 * random_step);
}

TEST_CASE("kdtree: invalid input is rejected with vseg::Error") {
  Points p = uniform_points(10, 1);
  p.x[3] = std::nan("");
  CHECK_THROWS_AS(KdTree{p}, Error);
  Points ok = uniform_points(10, 1);
  CHECK_THROWS_AS((KdTree{ok, KdTreeOptions{0}}), Error);
  KdTree t(ok);
  CHECK_THROWS_AS(t.point(10), Error);
}
