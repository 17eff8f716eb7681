// Tests of src/mesh/candidates: the kd-tree filter and the old hash-grid filter against a
// brute-force twin (every candidate compared with every point kept before it) on random
// clouds, dense surface samples in voxel scan order, duplicates, points exactly at distance
// r, infinite and NaN sizing, for several seeds and thread counts; and hand-made cases whose
// answer is known.
#include <doctest/doctest.h>

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <vector>

#include "mesh/candidates.hpp"

using namespace vseg;

namespace {

// The slow twin: the rule of candidates.hpp written out directly, O(n * kept).
CandidatePoints brute_candidates(const Volume<float>& h, const Points& corners, const Points& edges,
                                 double L_min) {
  CandidatePoints c;
  Points& out = c.points;
  auto near_kept = [&](Vec3 p, double r) {
    for (std::size_t k = 0; k < out.size(); ++k) {
      double dx = out.x[k] - p.x, dy = out.y[k] - p.y, dz = out.z[k] - p.z;
      if ((dx * dx + dy * dy) + dz * dz < r * r) return true;
    }
    return false;
  };
  for (std::size_t i = 0; i < corners.size(); ++i)
    if (!near_kept(corners[i], L_min)) out.push_back(corners[i]), ++c.from_corners;
  for (std::size_t i = 0; i < edges.size(); ++i) {
    Vec3 q = h.world_to_index(edges[i]);
    std::int64_t v[3], n[3] = {h.nx(), h.ny(), h.nz()};
    for (int a = 0; a < 3; ++a) v[a] = std::min(std::max(std::llround(q[a]), 0LL), (long long)n[a] - 1);
    double hv = h(v[0], v[1], v[2]);
    double r = hv > L_min ? hv : L_min;  // NaN -> L_min
    if (!near_kept(edges[i], r)) out.push_back(edges[i]), ++c.from_edges;
  }
  append_box_points(h, L_min, c);  // step 3 is shared (tested on its own below)
  return c;
}

bool same(const CandidatePoints& a, const CandidatePoints& b) {
  return a.points.x == b.points.x && a.points.y == b.points.y && a.points.z == b.points.z &&
         a.from_corners == b.from_corners && a.from_edges == b.from_edges && a.from_box == b.from_box;
}

// A sizing volume of 24 x 20 x 16 voxels (spacing 0.5 x 0.6 x 0.7 mm, origin off zero) whose
// values vary smoothly between lo and hi plus voxel noise; some fall below L_min.
Volume<float> sizing_volume(std::uint32_t seed, double lo, double hi) {
  Grid g;
  g.dims = {24, 20, 16};
  g.spacing = {0.5, 0.6, 0.7};
  g.origin = {-1.25, 2.5, 0.75};
  Volume<float> h(g);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> noise(-0.1, 0.1);
  for (std::int64_t k = 0; k < g.nz(); ++k)
    for (std::int64_t j = 0; j < g.ny(); ++j)
      for (std::int64_t i = 0; i < g.nx(); ++i) {
        double t = 0.5 + 0.5 * std::sin(0.3 * double(i) + 0.2 * double(j) - 0.25 * double(k));
        h(i, j, k) = float(std::max(0.0, lo + (hi - lo) * t + noise(rng)));
      }
  return h;
}

// n points uniform in the sizing volume's box enlarged by 1 mm (some outside: clamped h).
Points random_cloud(const Volume<float>& h, std::size_t n, std::uint32_t seed) {
  std::mt19937 rng(seed);
  Vec3 lo = h.index_to_world({0, 0, 0}), hi = h.index_to_world({double(h.nx() - 1), double(h.ny() - 1), double(h.nz() - 1)});
  std::uniform_real_distribution<double> ux(lo.x - 1, hi.x + 1), uy(lo.y - 1, hi.y + 1), uz(lo.z - 1, hi.z + 1);
  Points p;
  for (std::size_t i = 0; i < n; ++i) p.push_back({ux(rng), uy(rng), uz(rng)});
  return p;
}

// Edge-like points: two spheres and a plane sampled every ~0.08 mm with jitter, sorted in
// voxel scan order (z, then y, then x of the nearest voxel) as tissue_edges emits them.
Points surface_points(const Volume<float>& h, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> jit(-0.01, 0.01);
  Points p;
  const double pi = 3.14159265358979323846;
  Vec3 centres[2] = {{4.0, 8.0, 6.0}, {7.0, 9.5, 5.0}};
  double radii[2] = {2.5, 1.8};
  for (int s = 0; s < 2; ++s) {
    int nt = int(pi * radii[s] / 0.08);
    for (int a = 0; a <= nt; ++a) {
      double th = pi * a / nt;
      int nf = std::max(1, int(2 * pi * radii[s] * std::sin(th) / 0.08));
      for (int b = 0; b < nf; ++b) {
        double ph = 2 * pi * b / nf;
        p.push_back({centres[s].x + radii[s] * std::sin(th) * std::cos(ph) + jit(rng),
                     centres[s].y + radii[s] * std::sin(th) * std::sin(ph) + jit(rng),
                     centres[s].z + radii[s] * std::cos(th) + jit(rng)});
      }
    }
  }
  for (double u = -1.0; u < 10.0; u += 0.08)
    for (double v = 2.5; v < 13.0; v += 0.08) p.push_back({u + jit(rng), v + jit(rng), 8.0 + jit(rng)});
  std::vector<std::size_t> order(p.size());
  std::vector<std::int64_t> key(p.size());
  for (std::size_t i = 0; i < p.size(); ++i) {
    Vec3 q = h.world_to_index(p[i]);
    key[i] = (std::llround(q.z) * 1000 + std::llround(q.y)) * 1000 + std::llround(q.x);
    order[i] = i;
  }
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return key[a] < key[b]; });
  Points sorted;
  for (std::size_t i : order) sorted.push_back(p[i]);
  return sorted;
}

// Checks tree == brute (== grid unless with_grid is false: the grid's cost grows with
// (h / L_min)^3), and that the case is not trivial (some kept, some rejected).
void check_all(const Volume<float>& h, const Points& corners, const Points& edges, double L_min,
               bool with_grid = true) {
  CandidatePoints fast = candidate_points(h, corners, edges, L_min);
  CandidatePoints brute = brute_candidates(h, corners, edges, L_min);
  CHECK(same(fast, brute));
  if (with_grid) CHECK(same(candidate_points_grid(h, corners, edges, L_min), brute));
  CHECK(brute.from_edges > 0);
  CHECK(brute.from_edges < edges.size());
}

// A 40 x 30 x 20 mm box of 1 mm voxels, off the origin.
Grid box_40x30x20() {
  Grid g;
  g.dims = {41, 31, 21};
  g.spacing = {1, 1, 1};
  g.origin = {-3, 5, 7};
  return g;
}

}  // namespace

TEST_CASE("candidates: random clouds with a varying sizing volume equal the brute-force twin") {
  for (std::uint32_t seed : {1u, 2u, 3u, 4u}) {
    CAPTURE(seed);
    Volume<float> h = sizing_volume(seed, 0.2, 2.0);
    Points corners = random_cloud(h, 300, seed + 100);
    Points edges = random_cloud(h, 6000, seed + 200);
    check_all(h, corners, edges, 0.4);
    check_all(h, corners, edges, 0.9);  // L_min above much of h: r = L_min there
  }
}

TEST_CASE("candidates: one CandidateIndex thins by several fields, each as the brute-force twin") {
  const std::uint32_t seed = 31;
  CAPTURE(seed);
  const Volume<float> h = sizing_volume(seed, 0.2, 2.0);
  const Points corners = random_cloud(h, 200, seed + 100);
  const Points edges = random_cloud(h, 5000, seed + 200);
  const CandidateIndex index(corners, edges);
  // The growth's use: the same points, the field scaled (a coarser field thins more).
  std::size_t previous = 0;
  for (double s : {2.0, 1.0, 0.5}) {
    CAPTURE(s);
    Volume<float> hs = h;
    for (float& v : hs.data) v = float(double(v) * s);
    const CandidatePoints fast = index.thin(hs, 0.3);
    CHECK(same(fast, brute_candidates(hs, corners, edges, 0.3)));
    CHECK(fast.points.size() > previous);
    previous = fast.points.size();
  }
  CHECK(index.thin(h, 0.3).points.size() == candidate_points(h, corners, edges, 0.3).points.size());
}

TEST_CASE("candidates: dense surface samples in scan order equal the brute-force twin") {
  for (std::uint32_t seed : {5u, 6u, 7u}) {
    CAPTURE(seed);
    Volume<float> h = sizing_volume(seed, 0.15, 1.5);
    Points edges = surface_points(h, seed);
    REQUIRE(edges.size() > 20000);
    CAPTURE(edges.size());
    Points corners;
    for (std::size_t i = 0; i < edges.size(); i += 997) corners.push_back(edges[i]);
    check_all(h, corners, edges, 0.3);
    check_all(h, Points{}, edges, 0.1, false);
  }
}

TEST_CASE("candidates: duplicated points and corners repeated among the edge points") {
  for (std::uint32_t seed : {8u, 9u}) {
    CAPTURE(seed);
    Volume<float> h = sizing_volume(seed, 0.3, 1.2);
    Points base = random_cloud(h, 2000, seed);
    Points edges, corners;
    std::mt19937 rng(seed);
    for (std::size_t i = 0; i < base.size(); ++i) {
      edges.push_back(base[i]);
      if (rng() % 3 == 0) edges.push_back(base[i]);                   // adjacent duplicate
      if (rng() % 5 == 0) edges.push_back(base[rng() % base.size()]);  // distant duplicate
      if (rng() % 50 == 0) corners.push_back(base[i]), corners.push_back(base[i]);
    }
    check_all(h, corners, edges, 0.25);
    CandidatePoints fast = candidate_points(h, corners, edges, 0.25);
    CHECK(fast.from_corners == corners.size() / 2);  // each corner's copy is rejected (d = 0 < L_min)
  }
}

TEST_CASE("candidates: a point at exactly distance r is kept, one ulp closer is not") {
  // Unit voxels, h = 2 everywhere, L_min = 1: on a line of integer points the greedy keeps
  // every other one (distance 2 is not strictly within r = 2).
  Grid g;
  g.dims = {12, 3, 3};
  Volume<float> h(g, 2.0f);
  Points line;
  for (int i = 0; i <= 10; ++i) line.push_back({double(i), 1.0, 1.0});
  CandidatePoints c = candidate_points(h, Points{}, line, 1.0);
  REQUIRE(c.from_edges == 6);
  for (int k = 0; k < 6; ++k) CHECK(c.points.x[k] == 2.0 * k);
  CHECK(same(c, brute_candidates(h, Points{}, line, 1.0)));
  CHECK(same(c, candidate_points_grid(h, Points{}, line, 1.0)));

  // Corners on a unit lattice with L_min = 1: all kept. Pairs at distance 1 - ulp: the
  // second of each is rejected; pairs at distance 1: both kept.
  Points lattice, pairs;
  for (int k = 0; k < 3; ++k)
    for (int j = 0; j < 3; ++j)
      for (int i = 0; i < 12; ++i) lattice.push_back({double(i), double(j), double(k)});
  const double below = std::nextafter(1.0, 0.0);
  for (int k = 0; k < 6; ++k) {
    pairs.push_back({0.0, 3.0 * k, 0.0}), pairs.push_back({below, 3.0 * k, 0.0});
    pairs.push_back({0.0, 3.0 * k, 2.0}), pairs.push_back({0.0, 3.0 * k, 3.0});
  }
  CHECK(candidate_points(h, lattice, Points{}, 1.0).from_corners == lattice.size());
  CandidatePoints s = candidate_points(h, pairs, Points{}, 1.0);
  CHECK(s.from_corners == 18);
  CHECK(same(s, brute_candidates(h, pairs, Points{}, 1.0)));
  CHECK(same(s, candidate_points_grid(h, pairs, Points{}, 1.0)));

  // Random points on a lattice of step 0.5 with h in {0.5, 1, 1.5} (many exact distances r).
  Volume<float> hq(g);
  std::mt19937 rng(11);
  for (float& v : hq.data) v = 0.5f * float(1 + rng() % 3);
  Points pts;
  for (int i = 0; i < 3000; ++i)
    pts.push_back({0.5 * double(rng() % 22), 0.5 * double(rng() % 5), 0.5 * double(rng() % 5)});
  check_all(hq, Points{}, pts, 0.5);
}

TEST_CASE("candidates: the result does not depend on the thread count") {
  Volume<float> h = sizing_volume(12, 0.15, 1.5);
  Points edges = surface_points(h, 12);
  Points corners = random_cloud(h, 500, 13);
  int saved = omp_get_max_threads();
  omp_set_num_threads(1);
  CandidatePoints one = candidate_points(h, corners, edges, 0.2);
  omp_set_num_threads(2);
  CandidatePoints two = candidate_points(h, corners, edges, 0.2);
  omp_set_num_threads(saved);
  CHECK(same(one, two));
  CHECK(same(one, brute_candidates(h, corners, edges, 0.2)));
}

TEST_CASE("candidates: empty inputs, box corners, NaN and infinite sizing") {
  Grid g;
  g.dims = {5, 4, 3};
  g.spacing = {2, 1, 0.5};
  g.origin = {10, 20, 30};
  Volume<float> h(g, 1.0f);
  CandidatePoints none = candidate_points(h, Points{}, Points{}, 1.0);
  REQUIRE(none.points.size() == 8);
  CHECK(none.from_box == 8);
  CHECK(none.from_corners + none.from_edges == 0);
  CHECK(none.points[0] == Vec3{10, 20, 30});
  CHECK(none.points[7] == Vec3{18, 23, 31});
  CHECK(none.points[1] == Vec3{18, 20, 30});

  // NaN sizing falls back to L_min; infinite sizing rejects every point after the first kept.
  Points pts = random_cloud(h, 400, 14);
  Volume<float> hn(g, std::numeric_limits<float>::quiet_NaN());
  CandidatePoints nan_h = candidate_points(hn, Points{}, pts, 0.7);
  CHECK(same(nan_h, brute_candidates(hn, Points{}, pts, 0.7)));
  CHECK(same(nan_h, candidate_points(Volume<float>(g, 0.0f), Points{}, pts, 0.7)));
  Volume<float> hi(g, std::numeric_limits<float>::infinity());
  CandidatePoints inf_h = candidate_points(hi, Points{}, pts, 0.7);
  CHECK(inf_h.from_edges == 1);
  CHECK(same(inf_h, brute_candidates(hi, Points{}, pts, 0.7)));
  Points one_corner;
  one_corner.push_back({100, 100, 100});
  CHECK(candidate_points(hi, one_corner, pts, 0.7).from_edges == 0);
}

TEST_CASE("append_box_points: a uniform field gives the lattice of its level on and in the box") {
  // h = 4 mm on a 40 x 30 x 20 mm box, L_min 1: the levels are 40, 20, 10, 5, 2.5 mm; h = 4
  // matches 2.5 (2.5 <= 4 < 5): 16 x 12 x 8 steps of 2.5 mm, every lattice point kept (the
  // thinning radius max(1, 4 / 2) = 2 < 2.5).
  const Grid g = box_40x30x20();
  const Volume<float> h(g, 4.0f);
  CandidatePoints c;
  append_box_points(h, 1.0, c);
  CHECK(c.from_box == std::size_t(17 * 13 * 9));
  REQUIRE(c.points.size() == c.from_box);
  std::size_t on_box = 0;
  for (std::size_t i = 0; i < c.points.size(); ++i) {
    const Vec3 q = h.world_to_index(c.points[i]);
    bool face = false;
    for (int a = 0; a < 3; ++a) {
      const double hi = double(g.dims[std::size_t(a)] - 1);
      REQUIRE(q[a] >= 0);
      REQUIRE(q[a] <= hi);
      face = face || q[a] == 0 || q[a] == hi;
      // on the lattice: a multiple of 2.5 mm
      CHECK(std::fabs(q[a] / 2.5 - std::round(q[a] / 2.5)) < 1e-12);
    }
    on_box += face;
  }
  CHECK(on_box == std::size_t(17 * 13 * 9 - 15 * 11 * 7));
  // an existing point thins the lattice around it (radius 2)
  CandidatePoints d;
  d.points.push_back(h.index_to_world({10, 10, 10}));
  append_box_points(h, 1.0, d);
  CHECK(d.from_box == std::size_t(17 * 13 * 9 - 1));  // (10, 10, 10) itself is the lattice point within 2
  // a point 1 mm from the face x = 0 (within h = 4 of it) gets its foot (0, 10, 10) on the
  // face; the lattice points within 2 of it or of the foot, (0, 10, 10) and (2.5, 10, 10), go
  CandidatePoints f;
  f.points.push_back(h.index_to_world({1, 10, 10}));
  append_box_points(h, 1.0, f);
  CHECK(f.from_box == std::size_t(17 * 13 * 9 - 1));
  REQUIRE(f.points.size() > 9);
  CHECK(f.points[9] == h.index_to_world({0, 10, 10}));  // after the point and the 8 corners
  // a field below 2 L_min everywhere: the corners only
  const Volume<float> fine(g, 1.5f);
  CandidatePoints e;
  append_box_points(fine, 1.0, e);
  CHECK(e.from_box == 8);
}

TEST_CASE("append_box_points: a tiny L_min gives the lattice the field asks for, not one finer than the voxels") {
  // h = 4 mm on the 40 x 30 x 20 mm box of 1 mm voxels: with L_min 1 the level 2.5 mm holds
  // every point (above). With L_min 0.001 the levels would go down to 0.002 mm, ~3e12 lattice
  // points to visit; they stop above the voxel spacing (1 mm), and no level between holds a
  // point, so the result is the same lattice, found as fast.
  const Grid g = box_40x30x20();
  const Volume<float> h(g, 4.0f);
  CandidatePoints a, b;
  append_box_points(h, 1.0, a);
  append_box_points(h, 0.001, b);
  CHECK(b.from_box == std::size_t(17 * 13 * 9));
  CHECK(same(a, b));
}

TEST_CASE("append_box_points: a field of kilometres looks at the box points, not at 1e15 empty hash cells") {
  // h = 1e6 mm: the lattice is the 8 corners; a point 1 mm from the face x = 0 gets a foot
  // there, which the face's corners, within h / 2, thin away. A query of radius 5e5 mm over
  // cells of 4 mm used to visit (2.5e5)^3 cells.
  const Grid g = box_40x30x20();
  const Volume<float> h(g, 1e6f);
  CandidatePoints c;
  c.points.push_back(h.index_to_world({1, 10, 10}));
  append_box_points(h, 1.0, c);
  CHECK(c.from_box == 8);
  CHECK(c.points.size() == 9);
}

TEST_CASE("append_box_points: a box edge keeps its lattice points next to a dense point off the box") {
  // h = 16 mm on a 40 x 30 x 20 mm box (level 10: the lattice 0, 10, ... on each axis), but
  // 2 mm around p = (20, 5, 5), which is too far from the faces (5 > h(p)) to get feet. The
  // lattice points within h / 2 = 8 of p are (20, 0, 0) on the box edge y = z = 0, (20, 0, 10)
  // and (20, 10, 0) on the faces y = 0 and z = 0, and (20, 10, 10) inside. The box is
  // tessellated by its own points, so the three on the box are kept; the one inside is
  // thinned by p as before.
  Grid g;
  g.dims = {41, 31, 21};
  g.spacing = {1, 1, 1};
  Volume<float> h(g, 16.0f);
  for (std::int64_t k = 4; k <= 6; ++k)
    for (std::int64_t j = 4; j <= 6; ++j)
      for (std::int64_t i = 19; i <= 21; ++i) h(i, j, k) = 2.0f;
  CandidatePoints c;
  c.points.push_back({20, 5, 5});
  append_box_points(h, 1.0, c);
  const auto has = [&](Vec3 q) {
    for (std::size_t i = 0; i < c.points.size(); ++i)
      if (c.points[i] == q) return true;
    return false;
  };
  CHECK(has({20, 0, 0}));
  CHECK(has({20, 0, 10}));
  CHECK(has({20, 10, 0}));
  CHECK_FALSE(has({20, 10, 10}));
  // every box edge along x has its five lattice points, corners included
  for (double y : {0.0, 30.0})
    for (double z : {0.0, 20.0})
      for (double x = 0; x <= 40; x += 10) CHECK(has({x, y, z}));
}

TEST_CASE("append_box_points: points closer than L_min / 2 to a box face go onto it, not onto a corner") {
  const Grid g = box_40x30x20();
  const Volume<float> h(g, 4.0f);
  CandidatePoints c;
  for (Vec3 q : {Vec3{0.3, 10, 10}, Vec3{0.6, 20, 10}, Vec3{10, 0.2, 19.9}, Vec3{0.2, 0.2, 0.2}, Vec3{39.8, 15, 5}})
    c.points.push_back(h.index_to_world(q));
  append_box_points(h, 1.0, c);  // L_min / 2 = 0.5 mm
  CHECK(c.points[0] == h.index_to_world({0, 10, 10}));   // onto the face x = 0
  CHECK(c.points[1] == h.index_to_world({0.6, 20, 10}));  // 0.6 mm away: stays
  CHECK(c.points[2] == h.index_to_world({10, 0, 20}));    // onto the box edge y = 0, z = 20
  CHECK(c.points[3] == h.index_to_world({0.2, 0.2, 0.2}));  // a corner would be a duplicate: stays
  CHECK(c.points[4] == h.index_to_world({40, 15, 5}));    // onto the face x = 40
  // and the box points after the 8 corners (always there) are spaced around the moved
  // ones: none within L_min of them
  for (std::size_t i = 5 + 8; i < c.points.size(); ++i)
    for (std::size_t k = 0; k < 5; ++k) CHECK(norm2(c.points[i] - c.points[k]) >= 1.0);
}
