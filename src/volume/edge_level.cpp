// Edge localisation at the mid-level of the intensity ramp (edge_level.hpp).
#include "volume/edge_level.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "core/error.hpp"

namespace vseg {

namespace {

double sample(const Volume<float>& v, double x, double y, double z) { return trilinear_clamped(v, x, y, z); }

constexpr double kStep = 0.25;      // samples per voxel: 4
constexpr double kPlateau = 0.05;   // a walk stops where the slope is below this fraction of the peak's
constexpr double kRegrowth = 0.10;  // or where it has grown again by this fraction of the peak's

}  // namespace

double edge_midlevel_offset(const Volume<float>& image, Vec3 p, Vec3 n, const EdgeLevelParams& prm) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  // The normal in index coordinates, scaled so that one unit is one voxel along its dominant axis.
  Vec3 d = inverse(image.direction) * n;
  d = {d.x / image.spacing.x, d.y / image.spacing.y, d.z / image.spacing.z};
  const double dmax = std::max({std::fabs(d.x), std::fabs(d.y), std::fabs(d.z)});
  if (!(dmax > 0) || !std::isfinite(dmax)) return nan;
  const Vec3 u = d / dmax;
  const double mm_per_unit = 1.0 / dmax;  // |A u| = |n| / dmax
  const int K = std::max(2, int(std::lround(prm.max_walk / kStep)));
  const Vec3 q = image.world_to_index(p);
  std::vector<double> S(std::size_t(2 * K + 1)), D(std::size_t(2 * K + 1), 0.0);
  auto s_at = [&](int k) -> double& { return S[std::size_t(k + K)]; };
  auto d_at = [&](int k) -> double& { return D[std::size_t(k + K)]; };
  for (int k = -K; k <= K; ++k) {
    const Vec3 x = q + (k * kStep) * u;
    s_at(k) = sample(image, x.x, x.y, x.z);
  }
  for (int k = -K + 1; k <= K - 1; ++k) d_at(k) = s_at(k + 1) - s_at(k - 1);
  // The steepest point of the ramp through p: the largest slope within max_shift voxels of p
  // that is joined to p by rising samples (no sign change of the slope between them). A search
  // rather than a climb: the trilinear profile has a constant slope within a grid cell.
  if (!(d_at(0) > 0)) return nan;
  const int reach = std::min(K - 1, int(std::floor(prm.max_shift / kStep)));
  int k0 = 0;
  for (int dir : {+1, -1})
    for (int k = dir; std::abs(k) <= reach && d_at(k) > 0; k += dir)
      if (d_at(k) > d_at(k0)) k0 = k;
  const double d0 = d_at(k0);
  // Walk up and down the ramp (header).
  auto walk = [&](int dir) {
    int j = k0;
    double dmin = d0;
    while (true) {
      const int next = j + dir;
      if (next < -K + 1 || next > K - 1) break;
      const double dn = d_at(next);
      if (dn <= kPlateau * d0 || dn > dmin + kRegrowth * d0) break;
      dmin = std::min(dmin, dn);
      j = next;
    }
    return j + dir;  // the sample beyond the last rising centre difference
  };
  const int top = walk(+1), bottom = walk(-1);
  const double hi = s_at(top), lo = s_at(bottom);
  if (!(hi - lo >= prm.min_contrast)) return nan;
  // Between two plateaus: the step of the same area, lo up to s*, hi beyond, with integral
  // (S - lo) over [bottom, top] equal to (top - s*) (hi - lo) (trapezoids between the samples).
  // For a ramp symmetric about its mid-level this is its mid-level crossing; unlike the
  // crossing it is also exact for a voxel of partial volume between linearly interpolated
  // samples (a clean step 0 | f c | c gives the step at the voxel's fraction f). A ramp that
  // ends in a peak or a valley instead (the profile turns back beyond the stop: a layer thinner
  // than the blur) has a rounded end whose area would push the step away from it; there the
  // mid-level crossing nearest the steepest point is taken.
  const auto turns_back = [&](int stop, int dir) {
    for (int k = stop; std::abs(k) <= K - 1 && std::abs(k - stop) <= 4; k += dir)
      if (d_at(k) < -kPlateau * d0) return true;
    return false;
  };
  double best = nan;
  if (!turns_back(top, +1) && !turns_back(bottom, -1)) {
    double area = 0;
    for (int m = bottom; m < top; ++m) area += 0.5 * (s_at(m) + s_at(m + 1)) - lo;
    best = (top - area / (hi - lo)) * kStep;  // in voxel units along u
  } else {
    const double level = 0.5 * (lo + hi);
    double best_dist = std::numeric_limits<double>::infinity();
    for (int m = bottom; m < top; ++m) {
      const double a = s_at(m), b = s_at(m + 1);
      if (!((a <= level && level < b) || (b <= level && level < a))) continue;
      const double sm = (m + (level - a) / (b - a)) * kStep;
      const double dist = std::fabs(sm - k0 * kStep);
      if (dist < best_dist) best_dist = dist, best = sm;
    }
  }
  if (!std::isfinite(best) || std::fabs(best) > prm.max_shift) return nan;
  return best * mm_per_unit;
}

EdgeLevelStats relocate_edges_to_midlevel(CannyResult& edges, const Volume<float>& image, const EdgeLevelParams& prm) {
  if (edges.edges.dims != image.dims)
    throw Error("relocate_edges_to_midlevel: the edges and the image have different grid sizes");
  const std::size_t ne = edges.position.size();
  std::vector<double> offset(ne);
#pragma omp parallel for schedule(static)
  for (std::int64_t e = 0; e < std::int64_t(ne); ++e)
    offset[std::size_t(e)] = edge_midlevel_offset(image, edges.position[std::size_t(e)], edges.normal[std::size_t(e)], prm);
  EdgeLevelStats st;
  double sum_abs = 0, sum = 0;
  for (std::size_t e = 0; e < ne; ++e) {
    const double s = offset[e];
    if (!std::isfinite(s)) {
      ++st.kept;
      continue;
    }
    ++st.moved;
    sum_abs += std::fabs(s), sum += s;
    // Kept inside the image box, like the detector's positions.
    edges.position.set(e, image.clamp_to_box(edges.position[e] + s * edges.normal[e]));
  }
  if (st.moved) st.mean_shift_mm = sum_abs / double(st.moved), st.mean_signed_shift_mm = sum / double(st.moved);
  return st;
}

}  // namespace vseg
