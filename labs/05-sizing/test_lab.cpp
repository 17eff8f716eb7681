// Lab 05 tests: the student's control space against the engine's (vseg::medial_axis,
// vseg::local_feature_size, vseg::sizing_field_eq45, vseg::normalize_sizing) and brute-force
// twins of each definition.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "lab.hpp"
#include "volume/edt.hpp"
#include "volume/lfs.hpp"
#include "volume/medial_axis.hpp"
#include "volume/sizing.hpp"

namespace {

// Two edge sheets: a sphere shell and a plane below it.
vseg::Volume<std::uint8_t> edge_mask(int nx, int ny, int nz, vseg::Vec3 spacing) {
  vseg::Volume<std::uint8_t> m(nx, ny, nz, 0);
  m.spacing = spacing;
  const double cx = 0.5 * (nx - 1) * spacing.x, cy = 0.5 * (ny - 1) * spacing.y, cz = 0.6 * (nz - 1) * spacing.z;
  const double R = 0.3 * std::min({nx * spacing.x, ny * spacing.y, nz * spacing.z});
  const double s = std::max({spacing.x, spacing.y, spacing.z});
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        const double x = i * spacing.x - cx, y = j * spacing.y - cy, z = k * spacing.z - cz;
        const double r = std::sqrt(x * x + y * y + z * z);
        m(i, j, k) = std::fabs(r - R) < 0.5 * s || k == 2;
      }
  return m;
}

std::vector<std::uint32_t> voxels_of(const vseg::Volume<std::uint8_t>& m) {
  std::vector<std::uint32_t> v;
  for (std::size_t n = 0; n < m.data.size(); ++n)
    if (m.data[n]) v.push_back(std::uint32_t(n));
  return v;
}

double dist_mm(const vseg::Grid& g, std::size_t a, std::size_t b) {
  const std::int64_t ia = std::int64_t(a) % g.nx(), ja = (std::int64_t(a) / g.nx()) % g.ny(), ka = std::int64_t(a) / (g.nx() * g.ny());
  const std::int64_t ib = std::int64_t(b) % g.nx(), jb = (std::int64_t(b) / g.nx()) % g.ny(), kb = std::int64_t(b) / (g.nx() * g.ny());
  const double dx = g.spacing.x * double(ia - ib), dy = g.spacing.y * double(ja - jb), dz = g.spacing.z * double(ka - kb);
  return std::sqrt(dx * dx + dy * dy + dz * dz);
}

// Slow twin of eq. 4.5.
std::vector<double> brute_eq45(const vseg::Grid& g, const std::vector<std::uint32_t>& e, const std::vector<float>& lfs, double K) {
  std::vector<double> h(g.num_voxels(), std::numeric_limits<double>::infinity());
  for (std::size_t n = 0; n < h.size(); ++n)
    for (std::size_t s = 0; s < e.size(); ++s) h[n] = std::min(h[n], K * dist_mm(g, e[s], n) + double(lfs[s]));
  return h;
}

struct Setup {
  vseg::Volume<std::uint8_t> edges, medial;
  vseg::Volume<float> D;
  std::vector<std::uint32_t> edge_voxels;
  std::vector<float> lfs;  // the engine's
};
Setup setup(int nx, int ny, int nz, vseg::Vec3 sp) {
  Setup s;
  s.edges = edge_mask(nx, ny, nz, sp);
  std::vector<std::uint32_t> nearest;
  s.D = vseg::edt(s.edges, &nearest);
  s.medial = vseg::medial_axis(s.D, nearest);
  s.edge_voxels = voxels_of(s.edges);
  s.lfs = vseg::local_feature_size(s.medial, s.edge_voxels);
  return s;
}

bool rel_close(double a, double b, double tol) { return std::fabs(a - b) <= tol * std::max(1.0, std::fabs(b)); }

}  // namespace

TEST_CASE("step1: medial axis = local maxima of the edge distance (within the engine's axis)") {
  for (vseg::Vec3 sp : {vseg::Vec3{1, 1, 1}, vseg::Vec3{0.8, 1.0, 1.5}}) {
    const Setup s = setup(30, 28, 24, sp);
    const double r_min = std::max({sp.x, sp.y, sp.z});
    const auto m = lab05::medial_local_maxima(s.D, r_min);
    REQUIRE(m.same_geometry(s.D.grid()));
    std::size_t count = 0;
    for (std::int64_t k = 0; k < m.nz(); ++k)
      for (std::int64_t j = 0; j < m.ny(); ++j)
        for (std::int64_t i = 0; i < m.nx(); ++i) {
          bool expect = i > 0 && j > 0 && k > 0 && i + 1 < m.nx() && j + 1 < m.ny() && k + 1 < m.nz() && s.D(i, j, k) > r_min;
          for (int c = -1; c <= 1 && expect; ++c)
            for (int b = -1; b <= 1 && expect; ++b)
              for (int a = -1; a <= 1 && expect; ++a) expect = s.D(i + a, j + b, k + c) <= s.D(i, j, k);
          REQUIRE(bool(m(i, j, k)) == expect);
          if (m(i, j, k)) {
            ++count;
            REQUIRE(s.medial(i, j, k) == 1);  // the engine adds ridge voxels to these
          }
        }
    CHECK(count > 0);
  }
}

TEST_CASE("step2: lfs on the edges equals the engine's and the distance to the nearest medial voxel") {
  const Setup s = setup(30, 28, 24, {0.8, 1.0, 1.5});
  const auto lfs = lab05::local_feature_size(s.medial, s.edge_voxels);
  REQUIRE(lfs.size() == s.edge_voxels.size());
  const auto medial_voxels = voxels_of(s.medial);
  REQUIRE(!medial_voxels.empty());
  for (std::size_t e = 0; e < lfs.size(); ++e) {
    REQUIRE(rel_close(lfs[e], s.lfs[e], 1e-6));
    double best = std::numeric_limits<double>::infinity();
    for (auto m : medial_voxels) best = std::min(best, dist_mm(s.D.grid(), s.edge_voxels[e], m));
    REQUIRE(rel_close(lfs[e], best, 1e-6));
  }
  const vseg::Volume<std::uint8_t> none(s.medial.grid(), 0);
  const auto diag = lab05::local_feature_size(none, s.edge_voxels);
  const auto diag_engine = vseg::local_feature_size(none, s.edge_voxels);
  CHECK(rel_close(diag.front(), diag_engine.front(), 1e-6));
  CHECK(rel_close(diag.back(), std::sqrt(24.0 * 24 + 28.0 * 28 + 36.0 * 36), 1e-6));
}

TEST_CASE("step3: eq. 4.5 by brute force equals the definition; the engine's field is within its bound") {
  const Setup s = setup(20, 18, 16, {1, 1, 1});
  for (double K : {0.0, 0.3, 0.8, 2.0}) {
    const auto h = lab05::sizing_brute(s.D.grid(), s.edge_voxels, s.lfs, K);
    REQUIRE(h.same_geometry(s.D.grid()));
    const auto ref = brute_eq45(s.D.grid(), s.edge_voxels, s.lfs, K);
    vseg::SizingStats st;
    const auto engine = vseg::sizing_field_eq45(s.D.grid(), s.edge_voxels, s.lfs, K, &st);
    const double lfs_min = *std::min_element(s.lfs.begin(), s.lfs.end());
    for (std::size_t n = 0; n < ref.size(); ++n) {
      REQUIRE(rel_close(h.data[n], ref[n], 1e-6));
      // the engine's propagation: a true candidate, at most (rho - 1)(h - lfs_min) above
      REQUIRE(engine.data[n] >= float(ref[n]) * (1 - 1e-6f));
      REQUIRE(engine.data[n] <= ref[n] + (st.rho - 1) * (ref[n] - lfs_min) + 1e-3 * ref[n]);
    }
  }
}

TEST_CASE("step4: eq. 4.5 by propagation: true candidates, within the 26-path bound, nearly always exact") {
  for (vseg::Vec3 sp : {vseg::Vec3{1, 1, 1}, vseg::Vec3{0.8, 1.0, 1.5}}) {
    const Setup s = setup(24, 22, 20, sp);
    for (double K : {0.0, 0.5, 1.5}) {
      const auto h = lab05::sizing_propagate(s.D.grid(), s.edge_voxels, s.lfs, K);
      REQUIRE(h.same_geometry(s.D.grid()));
      const auto ref = brute_eq45(s.D.grid(), s.edge_voxels, s.lfs, K);
      vseg::SizingStats st;
      const auto engine = vseg::sizing_field_eq45(s.D.grid(), s.edge_voxels, s.lfs, K, &st);
      const double lfs_min = *std::min_element(s.lfs.begin(), s.lfs.end());
      std::size_t exact = 0, as_engine = 0;
      for (std::size_t n = 0; n < ref.size(); ++n) {
        REQUIRE(h.data[n] >= float(ref[n]) * (1 - 1e-6f));
        REQUIRE(h.data[n] <= ref[n] + (st.rho - 1) * (ref[n] - lfs_min) + 1e-4 * ref[n]);
        exact += rel_close(h.data[n], ref[n], 1e-6);
        as_engine += rel_close(h.data[n], engine.data[n], 1e-6);
      }
      MESSAGE("spacing " << sp.x << " x " << sp.y << " x " << sp.z << ", K = " << K << ": " << exact << " of "
              << ref.size() << " voxels exact, " << as_engine << " as the engine");
      CHECK(double(exact) >= 0.95 * double(ref.size()));
      if (K == 0) CHECK(exact == ref.size());  // K = 0: the smallest lfs everywhere
    }
  }
}

TEST_CASE("step5: eq. 5.1 normalisation and the L_min clamp equal the engine's") {
  const Setup s = setup(24, 22, 20, {0.8, 1.0, 1.5});
  const auto h0 = vseg::sizing_field_eq45(s.D.grid(), s.edge_voxels, s.lfs, 0.8);
  for (double T_avg : {0.0, 5.0, 50.0})
    for (double L_min : {0.0, 1.5, 8.0}) {
      auto mine = h0, engine = h0;
      const double m = lab05::normalize_sizing(mine, T_avg, L_min);
      const double me = vseg::normalize_sizing(engine, T_avg, L_min);
      REQUIRE(rel_close(m, me, 1e-12));
      double sum = 0;
      for (std::size_t n = 0; n < mine.data.size(); ++n) {
        REQUIRE(rel_close(mine.data[n], engine.data[n], 1e-6));
        REQUIRE(mine.data[n] >= float(L_min));
        sum += mine.data[n];
      }
      if (T_avg > 0 && L_min == 0) CHECK(rel_close(sum / double(mine.data.size()), T_avg, 1e-5));
    }
}
