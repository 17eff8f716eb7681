// Tests of the fast 3-D SUSAN response (src/volume/susan3d: min/max skip, early stop, the
// band around the edges) against its slow twin, susan_response_reference (every voxel, every
// offset), and of the corners found from a band against those found over every voxel.
#include <doctest/doctest.h>
#include <omp.h>

#include <cmath>
#include <random>

#include "phantom_raster.hpp"
#include "volume/canny3d.hpp"
#include "volume/susan3d.hpp"

using namespace vseg;

namespace {

std::vector<float> as_vector(const Volume<float>& v) { return {v.data.begin(), v.data.end()}; }

// The brute-force box dilation of susan_band.
Volume<std::uint8_t> band_brute(const Volume<std::uint8_t>& m, double band_mm) {
  int R[3];
  for (int a = 0; a < 3; ++a) R[a] = int(std::floor(band_mm / m.spacing[a] + 1e-9));
  Volume<std::uint8_t> out(m.grid(), 0);
  for (std::int64_t k = 0; k < m.nz(); ++k)
    for (std::int64_t j = 0; j < m.ny(); ++j)
      for (std::int64_t i = 0; i < m.nx(); ++i) {
        bool any = false;
        for (std::int64_t c = std::max<std::int64_t>(0, k - R[2]); c <= std::min(m.nz() - 1, k + R[2]) && !any; ++c)
          for (std::int64_t b = std::max<std::int64_t>(0, j - R[1]); b <= std::min(m.ny() - 1, j + R[1]) && !any; ++b)
            for (std::int64_t a = std::max<std::int64_t>(0, i - R[0]); a <= std::min(m.nx() - 1, i + R[0]); ++a)
              if (m(a, b, c)) {
                any = true;
                break;
              }
        out(i, j, k) = any;
      }
  return out;
}

}  // namespace

TEST_CASE("susan response: skipping and the early stop give the reference's values bit for bit") {
  // A noisy box (corners, faces, flat regions) and a ball, isotropic and anisotropic.
  for (const Vec3 sp : {Vec3{1, 1, 1}, Vec3{0.6, 0.6, 1.3}}) {
    CAPTURE(sp.z);
    testing::Box box{{5.3, 6.1, 5.7}, {14.2, 13.6, 15.8}};
    Volume<float> v = testing::rasterize(box, 26, 26, 18, sp, 10.f, 110.f, 4, 6.f, 5);
    testing::Ball ball{{8, 9, 10}, 3.2};
    const Volume<float> b = testing::rasterize(ball, 26, 26, 18, sp, 0.f, -70.f, 4, 0.f, 1);
    for (std::size_t n = 0; n < v.data.size(); ++n) v.data[n] += b.data[n];
    for (double lattice : {0.0, 1.2}) {
    CAPTURE(lattice);
    SusanParams p;
    p.radius_mm = 3;
    p.t = 40;
    p.mask_spacing_mm = lattice;
    const Volume<float> ref = susan_response_reference(v, p);
    const SusanResult fast = susan_3d(v, p);
    CHECK(as_vector(fast.response) == as_vector(ref));
    std::size_t positive = 0;
    for (float x : ref.data) positive += x > 0;
    CHECK(positive > 0);  // the comparison sees responses, not only zeros
    // Within a band (here: a random mask) the response is the reference's, 0 outside.
    Volume<std::uint8_t> where(v.grid(), 0);
    std::mt19937 rng(2);
    for (auto& x : where.data) x = rng() % 3 == 0;
    const SusanResult banded = susan_3d(v, p, &where);
    std::vector<float> expect = as_vector(ref);
    for (std::size_t n = 0; n < expect.size(); ++n)
      if (!where.data[n]) expect[n] = 0;
    CHECK(as_vector(banded.response) == expect);
    // The mask lattice: every offset at lattice 0 (and on an axis of spacing >= the lattice);
    // at 1.2 mm, the nearest voxel of each multiple of 1.2 mm on an axis of finer spacing,
    // listed here from the lattice points.
    std::size_t expect_n = 0;
    const int R[3] = {int(3 / sp.x + 1e-9), int(3 / sp.y + 1e-9), int(3 / sp.z + 1e-9)};
    std::vector<int> axis_offsets[3];
    for (int ax = 0; ax < 3; ++ax) {
      const double h = sp[ax];
      for (int o = -R[ax]; o <= R[ax]; ++o) {
        bool hit = lattice == 0 || h >= lattice;
        for (int k = -20; k <= 20 && !hit; ++k) hit = std::fabs(k * lattice / h - o) < 0.5;
        if (hit) axis_offsets[ax].push_back(o);
      }
    }
    if (lattice > 0 && sp.x == 0.6) CHECK(axis_offsets[0] == std::vector<int>{-4, -2, 0, 2, 4});
    if (lattice > 0 && sp.x == 1) CHECK(axis_offsets[0] == std::vector<int>{-2, -1, 0, 1, 2});  // 3.6 mm is beyond r
    for (int oc : axis_offsets[2])
      for (int ob : axis_offsets[1])
        for (int oa : axis_offsets[0])
          expect_n += std::pow(oa * sp.x, 2) + std::pow(ob * sp.y, 2) + std::pow(oc * sp.z, 2) <= 9 * (1 + 1e-12);
    CHECK(fast.mask_size == expect_n);
    }
  }
}

TEST_CASE("susan_band: the box dilation equals the brute-force one; 1 and 2 threads agree") {
  Volume<std::uint8_t> m(23, 17, 11, 0);
  m.spacing = {0.5, 0.8, 1.5};
  std::mt19937 rng(9);
  for (auto& x : m.data) x = rng() % 97 == 0 ? std::uint8_t(1 + rng() % 200) : 0;
  for (double band : {0.0, 0.4, 1.0, 2.3, 4.0}) {
    CAPTURE(band);
    omp_set_num_threads(1);
    const Volume<std::uint8_t> one = susan_band(m, band);
    omp_set_num_threads(2);
    const Volume<std::uint8_t> two = susan_band(m, band);
    const Volume<std::uint8_t> brute = band_brute(m, band);
    CHECK(std::equal(one.data.begin(), one.data.end(), brute.data.begin()));
    CHECK(std::equal(two.data.begin(), two.data.end(), brute.data.begin()));
  }
  CHECK_THROWS_AS(susan_band(m, -1), Error);
}

TEST_CASE("susan_3d: box phantoms, the corners found in a band around the Canny edges are those of every voxel") {
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> u(0, 1);
  for (unsigned trial = 0; trial < 3; ++trial) {
    CAPTURE(trial);
    testing::Box box{{7 + 3 * u(rng), 7 + 3 * u(rng), 7 + 3 * u(rng)}, {26 + 4 * u(rng), 26 + 4 * u(rng), 26 + 4 * u(rng)}};
    const Volume<float> v = testing::rasterize(box, 38, 38, 38, {1, 1, 1}, 10.f, 110.f, 6, 2.f, 8 + trial);
    const CannyResult edges = canny_3d(v, {1.0, 8, 20});
    REQUIRE(edges.voxel.size() > 0);
    const Volume<std::uint8_t> band = susan_band(edges.edges, 2.0);
    SusanParams p;
    const SusanResult all = susan_3d(v, p), near = susan_3d(v, p, &band);
    CHECK(all.corners.size() == 8);
    CHECK(near.voxel == all.voxel);
    CHECK(near.corners.x == all.corners.x);
    CHECK(near.corners.y == all.corners.y);
    CHECK(near.corners.z == all.corners.z);
    CHECK(near.strength == all.strength);
  }
  Volume<float> v(8, 8, 8, 1.f);
  Volume<std::uint8_t> wrong(8, 8, 7, 1);
  CHECK_THROWS_AS(susan_3d(v, {}, &wrong), Error);
}

TEST_CASE("susan_3d: without the response volume the corners are the same") {
  // Box phantoms with noise (many raw responses along the edges that fail the shape test),
  // isotropic and anisotropic, over every voxel and in a band, 1 and 2 threads.
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(0, 1);
  for (unsigned trial = 0; trial < 4; ++trial) {
    CAPTURE(trial);
    const Vec3 sp = trial % 2 ? Vec3{0.7, 0.7, 1.2} : Vec3{1, 1, 1};
    testing::Box box{{6 + 3 * u(rng), 6 + 3 * u(rng), 7 + 3 * u(rng)}, {22 + 4 * u(rng), 22 + 4 * u(rng), 30 + 4 * u(rng)}};
    Volume<float> v = testing::rasterize(box, 36, 36, 30, sp, 10.f, 110.f, 6, 8.f, 20 + trial);
    testing::Ball ball{{14 + 2 * u(rng), 15, 16}, 3.5};
    const Volume<float> b = testing::rasterize(ball, 36, 36, 30, sp, 0.f, -60.f, 4, 0.f, 3);
    for (std::size_t n = 0; n < v.data.size(); ++n) v.data[n] += b.data[n];
    SusanParams p;
    p.radius_mm = 3.5;
    p.t = 30;
    p.min_response_fraction = trial < 2 ? 0.1 : 0.0;
    const CannyResult edges = canny_3d(v, {1.0, 8, 20});
    const Volume<std::uint8_t> band = susan_band(edges.edges, 1.5);
    for (const Volume<std::uint8_t>* where : {(const Volume<std::uint8_t>*)nullptr, &band}) {
      CAPTURE(where != nullptr);
      const SusanResult full = susan_3d(v, p, where);
      SusanParams q = p;
      q.with_response = false;
      omp_set_num_threads(1);
      const SusanResult one = susan_3d(v, q, where);
      omp_set_num_threads(2);
      const SusanResult two = susan_3d(v, q, where);
      CHECK(full.voxel.size() >= 8);
      CHECK(one.response.data.empty());
      for (const SusanResult* r : {&one, &two}) {
        CHECK(r->voxel == full.voxel);
        CHECK(r->corners.x == full.corners.x);
        CHECK(r->corners.y == full.corners.y);
        CHECK(r->corners.z == full.corners.z);
        CHECK(r->strength == full.strength);
      }
      // The full response had voxels that the shape test dropped (the test is exercised).
      const Volume<float> raw = [&] {
        SusanParams off = p;
        off.min_compactness = 0;
        return susan_3d(v, off, where).response;
      }();
      std::size_t dropped = 0;
      for (std::size_t n = 0; n < raw.data.size(); ++n) dropped += raw.data[n] > 0 && full.response.data[n] == 0;
      CHECK(dropped > 0);
    }
  }
}
