// control_space without its intermediates (SizingParams::keep_intermediates = false, the
// pipeline's memory at clinical sizes): the same h, the intermediate volumes released.
#include <doctest/doctest.h>

#include <cmath>

#include "volume/sizing.hpp"

using namespace vseg;

TEST_CASE("control_space: keep_intermediates false gives the same h and releases the intermediate volumes") {
  Volume<std::uint8_t> edges(40, 36, 30, 0);
  edges.spacing = {0.7, 0.7, 1.1};
  for (std::int64_t k = 0; k < edges.nz(); ++k)
    for (std::int64_t j = 0; j < edges.ny(); ++j)
      for (std::int64_t i = 0; i < edges.nx(); ++i) {
        const double r = std::sqrt(std::pow((i - 19.5) * 0.7, 2) + std::pow((j - 17) * 0.7, 2) + std::pow((k - 14) * 1.1, 2));
        edges(i, j, k) = std::abs(r - 9) < 0.5 || (i == 5 && j > 4 && j < 30 && k > 3 && k < 25);
      }
  SizingParams p;
  const ControlSpace kept = control_space(edges, p);
  p.keep_intermediates = false;
  const ControlSpace lean = control_space(edges, p);
  CHECK(std::equal(lean.h.data.begin(), lean.h.data.end(), kept.h.data.begin(), kept.h.data.end()));
  CHECK(lean.h.same_geometry(kept.h));
  CHECK(lean.lfs == kept.lfs);
  CHECK(lean.edge_voxels == kept.edge_voxels);
  CHECK(lean.stats.mean_raw == kept.stats.mean_raw);
  CHECK(lean.edge_distance.data.empty());
  CHECK(lean.medial.data.empty());
  CHECK(lean.h_raw.data.empty());
  CHECK(!kept.edge_distance.data.empty());
  CHECK(!kept.h_raw.data.empty());
}
