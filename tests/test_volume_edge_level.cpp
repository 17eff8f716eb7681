// Edge localisation at the mid-level of the ramp (volume/edge_level.hpp): blurred steps and
// layers of known position, against the tissue-selective detector's positions and against a
// slow twin that samples the profile densely.
#include <doctest/doctest.h>
#include <omp.h>

#include <cmath>
#include <vector>

#include "volume/canny3d.hpp"
#include "volume/edge_level.hpp"
#include "volume/power_law.hpp"
#include "volume/tissue_edges.hpp"

using namespace vseg;

namespace {

double Phi(double x) { return 0.5 * std::erfc(-x / std::sqrt(2.0)); }

// A volume whose value at world point p is f(signed distance of p from the plane n.p = c).
template <class F>
Volume<float> planar(std::array<std::int64_t, 3> dims, Vec3 spacing, Vec3 n, double c, F f) {
  Grid g;
  g.dims = dims;
  g.spacing = spacing;
  Volume<float> v(g);
  for (std::int64_t k = 0; k < dims[2]; ++k)
    for (std::int64_t j = 0; j < dims[1]; ++j)
      for (std::int64_t i = 0; i < dims[0]; ++i) {
        const Vec3 p = g.index_to_world({double(i), double(j), double(k)});
        v.data[g.index(i, j, k)] = float(f(dot(n, p) - c));
      }
  return v;
}

// The slow twin: the step of the same area (edge_level.hpp) from a dense sampling of the profile.
double dense_offset(const Volume<float>& img, Vec3 p, Vec3 n) {
  // Sampling through edge_midlevel_offset's own definition is what we test, so use a direct
  // trilinear evaluation here.
  auto val = [&](double s) {
    Vec3 q = img.world_to_index(p + s * n);
    double x = std::clamp(q.x, 0.0, double(img.nx() - 1)), y = std::clamp(q.y, 0.0, double(img.ny() - 1)),
           z = std::clamp(q.z, 0.0, double(img.nz() - 1));
    std::int64_t i0 = std::min<std::int64_t>(std::int64_t(x), img.nx() - 2), j0 = std::min<std::int64_t>(std::int64_t(y), img.ny() - 2),
                 k0 = std::min<std::int64_t>(std::int64_t(z), img.nz() - 2);
    double fx = x - i0, fy = y - j0, fz = z - k0, r = 0;
    for (int c = 0; c < 8; ++c) {
      const int a = c & 1, b = (c >> 1) & 1, d = c >> 2;
      r += (a ? fx : 1 - fx) * (b ? fy : 1 - fy) * (d ? fz : 1 - fz) * img.data[img.index(i0 + a, j0 + b, k0 + d)];
    }
    return r;
  };
  // The range edge_midlevel_offset walks: 3 voxels along n's dominant grid axis each way; the
  // step of the same area over it, by a dense midpoint sum (these ramps are symmetric and end
  // in plateaus inside the range, so the fast version's 5%-slope stops cut equal tails).
  const Vec3 d{n.x / img.spacing.x, n.y / img.spacing.y, n.z / img.spacing.z};
  const double range = 3 / std::max({std::fabs(d.x), std::fabs(d.y), std::fabs(d.z)});
  const double lo = val(-range), hi = val(range), ds = range / 4096;
  double area = 0;
  for (double s = -range + ds / 2; s < range; s += ds) area += (val(s) - lo) / (hi - lo) * ds;
  return range - area;
}

}  // namespace

TEST_CASE("edge mid-level: a blurred soft tissue / bone step, the detector's bone-window positions moved onto the interface") {
  const Vec3 n = normalized(Vec3{1, 0.35, 0.2});
  const double c = 24.1, sigma = 0.7;  // mm
  const Volume<float> img = planar({40, 40, 40}, {1.2, 1.2, 1.2}, n, c, [&](double d) { return 40 + 1610 * Phi(d / sigma); });
  const CannyResult detected = tissue_edges(img, tissue_presets("bone,soft"));
  REQUIRE(detected.position.size() > 500);
  CannyResult moved = detected;
  const EdgeLevelStats st = relocate_edges_to_midlevel(moved, img);
  double bias_before = 0, bias_after = 0, worst_after = 0;
  std::size_t inner = 0;
  for (std::size_t e = 0; e < moved.position.size(); ++e) {
    const Vec3 p = detected.position[e], q = moved.position[e];
    // Away from the box's border, where the profile is cut.
    const Vec3 idx = img.world_to_index(p);
    if (idx.x < 4 || idx.y < 4 || idx.z < 4 || idx.x > 35 || idx.y > 35 || idx.z > 35) continue;
    ++inner;
    bias_before += dot(n, p) - c, bias_after += dot(n, q) - c;
    worst_after = std::max(worst_after, std::fabs(dot(n, q) - c));
  }
  REQUIRE(inner > 300);
  bias_before /= double(inner), bias_after /= double(inner);
  MESSAGE("mean signed distance from the interface: detector " << bias_before << " mm, mid-level " << bias_after
                                                              << " mm (worst " << worst_after << "), moved " << st.moved);
  CHECK(bias_before < -0.3);            // the windows place the edge on the dark side
  CHECK(std::fabs(bias_after) < 0.03);  // the mid-level on it
  CHECK(worst_after < 0.08);
  CHECK(st.moved >= inner);
  CHECK(st.mean_signed_shift_mm > 0.3);  // towards brighter
}

TEST_CASE("edge mid-level: anisotropic voxels and an oblique plane, equal to the dense slow twin") {
  const Vec3 n = normalized(Vec3{0.3, -0.2, 0.93});
  const double c = 12;
  const Volume<float> img = planar({24, 24, 12}, {0.5, 0.5, 2.0}, n, c, [&](double d) { return -1000 + 1040 * Phi(d / 0.9); });
  int checked = 0;
  for (double t = -0.6; t <= 0.6; t += 0.3)
    for (double a = 5; a <= 7; a += 0.5) {
      const Vec3 on = img.index_to_world({a * 1.7, a * 1.5, 0}) ;
      // The point on the plane above (index) column `on`, shifted by t mm along n.
      const Vec3 base = on + (c - dot(n, on)) / n.z * Vec3{0, 0, 1};
      const Vec3 p = base + t * n;
      const Vec3 idx = img.world_to_index(p);
      if (idx.z < 3 || idx.z > 8) continue;
      const double s = edge_midlevel_offset(img, p, n);
      REQUIRE(std::isfinite(s));
      CHECK(std::fabs(dot(n, p + s * n) - c) < 0.12);  // 6% of the 2 mm voxel: trilinear between slices
      CHECK(std::fabs(s - dense_offset(img, p, n)) < 0.05);  // 2.5% of the 2 mm voxel: quarter-voxel trapezoids, 5%-slope stops
      ++checked;
    }
  CHECK(checked >= 10);
}

TEST_CASE("edge mid-level: a layer thinner than the blur, a step of low contrast, and a second ramp beyond a plateau") {
  const Vec3 n{1, 0, 0};
  SUBCASE("a 1.8 mm bone layer: both faces from 0.45 mm outside to within 0.32 mm (the layer's peak is 80% of the step)") {
    const double w = 1.8, sigma = 0.7, x0 = 20.0;
    const Volume<float> img = planar({40, 8, 8}, {1.0, 1.0, 1.0}, n, x0, [&](double d) {
      return 40 + 1610 * (Phi((d + w / 2) / sigma) - Phi((d - w / 2) / sigma));
    });
    // Detector-like starting points at the true faces -/+ 0.45 mm (outside), normals towards the layer.
    const double sl = edge_midlevel_offset(img, {x0 - w / 2 - 0.45, 4, 4}, {1, 0, 0});
    const double sr = edge_midlevel_offset(img, {x0 + w / 2 + 0.45, 4, 4}, {-1, 0, 0});
    REQUIRE(std::isfinite(sl));
    REQUIRE(std::isfinite(sr));
    CHECK(std::fabs(x0 - w / 2 - 0.45 + sl - (x0 - w / 2)) < 0.32);
    CHECK(std::fabs(x0 + w / 2 + 0.45 - sr - (x0 + w / 2)) < 0.32);
  }
  SUBCASE("contrast below min_contrast: kept") {
    const Volume<float> img = planar({20, 6, 6}, {1, 1, 1}, n, 10, [&](double d) { return 40 + 12 * Phi(d / 0.7); });
    CHECK(std::isnan(edge_midlevel_offset(img, {10, 3, 3}, n)));
    EdgeLevelParams low;
    low.min_contrast = 5;
    CHECK(std::isfinite(edge_midlevel_offset(img, {10, 3, 3}, n, low)));
  }
  SUBCASE("air -> scalp (4 mm) -> bone: the air / soft point goes to -480 HU, not towards the bone") {
    const double x1 = 12, x2 = 16, sigma = 0.6;
    const Volume<float> img = planar({32, 6, 6}, {1, 1, 1}, n, 0, [&](double d) {
      return -1000 + 1040 * Phi((d - x1) / sigma) + 1610 * Phi((d - x2) / sigma);
    });
    const double s = edge_midlevel_offset(img, {x1 - 0.4, 3, 3}, n);
    REQUIRE(std::isfinite(s));
    CHECK(std::fabs(x1 - 0.4 + s - x1) < 0.1);
    const double s2 = edge_midlevel_offset(img, {x2 - 0.4, 3, 3}, n);
    REQUIRE(std::isfinite(s2));
    CHECK(std::fabs(x2 - 0.4 + s2 - x2) < 0.1);
  }
  SUBCASE("a shift beyond max_shift voxels: kept") {
    const Volume<float> img = planar({30, 6, 6}, {1, 1, 1}, n, 15, [&](double d) { return 1000 * Phi(d / 0.7); });
    CHECK(std::isfinite(edge_midlevel_offset(img, {14.2, 3, 3}, n)));
    CHECK(std::isnan(edge_midlevel_offset(img, {16.6, 3, 3}, n)));  // the ramp's steepest point 1.6 voxels away
  }
}

TEST_CASE("edge mid-level: 1 and 2 threads give the same positions") {
  const Vec3 n = normalized(Vec3{1, 1, 0.5});
  const Volume<float> img = planar({32, 32, 32}, {1, 1, 1}, n, 25, [&](double d) { return 1000 * Phi(d / 0.8); });
  const CannyResult r = canny_3d(img, {1.0, 8, 20});
  REQUIRE(r.position.size() > 100);
  const int saved = omp_get_max_threads();
  CannyResult a = r, b = r;
  omp_set_num_threads(1);
  relocate_edges_to_midlevel(a, img);
  omp_set_num_threads(2);
  relocate_edges_to_midlevel(b, img);
  omp_set_num_threads(saved);
  CHECK(a.position.x == b.position.x);
  CHECK(a.position.y == b.position.y);
  CHECK(a.position.z == b.position.z);
}

TEST_CASE("edge mid-level: a clean partial-volume step (no blur) is placed at its voxel fraction") {
  // Voxel centres at x = 0, 1, ..., 19 (1 mm); the solid fills x > 9.5 + f: the voxel at x = 10
  // holds the fraction 0.5 - f of it. The linear interpolation of 0 | (0.5 - f) c | c crosses
  // c / 2 off the surface; the step of the same area is on it.
  for (double f : {-0.3, -0.1, 0.0, 0.2, 0.35}) {
    const double surface = 9.5 + 0.5 + f;  // x of the interface
    const Volume<float> img = planar({20, 6, 6}, {1, 1, 1}, {1, 0, 0}, 0, [&](double x) {
      const double lo = x - 0.5, hi = x + 0.5;  // the voxel's extent along x
      return 1000 * std::clamp((hi - std::max(lo, surface)) / 1.0, 0.0, 1.0);
    });
    const double s = edge_midlevel_offset(img, {10, 3, 3}, {1, 0, 0});
    REQUIRE(std::isfinite(s));
    CAPTURE(f);
    CHECK(10 + s == doctest::Approx(surface).epsilon(1e-9));
  }
}

TEST_CASE("edge mid-level: the column rule puts points of a clean partial-volume plane on it, at any orientation") {
  // Voxel value = 1000 x the fraction of the voxel's cube on the bright side of the plane
  // n.x = c (index space = world here: unit spacing, identity direction). The fraction of a
  // cube under a tilted plane, by a 96 x 96 midpoint rule over the cube's face across n's
  // dominant axis of the length of the bright part of the cube's line through each point.
  for (const Vec3 n0 : {Vec3{0.3, -0.5, 0.81}, Vec3{1, 1, 1}, Vec3{0.05, 0.9, -0.2}, Vec3{-0.6, 0.1, 0.55}}) {
    const Vec3 n = normalized(n0);
    const double c = dot(n, Vec3{12.3, 11.8, 12.1});
    int a = 0;
    for (int k = 1; k < 3; ++k)
      if (std::fabs(n[k]) > std::fabs(n[a])) a = k;
    const int b0 = (a + 1) % 3, b1 = (a + 2) % 3;
    Grid g;
    g.dims = {24, 24, 24};
    Volume<float> img(g);
    const int M = 96;
    for (std::int64_t k = 0; k < 24; ++k)
      for (std::int64_t j = 0; j < 24; ++j)
        for (std::int64_t i = 0; i < 24; ++i) {
          const Vec3 x{double(i), double(j), double(k)};
          const double d = dot(n, x) - c;
          double frac = d > 1.8 ? 1.0 : 0.0;
          if (std::fabs(d) <= 1.8) {
            frac = 0;
            for (int u = 0; u < M; ++u)
              for (int v = 0; v < M; ++v) {
                Vec3 y = x;
                y[b0] += (u + 0.5) / M - 0.5, y[b1] += (v + 0.5) / M - 0.5;
                // bright where n.y > c: along axis a the bright part of [x_a - 1/2, x_a + 1/2]
                const double cross = (c - (dot(n, y) - n[a] * y[a])) / n[a];  // y_a on the plane
                const double lo = x[a] - 0.5, hi = x[a] + 0.5;
                const double len = n[a] > 0 ? hi - std::clamp(cross, lo, hi) : std::clamp(cross, lo, hi) - lo;
                frac += len / (double(M) * M);
              }
          }
          img.data[g.index(i, j, k)] = float(1000 * frac);
        }
    const CannyResult detected = canny_3d(img, {0.8, 100, 300});
    REQUIRE(detected.position.size() > 200);
    EdgeLevelParams area_only;
    area_only.column = false;
    CannyResult by_column = detected, by_area = detected;
    const EdgeLevelStats st = relocate_edges_to_midlevel(by_column, img);
    CHECK(relocate_edges_to_midlevel(by_area, img, area_only).by_column == 0);
    double worst_column = 0, worst_area = 0;
    std::size_t inner = 0;
    for (std::size_t e = 0; e < detected.position.size(); ++e) {
      const Vec3 idx = detected.position[e];
      if (idx.x < 5 || idx.y < 5 || idx.z < 5 || idx.x > 18 || idx.y > 18 || idx.z > 18) continue;  // the border cuts columns
      ++inner;
      worst_column = std::max(worst_column, std::fabs(dot(n, by_column.position[e]) - c));
      worst_area = std::max(worst_area, std::fabs(dot(n, by_area.position[e]) - c));
    }
    REQUIRE(inner > 100);
    CHECK(st.by_column >= inner);  // every inner point, and some near the border
    MESSAGE("normal " << n.x << " " << n.y << " " << n.z << ": worst distance to the plane, column rule " << worst_column
                      << " voxel, area rule " << worst_area << " (" << inner << " points)");
    CHECK(worst_column < 1e-5);  // exact up to the image's float values
    if (std::fabs(n[a]) < 0.99) CHECK(worst_area > 5 * worst_column);  // interpolation along an oblique line is not exact
  }
}
