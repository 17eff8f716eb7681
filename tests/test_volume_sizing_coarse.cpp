// Tests of eq. 4.5 from a coarse propagation (sizing_field_eq45_coarse, volume/sizing.hpp):
// against the brute-force minimum over every edge voxel (its slow twin) with the error bound
// stated in the header, against the full-resolution propagation, the exact properties it
// keeps (on the edges, below the nearest edge voxel's candidate), and thread independence.
#include <doctest/doctest.h>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "core/report.hpp"
#include "volume/edt.hpp"
#include "volume/sizing.hpp"

using namespace vseg;

namespace {

const bool quiet_stages = (set_quiet(true), true);

Vec3 centre_mm(const Grid& g, std::size_t n) {
  const std::int64_t nx = g.nx(), ny = g.ny();
  return {double(std::int64_t(n) % nx) * g.spacing.x, double((std::int64_t(n) / nx) % ny) * g.spacing.y,
          double(std::int64_t(n) / (nx * ny)) * g.spacing.z};
}

// Slow twin: the minimum of K |S - P| + lfs(S) over every edge voxel S.
std::vector<double> sizing_brute(const Grid& g, const std::vector<std::uint32_t>& ev, const std::vector<float>& lfs,
                                 double K) {
  std::vector<double> h(g.num_voxels(), INFINITY);
  for (std::size_t n = 0; n < h.size(); ++n) {
    const Vec3 p = centre_mm(g, n);
    for (std::size_t e = 0; e < ev.size(); ++e) h[n] = std::min(h[n], K * norm(centre_mm(g, ev[e]) - p) + lfs[e]);
  }
  return h;
}

// The bound of sizing.hpp: (rho_c - 1)(h - lfs_min) + (1 + rho_c) K c + t, t bounded by
// 1e-3 rho_c (box diagonal + c); float storage on top.
double coarse_bound(const Grid& g, double h, double lfs_min, double K, const SizingStats& st) {
  const double box = norm(Vec3{double(g.nx()) * g.spacing.x, double(g.ny()) * g.spacing.y, double(g.nz()) * g.spacing.z});
  const double c = st.coarse_diagonal;
  return (st.rho - 1) * (h - lfs_min) + (1 + st.rho) * K * c + 1e-3 * st.rho * (box + c) + 1e-5 * (1 + h);
}

struct Scene {
  Grid g;
  Volume<std::uint8_t> mask;
  std::vector<std::uint32_t> ev;
  std::vector<float> lfs;
  float lfs_min = INFINITY;
};

// Random edge voxels with random lfs; a plane of edge voxels too, so that sources change
// along a surface as on a real edge mask.
Scene random_scene(std::array<std::int64_t, 3> dims, Vec3 spacing, int points, unsigned seed) {
  Scene s;
  s.g.dims = {std::size_t(dims[0]), std::size_t(dims[1]), std::size_t(dims[2])};
  s.g.spacing = spacing;
  s.mask = Volume<std::uint8_t>(s.g, 0);
  std::mt19937 rng(seed);
  std::uniform_int_distribution<std::uint32_t> pick(0, std::uint32_t(s.g.num_voxels() - 1));
  for (int e = 0; e < points; ++e) s.mask.data[pick(rng)] = 1;
  const std::int64_t px = dims[0] / 3;
  for (std::int64_t k = 0; k < dims[2]; ++k)
    for (std::int64_t j = 0; j < dims[1]; ++j) s.mask.data[s.g.index(px, j, k)] = 1;
  std::uniform_real_distribution<float> ul(0.5f, 7.f);
  for (std::size_t n = 0; n < s.mask.data.size(); ++n)
    if (s.mask.data[n]) {
      s.ev.push_back(std::uint32_t(n));
      s.lfs.push_back(ul(rng));
      s.lfs_min = std::min(s.lfs_min, s.lfs.back());
    }
  return s;
}

}  // namespace

TEST_CASE("coarse_sizing_grid: factors from the cell size, nodes covering the grid") {
  Grid g;
  g.dims = {400, 441, 160};
  g.spacing = {0.5, 0.5, 1.25};
  CoarseSizingGrid c = coarse_sizing_grid(g, 2.0);
  CHECK(c.factor[0] == 4);
  CHECK(c.factor[1] == 4);
  CHECK(c.factor[2] == 2);  // 2 / 1.25 = 1.6, rounded
  CHECK(c.nodes[0] == 101);  // voxels 0..399: nodes 0, 4, ..., 400 (one beyond the grid)
  CHECK(c.nodes[1] == 111);  // voxels 0..440: nodes 0, 4, ..., 440 (the last voxel is a node)
  CHECK(c.nodes[2] == 81);   // 0, 2, ..., 160
  CHECK(c.diagonal == doctest::Approx(std::sqrt(4.0 + 4.0 + 6.25)));
  const CoarseSizingGrid one = coarse_sizing_grid(g, 0);
  CHECK(one.factor[0] == 1);
  CHECK(one.nodes[2] == 160);
  Grid thin;
  thin.dims = {5, 1, 2};
  const CoarseSizingGrid t = coarse_sizing_grid(thin, 10);
  CHECK(t.factor[0] == 4);  // clamped to n - 1
  CHECK(t.nodes[0] == 2);
  CHECK(t.factor[1] == 1);
  CHECK(t.nodes[1] == 1);
  CHECK(t.nodes[2] == 2);
}

TEST_CASE("sizing_field_eq45_coarse: the brute-force minimum within the stated bound, mostly exact, seeded or not") {
  const unsigned seed = 7;
  CAPTURE(seed);
  // Sizes not multiples of the factors (nodes beyond the grid), anisotropic spacing.
  const Scene s = random_scene({37, 29, 19}, {0.5, 0.75, 1.25}, 45, seed);
  std::vector<std::uint32_t> nearest;
  const Volume<float> D = edt(s.mask, &nearest);
  for (double K : {0.0, 0.3, 0.8, 2.0})
    for (double cell : {1.5, 3.0, 5.0})
      for (bool seeded : {false, true}) {
        CAPTURE(K);
        CAPTURE(cell);
        CAPTURE(seeded);
        SizingStats st;
        const Volume<float> h = sizing_field_eq45_coarse(s.g, s.ev, s.lfs, K, cell, &st, seeded ? &nearest : nullptr);
        const std::vector<double> ref = sizing_brute(s.g, s.ev, s.lfs, K);
        CHECK(st.coarse_diagonal > 0);
        std::size_t exact = 0, below = 0, above = 0;
        double worst = 0, sum = 0;
        for (std::size_t n = 0; n < ref.size(); ++n) {
          const double tol = 1e-5 * (1 + ref[n]);
          exact += std::abs(h.data[n] - ref[n]) <= tol;
          below += h.data[n] < ref[n] - tol;
          above += h.data[n] > ref[n] + coarse_bound(s.g, ref[n], s.lfs_min, K, st);
          worst = std::max(worst, h.data[n] - ref[n]);
          sum += h.data[n] - ref[n];
        }
        const double mean_error = sum / double(ref.size());
        CAPTURE(worst);
        CAPTURE(mean_error);
        CHECK(below == 0);
        CHECK(above == 0);
        // The bound is a worst case: the candidates hold the exact minimiser at most voxels
        // (here 62-100%, the fewest at K = 2 with 5 mm cells: random lfs in [0.5, 7] on
        // random points changes the minimiser every few voxels), and the mean error is a few
        // percent of K c (at most 3% here).
        CHECK(double(exact) >= 0.6 * double(ref.size()));
        CHECK(mean_error <= 0.05 * K * st.coarse_diagonal + 1e-3);
        // The edge voxels: h(S) <= lfs(S); seeded: h <= K D + lfs(nearest edge voxel) exactly.
        for (std::size_t e = 0; e < s.ev.size(); ++e) CHECK(h.data[s.ev[e]] <= s.lfs[e] + 1e-6f);
        if (seeded) {
          std::size_t over = 0;
          for (std::size_t n = 0; n < ref.size(); ++n) {
            const std::size_t f = std::size_t(std::lower_bound(s.ev.begin(), s.ev.end(), nearest[n]) - s.ev.begin());
            over += double(h.data[n]) > K * D.data[n] + s.lfs[f] + 1e-4;
          }
          CHECK(over == 0);
        }
      }
}

TEST_CASE("sizing_field_eq45_coarse: close to the full-resolution propagation; identical on 1 and 2 threads") {
  for (std::int64_t nz : {33, 2, 1}) {
    const unsigned seed = 19;
    CAPTURE(seed);
    CAPTURE(nz);
    const Scene s = random_scene({41, 35, nz}, {0.5, 0.5, 1.25}, 80, seed);
    std::vector<std::uint32_t> nearest;
    edt(s.mask, &nearest);
    const double K = 0.8;
    SizingStats sf, s1, s2;
    const Volume<float> full = sizing_field_eq45(s.g, s.ev, s.lfs, K, &sf, &nearest);
    omp_set_num_threads(1);
    const Volume<float> a = sizing_field_eq45_coarse(s.g, s.ev, s.lfs, K, 2.0, &s1, &nearest);
    omp_set_num_threads(2);
    const Volume<float> b = sizing_field_eq45_coarse(s.g, s.ev, s.lfs, K, 2.0, &s2, &nearest);
    CHECK(a.data == b.data);
    CHECK(s1.pushes == s2.pushes);
    double sum = 0, sum_full = 0;
    std::size_t same = 0;
    for (std::size_t n = 0; n < a.data.size(); ++n) {
      sum += std::abs(double(a.data[n]) - double(full.data[n]));
      sum_full += full.data[n];
      same += std::abs(a.data[n] - full.data[n]) <= 1e-5f * (1 + full.data[n]);
    }
    CAPTURE(sum / sum_full);
    CHECK(sum / sum_full < 0.01);  // mean difference below 1% of the mean field
    CHECK(double(same) >= 0.8 * double(a.data.size()));
  }
}

TEST_CASE("control_space with coarse cells: within the bound of the full-resolution field, same normalisation") {
  // A sphere shell and a plate, as in test_volume_sizing's control_space test.
  Volume<std::uint8_t> e(31, 29, 27, 0);
  e.spacing = {0.8, 0.8, 1.0};
  const Vec3 c{12.0, 11.5, 13.2};
  for (std::int64_t k = 0; k < e.nz(); ++k)
    for (std::int64_t j = 0; j < e.ny(); ++j)
      for (std::int64_t i = 0; i < e.nx(); ++i) {
        const Vec3 p{i * 0.8, j * 0.8, k * 1.0};
        e(i, j, k) = std::abs(norm(p - c) - 8.1) <= 0.45 || (i == 16 && j > 8 && j < 20 && k > 9 && k < 18);
      }
  SizingParams p;
  p.T_avg = 20;
  p.L_min = 0;
  const ControlSpace full = control_space(e, p);
  p.coarse_cell_mm = 2.5;
  const ControlSpace cs = control_space(e, p);
  CHECK(cs.stats.coarse_diagonal > 0);
  CHECK(cs.lfs == full.lfs);
  float lmin = INFINITY;
  for (float v : cs.lfs) lmin = std::min(lmin, v);
  std::size_t above = 0, below = 0;
  double mean = 0;
  for (std::size_t n = 0; n < cs.h_raw.data.size(); ++n) {
    // The full field is itself an upper bound of the exact minimum (its own bound aside):
    // the coarse one stays above the exact minimum, so mostly not below the full one.
    below += cs.h_raw.data[n] < full.h_raw.data[n] - 0.05f;
    above += cs.h_raw.data[n] > full.h_raw.data[n] + coarse_bound(e, full.h_raw.data[n], lmin, p.K, cs.stats);
    mean += cs.h.data[n];
  }
  CHECK(above == 0);
  CHECK(double(below) <= 0.01 * double(cs.h_raw.data.size()));
  CHECK(mean / double(cs.h.data.size()) == doctest::Approx(20).epsilon(1e-4));
}

TEST_CASE("auto coarse cell: L_min where the finest spacing is at most L_min / 2, else full resolution") {
  Grid g;
  g.dims = {40, 40, 20};
  g.spacing = {0.48, 0.48, 0.75};
  CHECK(auto_sizing_cell_mm(g, 1.5) == 1.5);  // clinical CT: cells of 3 x 3 x 2 voxels
  const CoarseSizingGrid cg = coarse_sizing_grid(g, auto_sizing_cell_mm(g, 1.5));
  CHECK(cg.factor[0] == 3);
  CHECK(cg.factor[2] == 2);
  g.spacing = {0.957, 0.957, 1.5};
  CHECK(auto_sizing_cell_mm(g, 1.5) == 0);  // Cranium as scanned: every voxel
  g.spacing = {0.75, 1.2, 2.0};
  CHECK(auto_sizing_cell_mm(g, 1.5) == 1.5);  // the finest axis decides
  CHECK(auto_sizing_cell_mm(g, 1.4) == 0);
  CHECK(auto_sizing_cell_mm(g, 0) == 0);  // no minimal edge length: nothing to match

  // control_space with coarse_cell_mm < 0 is the field of the cell the rule picks.
  Volume<std::uint8_t> e(30, 26, 14, 0);
  for (std::int64_t k = 0; k < e.nz(); ++k)
    for (std::int64_t j = 0; j < e.ny(); ++j)
      for (std::int64_t i = 0; i < e.nx(); ++i) e(i, j, k) = (i == 9 && j > 3 && j < 20) || (k == 6 && i > 14);
  for (const Vec3 sp : {Vec3{0.5, 0.5, 0.7}, Vec3{1, 1, 1}}) {
    CAPTURE(sp.x);
    e.spacing = sp;
    SizingParams p;
    p.coarse_cell_mm = -1;
    const ControlSpace a = control_space(e, p);
    p.coarse_cell_mm = auto_sizing_cell_mm(e.grid(), p.L_min);
    CHECK(p.coarse_cell_mm == (sp.x == 0.5 ? p.L_min : 0.0));
    const ControlSpace b = control_space(e, p);
    CHECK(a.stats.coarse_diagonal == b.stats.coarse_diagonal);
    CHECK(std::vector<float>(a.h.data.begin(), a.h.data.end()) == std::vector<float>(b.h.data.begin(), b.h.data.end()));
  }
}
