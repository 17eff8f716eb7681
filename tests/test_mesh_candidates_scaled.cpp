// CandidateIndex::thin with a scale (the growth's probes, mesh/candidates.hpp) against its
// slow twin, thin of the scaled volume that adapt.hpp's scaled_sizing builds.
#include <doctest/doctest.h>

#include <cmath>
#include <random>

#include "mesh/adapt.hpp"
#include "mesh/candidates.hpp"

using namespace vseg;

TEST_CASE("CandidateIndex::thin(h, s, L_min) equals thin(scaled_sizing(h, s, L_min), L_min)") {
  std::mt19937 rng(31);
  Volume<float> h(23, 19, 15, 0.f);
  h.spacing = {0.7, 0.9, 1.3};
  h.origin = {-3, 2, 1};
  std::uniform_real_distribution<float> uh(0.2f, 9.f);
  for (float& v : h.data) v = uh(rng);
  h.data[17] = NAN;  // NaN stays NaN (radius L_min), inf rejects
  h.data[400] = INFINITY;
  std::uniform_real_distribution<double> ux(-3, -3 + 22 * 0.7), uy(2, 2 + 18 * 0.9), uz(1, 1 + 14 * 1.3);
  Points corners, edges;
  for (int i = 0; i < 6; ++i) corners.push_back({ux(rng), uy(rng), uz(rng)});
  for (int i = 0; i < 1500; ++i) edges.push_back({ux(rng), uy(rng), uz(rng)});
  const CandidateIndex index(corners, edges);
  for (double s : {0.3, 0.77, 1.0, 2.5})
    for (double L_min : {0.5, 1.5}) {
      CAPTURE(s);
      CAPTURE(L_min);
      const CandidatePoints a = index.thin(h, s, L_min);
      const CandidatePoints b = index.thin(scaled_sizing(h, s, L_min), L_min);
      CHECK(a.points.x == b.points.x);
      CHECK(a.points.y == b.points.y);
      CHECK(a.points.z == b.points.z);
      CHECK(a.from_corners == b.from_corners);
      CHECK(a.from_edges == b.from_edges);
      CHECK(a.from_box == b.from_box);
      CHECK(a.points.size() > 8);
    }
}
