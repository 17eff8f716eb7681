// ImageEdges::edge_of_voxel (the rank lookup, mesh/edge_split.hpp) against its slow twin,
// the binary search in the voxel list, on every voxel of random masks.
#include <doctest/doctest.h>

#include <cstdint>
#include <random>

#include "mesh/edge_split.hpp"

using namespace vseg;

namespace {

// A mask of `dims` with about `fraction` of its voxels in the list; some listed voxels not
// marked in the mask and some marked ones not listed (both must give -1).
CannyResult random_edges(std::size_t nx, std::size_t ny, std::size_t nz, double fraction, unsigned seed) {
  CannyResult c;
  Grid g;
  g.dims = {std::int64_t(nx), std::int64_t(ny), std::int64_t(nz)};
  c.edges = Volume<std::uint8_t>(g, 0);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  for (std::size_t n = 0; n < g.num_voxels(); ++n) {
    const double r = u(rng);
    if (r < fraction) {
      c.voxel.push_back(std::uint32_t(n));
      c.position.push_back({double(n), 0, 0});
      c.normal.push_back({1, 0, 0});
      c.magnitude.push_back(1);
      c.edges.data[n] = u(rng) < 0.9 ? 1 : 0;  // 10% listed only
    } else if (r < fraction * 1.1) {
      c.edges.data[n] = 1;  // marked only
    }
  }
  return c;
}

}  // namespace

TEST_CASE("ImageEdges::edge_of_voxel: the rank lookup equals the binary search on every voxel") {
  for (double fraction : {0.0, 0.02, 0.3, 1.0})
    for (std::size_t nx : {1, 7, 64, 65}) {
      CAPTURE(fraction);
      CAPTURE(nx);
      const CannyResult c = random_edges(nx, 9, 5, fraction, 3);
      const ImageEdges e(c);
      std::size_t found = 0, bad = 0;
      for (std::size_t n = 0; n < c.edges.data.size() + 70; ++n) {
        const std::int64_t a = e.edge_of_voxel(n), b = e.edge_of_voxel_search(n);
        bad += a != b;
        found += a >= 0;
        if (a >= 0) bad += c.voxel[std::size_t(a)] != n;
      }
      CHECK(bad == 0);
      if (fraction == 1.0) CHECK(found > 0);
    }
  // A list with a repeated voxel: the search (first occurrence) serves.
  CannyResult d = random_edges(10, 10, 3, 0.2, 5);
  REQUIRE(d.voxel.size() > 3);
  d.voxel.insert(d.voxel.begin() + 2, d.voxel[2]);
  d.position.push_back({0, 0, 0});
  d.normal.push_back({1, 0, 0});
  d.magnitude.push_back(1);
  const ImageEdges e(d);
  std::size_t bad = 0;
  for (std::size_t n = 0; n < d.edges.data.size(); ++n) bad += e.edge_of_voxel(n) != e.edge_of_voxel_search(n);
  CHECK(bad == 0);
}
