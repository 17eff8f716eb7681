// Tests of the control space: medial axis of the edge distance, local feature size on the
// edges and the sizing field (eq. 4.5, 5.1) against a brute-force minimum.
#include <doctest/doctest.h>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "core/report.hpp"
#include "volume/edt.hpp"
#include "volume/lfs.hpp"
#include "volume/medial_axis.hpp"
#include "volume/sizing.hpp"

using namespace vseg;

namespace {

// control_space reports its stage times on stderr; keep the test output clean.
const bool quiet_stages = (set_quiet(true), true);

Vec3 centre_mm(const Grid& g, std::size_t n) {
  const std::int64_t nx = g.nx(), ny = g.ny();
  return {double(std::int64_t(n) % nx) * g.spacing.x, double((std::int64_t(n) / nx) % ny) * g.spacing.y,
          double(std::int64_t(n) / (nx * ny)) * g.spacing.z};
}

// Slow twin of eq. 4.5: the minimum over every edge voxel.
std::vector<double> sizing_brute(const Grid& g, const std::vector<std::uint32_t>& ev, const std::vector<float>& lfs,
                                 double K, std::vector<double>* dstar = nullptr) {
  std::vector<double> h(g.num_voxels(), INFINITY);
  if (dstar) dstar->assign(g.num_voxels(), 0);
  for (std::size_t n = 0; n < h.size(); ++n) {
    const Vec3 p = centre_mm(g, n);
    for (std::size_t e = 0; e < ev.size(); ++e) {
      const double d = norm(centre_mm(g, ev[e]) - p);
      const double v = K * d + lfs[e];
      if (v < h[n]) {
        h[n] = v;
        if (dstar) (*dstar)[n] = d;
      }
    }
  }
  return h;
}

// Edge mask of a sphere shell: voxels whose centre is within half a voxel of radius r.
Volume<std::uint8_t> sphere_shell(std::int64_t n, Vec3 c, double r, Vec3 sp) {
  Volume<std::uint8_t> e(n, n, n, 0);
  e.spacing = sp;
  for (std::int64_t k = 0; k < n; ++k)
    for (std::int64_t j = 0; j < n; ++j)
      for (std::int64_t i = 0; i < n; ++i) {
        const Vec3 p{i * sp.x, j * sp.y, k * sp.z};
        e(i, j, k) = std::abs(norm(p - c) - r) <= 0.5 * sp.x;
      }
  return e;
}

}  // namespace

TEST_CASE("medial_axis + lfs: two parallel edge planes give the mid-plane and lfs = half the gap") {
  Volume<std::uint8_t> e(24, 10, 9, 0);
  e.spacing = {0.5, 1.0, 1.25};
  for (std::int64_t k = 0; k < 9; ++k)
    for (std::int64_t j = 0; j < 10; ++j) {
      e(3, j, k) = 1;
      e(15, j, k) = 1;
    }
  std::vector<std::uint32_t> nearest;
  Volume<float> d = edt(e, &nearest);
  Volume<std::uint8_t> ma = medial_axis(d, nearest);
  std::size_t between = 0, off = 0;
  for (std::int64_t k = 0; k < 9; ++k)
    for (std::int64_t j = 0; j < 10; ++j)
      for (std::int64_t i = 0; i < 24; ++i) {
        if (!ma(i, j, k)) continue;
        if (i == 9) ++between;
        else ++off;
      }
  CHECK(between == 90);  // the whole mid-plane x = 9 (4.5 mm from both planes)
  CHECK(off == 0);       // nothing else, also not outside the slab (no second sheet there)
  std::vector<std::uint32_t> ev;
  for (std::size_t n = 0; n < e.data.size(); ++n)
    if (e.data[n]) ev.push_back(std::uint32_t(n));
  std::vector<float> lfs = local_feature_size(ma, ev);
  for (float v : lfs) CHECK(v == doctest::Approx(3.0));  // 6 voxels * 0.5 mm
}

TEST_CASE("medial_axis + lfs: a sphere shell has its axis at the centre, lfs = radius within a voxel") {
  const Vec3 c{10.3, 9.8, 10.1};
  const double r = 7.4;
  Volume<std::uint8_t> e = sphere_shell(21, c, r, {1, 1, 1});
  std::vector<std::uint32_t> nearest;
  Volume<float> d = edt(e, &nearest);
  Volume<std::uint8_t> ma = medial_axis(d, nearest);
  std::size_t inside = 0;
  for (std::size_t n = 0; n < ma.data.size(); ++n) {
    if (!ma.data[n]) continue;
    const double rc = norm(centre_mm(e, n) - c);
    if (rc < r) {
      ++inside;
      CHECK(rc <= 1.5);  // inside the shell only near the centre
    }
  }
  CHECK(inside >= 1);
  std::vector<std::uint32_t> ev;
  for (std::size_t n = 0; n < e.data.size(); ++n)
    if (e.data[n]) ev.push_back(std::uint32_t(n));
  std::vector<float> lfs = local_feature_size(ma, ev);
  // Outside the shell the medial axis lies at the volume's far corners/faces, farther than r
  // for most shell points, so lfs is the inner radius within one voxel.
  double mean_err = 0;
  for (std::size_t s = 0; s < ev.size(); ++s) mean_err += std::abs(lfs[s] - r);
  mean_err /= double(ev.size());
  CHECK(mean_err <= 1.0);
}

TEST_CASE("sizing_field_eq45: propagation equals the brute-force minimum within its stated bound, mostly exactly") {
  const unsigned seed = 5;
  CAPTURE(seed);
  Grid g;
  g.dims = {23, 17, 14};
  g.spacing = {0.5, 0.75, 1.25};
  std::mt19937 rng(seed);
  std::uniform_int_distribution<std::uint32_t> pick(0, std::uint32_t(g.num_voxels() - 1));
  std::uniform_real_distribution<float> ul(0.5f, 6.f);
  std::vector<std::uint32_t> ev;
  std::vector<float> lfs;
  for (int e = 0; e < 40; ++e) {
    ev.push_back(pick(rng));
    lfs.push_back(ul(rng));
  }
  for (double K : {0.0, 0.3, 0.8, 2.0}) {
    CAPTURE(K);
    SizingStats st;
    Volume<float> h = sizing_field_eq45(g, ev, lfs, K, &st);
    std::vector<double> dstar;
    std::vector<double> ref = sizing_brute(g, ev, lfs, K, &dstar);
    std::size_t exact = 0, out_of_bound = 0;
    for (std::size_t n = 0; n < ref.size(); ++n) {
      const double tol = 1e-5 * (1 + ref[n]);  // float storage
      exact += std::abs(h.data[n] - ref[n]) <= tol;
      out_of_bound += !(h.data[n] >= ref[n] - tol && h.data[n] <= ref[n] + (st.rho - 1) * K * dstar[n] + tol);
    }
    CAPTURE(st.pushes);
    CAPTURE(st.rho);
    CHECK(out_of_bound == 0);
    CHECK(double(exact) >= 0.99 * double(ref.size()));
    CHECK(st.rho >= 1.128);  // anisotropy makes the 26-path bound worse than on a cubic grid
  }
  SizingStats iso;
  Grid gi;
  gi.dims = {3, 3, 3};
  sizing_field_eq45(gi, {13}, {1.f}, 1.0, &iso);
  CHECK(iso.rho == doctest::Approx(1.128).epsilon(0.002));
}

TEST_CASE("control_space: sizing is K-Lipschitz, equals lfs on edges (K = 1), grows away from edges; normalised to T_avg") {
  const Vec3 c{14.2, 13.9, 14.4};
  Volume<std::uint8_t> e = sphere_shell(29, c, 9.3, {1, 1, 1});
  // A second, inner structure so that lfs varies along the edges.
  for (std::int64_t k = 10; k < 19; ++k)
    for (std::int64_t j = 10; j < 19; ++j) e(16, j, k) = 1;
  for (double K : {1.0, 0.5}) {
    CAPTURE(K);
    SizingParams p;
    p.K = K;
    p.T_avg = 0;  // relative field first
    p.L_min = 0;
    ControlSpace cs = control_space(e, p);
    const Volume<float>& h = cs.h_raw;
    float lmin = INFINITY;
    for (float v : cs.lfs) lmin = std::min(lmin, v);
    std::size_t eq = 0;
    for (std::size_t s = 0; s < cs.edge_voxels.size(); ++s) {
      const float hs = h.data[cs.edge_voxels[s]];
      CHECK(hs <= cs.lfs[s] + 1e-5f);
      eq += std::abs(hs - cs.lfs[s]) <= 1e-5f;
    }
    if (K >= 1) CHECK(eq == cs.edge_voxels.size());  // lfs is 1-Lipschitz, so no edge point undercuts another
    // K-Lipschitz on random pairs, and the band K D + min lfs <= h <= K D + lfs(nearest edge).
    std::mt19937 rng(3);
    std::uniform_int_distribution<std::uint32_t> pick(0, std::uint32_t(h.num_voxels() - 1));
    std::size_t lip_bad = 0;
    for (int t = 0; t < 20000; ++t) {
      const std::uint32_t a = pick(rng), b = pick(rng);
      const double dab = norm(centre_mm(h, a) - centre_mm(h, b));
      lip_bad += std::abs(double(h.data[a]) - double(h.data[b])) > K * dab + 1.0;
    }
    CHECK(lip_bad == 0);
    std::vector<std::uint32_t> nearest;
    Volume<float> D = edt(e, &nearest);
    // Upper end: the nearest edge point is one candidate of the minimum, and control_space
    // seeds the propagation with it, so the bound holds exactly.
    std::size_t band_bad = 0, above_nearest = 0;
    double worst = 0;
    for (std::size_t n = 0; n < h.data.size(); ++n) {
      std::size_t s = std::lower_bound(cs.edge_voxels.begin(), cs.edge_voxels.end(), nearest[n]) - cs.edge_voxels.begin();
      const double upper = K * D.data[n] + cs.lfs[s] + 1e-4, lower = K * D.data[n] + lmin - 1e-4;
      band_bad += !(h.data[n] >= lower && h.data[n] <= upper + (cs.stats.rho - 1) * K * D.data[n]);
      above_nearest += h.data[n] > upper;
      worst = std::max(worst, (h.data[n] - upper) / (K * D.data[n] + 1e-9));
    }
    CAPTURE(above_nearest);
    CAPTURE(worst);
    CHECK(band_bad == 0);
    CHECK(above_nearest == 0);
  }
  SizingParams p;
  p.K = 0.8;
  p.T_avg = 20;
  p.L_min = 0;
  ControlSpace cs = control_space(e, p);
  double mean = 0;
  for (float v : cs.h.data) mean += v;
  mean /= double(cs.h.data.size());
  CHECK(mean == doctest::Approx(20).epsilon(1e-4));
  p.L_min = 12;
  ControlSpace cl = control_space(e, p);
  float mn = INFINITY;
  for (float v : cl.h.data) mn = std::min(mn, v);
  CHECK(mn == doctest::Approx(12));
  CHECK_THROWS_AS(control_space(Volume<std::uint8_t>(4, 4, 4, 0), p), Error);
}

TEST_CASE("control_space: 1 thread and 2 threads give identical output") {
  Volume<std::uint8_t> e = sphere_shell(27, {13.1, 12.7, 13.3}, 8.6, {0.5, 0.5, 0.5});
  SizingParams p;
  omp_set_num_threads(1);
  ControlSpace a = control_space(e, p);
  omp_set_num_threads(2);
  ControlSpace b = control_space(e, p);
  CHECK(a.medial.data == b.medial.data);
  CHECK(a.lfs == b.lfs);
  CHECK(a.h.data == b.h.data);
  // Intermediates released (the pipeline's form): the same field.
  p.keep_intermediates = false;
  ControlSpace c = control_space(e, p);
  CHECK(c.h.data == a.h.data);
  CHECK(c.lfs == a.lfs);
  CHECK(c.edge_distance.data.empty());
  CHECK(c.h_raw.data.empty());
}

TEST_CASE("sizing_field_eq45: slab-parallel queue gives identical output on 1 and 2 threads, within the bound") {
  // nz = 31: 15 slabs of 2-3 slices, so the sources cross many slab borders; nz = 1 and 3:
  // a single slab.
  for (std::int64_t nz : {31, 3, 1}) {
    const unsigned seed = 11;
    CAPTURE(seed);
    CAPTURE(nz);
    Grid g;
    g.dims = {25, 19, nz};
    g.spacing = {0.5, 0.75, 1.25};
    std::mt19937 rng(seed);
    std::uniform_int_distribution<std::uint32_t> pick(0, std::uint32_t(g.num_voxels() - 1));
    std::uniform_real_distribution<float> ul(0.5f, 8.f);
    std::vector<std::uint32_t> ev;
    std::vector<float> lfs;
    for (int e = 0; e < 50; ++e) {
      ev.push_back(pick(rng));
      lfs.push_back(ul(rng));
    }
    const double K = 0.5;
    SizingStats s1, s2;
    omp_set_num_threads(1);
    const Volume<float> a = sizing_field_eq45(g, ev, lfs, K, &s1);
    omp_set_num_threads(2);
    const Volume<float> b = sizing_field_eq45(g, ev, lfs, K, &s2);
    CHECK(a.data == b.data);
    CHECK(s1.pushes == s2.pushes);
    std::vector<double> dstar;
    const std::vector<double> ref = sizing_brute(g, ev, lfs, K, &dstar);
    std::size_t out_of_bound = 0;
    for (std::size_t n = 0; n < ref.size(); ++n) {
      const double tol = 1e-5 * (1 + ref[n]);
      out_of_bound += !(a.data[n] >= ref[n] - tol && a.data[n] <= ref[n] + (s1.rho - 1) * K * dstar[n] + tol);
    }
    CHECK(out_of_bound == 0);
  }
}

TEST_CASE("sizing_field_eq45 seeded by the nearest edge voxel: the brute-force minimum within the bound, 1 and 2 threads identical") {
  // The seeded form queues only voxels next to a source of larger lfs at first (sizing.cpp);
  // random sparse edges with random lfs make most of the field come from a non-nearest source.
  for (std::int64_t nz : {29, 2}) {
    const unsigned seed = 23;
    CAPTURE(seed);
    CAPTURE(nz);
    Grid g;
    g.dims = {27, 21, nz};
    g.spacing = {0.5, 0.5, 1.25};
    std::mt19937 rng(seed);
    std::uniform_int_distribution<std::uint32_t> pick(0, std::uint32_t(g.num_voxels() - 1));
    std::uniform_real_distribution<float> ul(0.5f, 9.f);
    Volume<std::uint8_t> mask(g, 0);
    for (int e = 0; e < 60; ++e) mask.data[pick(rng)] = 1;
    std::vector<std::uint32_t> ev;
    std::vector<float> lfs;
    for (std::size_t n = 0; n < mask.data.size(); ++n)
      if (mask.data[n]) {
        ev.push_back(std::uint32_t(n));
        lfs.push_back(ul(rng));
      }
    std::vector<std::uint32_t> nearest;
    edt(mask, &nearest);
    for (double K : {0.3, 0.8}) {
      CAPTURE(K);
      SizingStats s1, s2;
      omp_set_num_threads(1);
      const Volume<float> a = sizing_field_eq45(g, ev, lfs, K, &s1, &nearest);
      omp_set_num_threads(2);
      const Volume<float> b = sizing_field_eq45(g, ev, lfs, K, &s2, &nearest);
      CHECK(a.data == b.data);
      CHECK(s1.pushes == s2.pushes);
      std::vector<double> dstar;
      const std::vector<double> ref = sizing_brute(g, ev, lfs, K, &dstar);
      std::size_t exact = 0, out_of_bound = 0;
      for (std::size_t n = 0; n < ref.size(); ++n) {
        const double tol = 1e-5 * (1 + ref[n]);
        exact += std::abs(a.data[n] - ref[n]) <= tol;
        out_of_bound += !(a.data[n] >= ref[n] - tol && a.data[n] <= ref[n] + (s1.rho - 1) * K * dstar[n] + tol);
      }
      CHECK(out_of_bound == 0);
      CHECK(double(exact) >= 0.99 * double(ref.size()));
      // The map taken over (released once the voxels are seeded): the same field.
      std::vector<std::uint32_t> taken = nearest;
      SizingStats s3;
      const Volume<float> c = sizing_field_eq45(g, ev, lfs, K, std::move(taken), &s3);
      CHECK(c.data == a.data);
      CHECK(s3.pushes == s1.pushes);
      CHECK(taken.empty());
    }
  }
}

TEST_CASE("sizing: the propagation's radix sort of voxel indices equals std::sort") {
  std::mt19937 rng(41);
  std::vector<std::uint32_t> tmp;
  // Short lists (std::sort inside), long ones with duplicates, every pass count.
  for (std::size_t n : {0, 1, 100, 4095, 4096, 5000, 70000})
    for (int bits : {5, 11, 12, 22, 25, 32}) {
      CAPTURE(n);
      CAPTURE(bits);
      std::uniform_int_distribution<std::uint64_t> pick(0, (std::uint64_t(1) << bits) - 1);
      std::vector<std::uint32_t> v(n);
      for (std::uint32_t& x : v) x = std::uint32_t(pick(rng));
      std::vector<std::uint32_t> ref = v;
      std::sort(ref.begin(), ref.end());
      detail::sort_voxel_indices(v, tmp, bits);
      CHECK(v == ref);
    }
}
