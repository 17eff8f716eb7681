// Lab 02 tests: the student's triangulations tet for tet against the engine's Triangulation
// and its plain twin vseg::bowyer_watson_reference, and the empty-sphere property checked by
// brute force.
#include <doctest/doctest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

#include "delaunay/bowyer_watson_reference.hpp"
#include "delaunay/predicates.hpp"
#include "delaunay/spatial_sort.hpp"
#include "delaunay/triangulation.hpp"
#include "common/lab.hpp"
#include "lab.hpp"

namespace {

using Rng = lab::Rng;

vseg::Points random_points(std::size_t n, std::uint64_t seed, bool ball = false) {
  Rng r{seed};
  vseg::Points p;
  while (p.size() < n) {
    const double x = 2 * r.uniform() - 1, y = 2 * r.uniform() - 1, z = 2 * r.uniform() - 1;
    if (ball && x * x + y * y + z * z > 1) continue;
    p.push_back({10 * x, 10 * y, 10 * z});
  }
  return p;
}

// The engine's tets in the lab's format (input indices, sorted).
std::vector<lab02::Tet> engine_tets(const vseg::Points& p) {
  vseg::Triangulation tri(p);
  std::vector<lab02::Tet> out;
  for (std::size_t t = 0; t < tri.num_slots(); ++t) {
    if (!tri.is_live(vseg::TetId(t)) || tri.is_ghost(vseg::TetId(t))) continue;
    lab02::Tet c;
    for (int i = 0; i < 4; ++i) c[i] = tri.input_id[tri.tet_v[4 * t + i]];
    std::sort(c.begin(), c.end());
    out.push_back(c);
  }
  std::sort(out.begin(), out.end());
  return out;
}

// Slow twin of the Delaunay property: no input point strictly inside any tet's circumsphere.
bool empty_spheres(const vseg::Points& p, const std::vector<lab02::Tet>& tets) {
  auto xyz = [&](std::uint32_t i) { return std::array<double, 3>{p.x[i], p.y[i], p.z[i]}; };
  for (const auto& t : tets) {
    auto a = xyz(t[0]), b = xyz(t[1]), c = xyz(t[2]), d = xyz(t[3]);
    if (vseg::orient3d(a.data(), b.data(), c.data(), d.data()) < 0) std::swap(c, d);
    for (std::uint32_t q = 0; q < p.size(); ++q) {
      auto e = xyz(q);
      if (vseg::insphere(a.data(), b.data(), c.data(), d.data(), e.data()) > 0) return false;
    }
  }
  return true;
}

}  // namespace

TEST_CASE("step1: naive Bowyer-Watson on 60 points: the reference's tets, every circumsphere empty") {
  for (std::uint64_t seed : {1, 2, 3}) {
    const auto p = random_points(60, seed);
    const auto tets = lab02::delaunay_naive(p);
    REQUIRE(!tets.empty());
    CHECK(empty_spheres(p, tets));
    CHECK(tets == vseg::bowyer_watson_reference(p));
  }
  // the smallest case: one tet
  vseg::Points four;
  four.push_back({0, 0, 0}), four.push_back({1, 0, 0}), four.push_back({0, 1, 0}), four.push_back({0, 0, 1});
  CHECK(lab02::delaunay_naive(four) == std::vector<lab02::Tet>{{0, 1, 2, 3}});
}

TEST_CASE("step2: naive Bowyer-Watson on 700 points equals Triangulation tet for tet") {
  for (bool ball : {false, true}) {
    const auto p = random_points(700, 10 + ball, ball);
    CHECK(lab02::delaunay_naive(p) == engine_tets(p));
  }
}

TEST_CASE("step3: Bowyer-Watson with a walk equals Triangulation (10000 points, any insertion order)") {
  const auto p = random_points(10000, 20);
  const auto ref = engine_tets(p);
  CHECK(lab02::delaunay_walk(p) == ref);
  std::vector<std::uint32_t> rev(p.size());
  for (std::size_t i = 0; i < rev.size(); ++i) rev[i] = std::uint32_t(rev.size() - 1 - i);
  CHECK(lab02::delaunay_walk(p, &rev) == ref);
  const auto b = random_points(600, 21, true);
  const auto walk_b = lab02::delaunay_walk(b);
  CHECK(walk_b == engine_tets(b));
  CHECK(walk_b == lab02::delaunay_naive(b));
}

TEST_CASE("step4: the walk's work: short walks in spatial order, small cavities") {
  const auto p = random_points(10000, 30);
  std::vector<std::uint32_t> sorted(p.size());
  for (std::uint32_t i = 0; i < sorted.size(); ++i) sorted[i] = i;
  vseg::brio_sort({p.x.data(), p.y.data(), p.z.data(), 1}, sorted);
  lab02::WalkStats input, brio;
  const auto a = lab02::delaunay_walk(p, nullptr, &input);
  const auto b = lab02::delaunay_walk(p, &sorted, &brio);
  CHECK(a == b);
  const double n = double(p.size());
  MESSAGE("per point, input order: " << input.walk_steps / n << " walk steps, " << input.insphere_tests / n
          << " insphere tests, " << input.cavity_tets / n << " cavity tets; BRIO order: " << brio.walk_steps / n
          << " walk steps, " << brio.insphere_tests / n << " insphere tests");
  // every insertion removes at least one tet; a cavity's tests are its tets and their neighbours
  CHECK(input.cavity_tets >= p.size());
  CHECK(input.insphere_tests >= input.cavity_tets - p.size());
  CHECK(input.insphere_tests / n < 4 * input.cavity_tets / n + 4);
  // random order walks across the mesh (about n^(1/3) steps), spatial order a few steps
  CHECK(input.walk_steps / n > 5);
  CHECK(brio.walk_steps / n < 0.5 * input.walk_steps / n);
}
