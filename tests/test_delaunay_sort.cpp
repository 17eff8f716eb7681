// Tests of src/delaunay/spatial_sort: the Hilbert index, the BRIO order and the exact
// duplicates it finds.
#include <doctest/doctest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <random>
#include <vector>

#include "delaunay/spatial_sort.hpp"
#include "delaunay_test_util.hpp"

using namespace vseg;
using namespace vseg::testing;

TEST_CASE("hilbert_index: a bijection whose consecutive cells are face neighbours") {
  const int bits = 3, n = 1 << bits;
  std::vector<std::array<int, 3>> cell(n * n * n, {-1, -1, -1});
  for (int x = 0; x < n; ++x)
    for (int y = 0; y < n; ++y)
      for (int z = 0; z < n; ++z) {
        const std::uint64_t h = hilbert_index(x, y, z, bits);
        REQUIRE(h < cell.size());
        CHECK(cell[h][0] == -1);
        cell[h] = {x, y, z};
      }
  for (std::size_t h = 1; h < cell.size(); ++h) {
    const int d = std::abs(cell[h][0] - cell[h - 1][0]) + std::abs(cell[h][1] - cell[h - 1][1]) +
                  std::abs(cell[h][2] - cell[h - 1][2]);
    CHECK(d == 1);
  }
}

TEST_CASE("hilbert_index: the automaton equals Skilling's transform on every cell up to 2^7, and at 21 bits") {
  std::size_t differ = 0;
  for (int bits = 1; bits <= 7; ++bits) {
    const std::uint32_t n = 1u << bits;
    for (std::uint32_t x = 0; x < n; ++x)
      for (std::uint32_t y = 0; y < n; ++y)
        for (std::uint32_t z = 0; z < n; ++z) differ += hilbert_index(x, y, z, bits) != hilbert_index_reference(x, y, z, bits);
  }
  CHECK(differ == 0);
  std::mt19937_64 rng(5);
  for (int i = 0; i < 100000; ++i) {
    const std::uint32_t x = rng() & 0x1fffff, y = rng() & 0x1fffff, z = rng() & 0x1fffff;
    differ += hilbert_index(x, y, z, 21) != hilbert_index_reference(x, y, z, 21);
  }
  CHECK(differ == 0);
}

TEST_CASE("brio_sort: a deterministic permutation in rounds of doubling size, short steps inside them") {
  const Points p = random_points(20000, 3);
  std::vector<std::uint32_t> a(p.size()), b;
  for (std::size_t i = 0; i < a.size(); ++i) a[i] = std::uint32_t(i);
  const PointView view{p.x.data(), p.y.data(), p.z.data(), 1};
  BrioRounds rounds;
  brio_sort(view, a, {}, &rounds);
  b.resize(p.size());
  for (std::size_t i = 0; i < b.size(); ++i) b[i] = std::uint32_t(i);
  brio_sort(view, b);
  CHECK(a == b);
  std::vector<std::uint32_t> s = a;
  std::sort(s.begin(), s.end());
  for (std::size_t i = 0; i < s.size(); ++i) REQUIRE(s[i] == i);
  // 20000 points, min_round 1000: 6 rounds, the last holding about half of them, the first
  // (20000 / 32 expected) at most about min_round.
  const std::vector<std::size_t>& ends = rounds.ends;
  REQUIRE(ends.size() == 6);
  CHECK(ends.back() == p.size());
  CHECK(std::is_sorted(ends.begin(), ends.end()));
  const double last = double(ends[5] - ends[4]), before = double(ends[4] - ends[3]);
  CHECK(std::abs(last - 10000.0) < 500.0);  // binomial: sigma ~ 71
  CHECK(std::abs(before - 5000.0) < 400.0);
  CHECK(ends[0] < 1000);
  // Every round is Hilbert-ordered: mean step far below random (~0.66), largest in the
  // smallest rounds (sparser points).
  for (std::size_t r = 3; r < ends.size(); ++r) {
    double step = 0;
    for (std::size_t i = ends[r - 1] + 1; i < ends[r]; ++i) {
      const Vec3 d = p[a[i]] - p[a[i - 1]];
      step += std::sqrt(d.x * d.x + d.y * d.y + d.z * d.z);
    }
    step /= double(ends[r] - ends[r - 1] - 1);
    CHECK(step < 0.2);
  }
}

TEST_CASE("brio_sort: the same order with 1 and 2 threads (parallel keys and radix passes)") {
  const Points p = random_points(300000, 5);  // rounds of >= 65536 points use the threads
  const PointView view{p.x.data(), p.y.data(), p.z.data(), 1};
  std::vector<std::uint32_t> a(p.size()), b(p.size());
  for (std::size_t i = 0; i < a.size(); ++i) a[i] = b[i] = std::uint32_t(i);
  SpatialSortOptions two;
  two.threads = 2;
  brio_sort(view, a);
  brio_sort(view, b, two);
  CHECK(a == b);
}

TEST_CASE("exact_duplicates: groups of equal points map to their smallest rank, in any order") {
  Points p = random_points(5000, 9);
  p.push_back(p[10]);                 // 5000 ~ 10
  p.push_back(p[10]);                 // 5001 ~ 10
  p.push_back({0.0, 0.5, 0.25});      // 5002
  p.push_back({-0.0, 0.5, 0.25});     // 5003 ~ 5002 (-0 == +0)
  p.push_back({0.5, 0.5, std::nextafter(0.25, 1.0)});  // one ulp away: not a duplicate
  const PointView view{p.x.data(), p.y.data(), p.z.data(), 1};
  std::vector<std::uint32_t> ids(p.size()), rank(p.size());
  for (std::size_t i = 0; i < ids.size(); ++i) ids[i] = std::uint32_t(i);
  rank = ids;
  rank[5001] = 0;  // the smallest rank of the group {10, 5000, 5001} is point 5001
  rank[0] = 5001;
  for (int shuffled = 0; shuffled < 2; ++shuffled) {
    if (shuffled) std::shuffle(ids.begin(), ids.end(), std::mt19937_64(3));
    const auto d = exact_duplicates(view, ids.data(), ids.size(), rank.data(), 2);
    const std::vector<std::pair<std::uint32_t, std::uint32_t>> expect = {{10, 5001}, {5000, 5001}, {5003, 5002}};
    CHECK(d == expect);
  }
}

TEST_CASE("brio_sort: the twins it finds are exact_duplicates', also in one crowded cell") {
  // A tight cluster and one far point: the cluster shares a handful of Hilbert cells, so
  // the runs of equal keys are long and hold distinct points next to equal ones.
  Points p;
  std::mt19937_64 rng(17);
  std::uniform_int_distribution<int> cell(0, 9);
  for (int i = 0; i < 3000; ++i) p.push_back({1e-6 * cell(rng), 1e-6 * cell(rng), 0.5 + 1e-6 * cell(rng)});
  p.push_back({1000.0, -1000.0, 1000.0});
  p.push_back({0.0, 0.0, 0.5});
  p.push_back({-0.0, 0.0, 0.5});  // -0 == +0
  const PointView view{p.x.data(), p.y.data(), p.z.data(), 1};
  std::vector<std::uint32_t> ids(p.size()), rank(p.size());
  for (std::size_t i = 0; i < ids.size(); ++i) ids[i] = std::uint32_t(i);
  for (std::size_t i = 0; i < rank.size(); ++i) rank[i] = std::uint32_t((i * 7919) % rank.size());  // a permutation
  const Twins expect = exact_duplicates(view, ids.data(), ids.size(), rank.data());
  REQUIRE(expect.size() > 1500);  // 3000 points on 10^3 positions: most have twins
  for (bool brio : {true, false}) {
    SpatialSortOptions options;
    options.brio = brio;
    std::vector<std::uint32_t> order = ids;
    BrioRounds rounds;
    brio_sort(view, order, options, &rounds, rank.data());
    CHECK(rounds.twins == expect);
    std::vector<std::uint32_t> sorted = order;
    std::sort(sorted.begin(), sorted.end());
    CHECK(sorted == ids);
  }
  // Without ranks, a point's rank is its id.
  const Twins by_id = exact_duplicates(view, ids.data(), ids.size(), ids.data());
  std::vector<std::uint32_t> order = ids;
  BrioRounds rounds;
  brio_sort(view, order, {}, &rounds);
  CHECK(rounds.twins == by_id);
}
