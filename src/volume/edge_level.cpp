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

// What the walk along n found (edge_midlevel_offset's steps up to the stops).
struct Ramp {
  double offset = std::numeric_limits<double>::quiet_NaN();  // mm along n, NaN: kept
  bool area_rule = false;  // the offset came from the area rule (two plateaus)
  double lo = 0, hi = 0;   // the plateaus' values
  Vec3 q{0, 0, 0}, u{0, 0, 0};  // p in index space; the walk direction (dominant component +-1)
  int bottom = 0, top = 0;      // the stops, in samples of kStep along u
};

Ramp analyse_ramp(const Volume<float>& image, Vec3 p, Vec3 n, const EdgeLevelParams& prm) {
  Ramp r;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  // The normal in index coordinates, scaled so that one unit is one voxel along its dominant axis.
  Vec3 d = inverse(image.direction) * n;
  d = {d.x / image.spacing.x, d.y / image.spacing.y, d.z / image.spacing.z};
  const double dmax = std::max({std::fabs(d.x), std::fabs(d.y), std::fabs(d.z)});
  if (!(dmax > 0) || !std::isfinite(dmax)) return r;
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
  if (!(d_at(0) > 0)) return r;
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
  if (!(hi - lo >= prm.min_contrast)) return r;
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
  r.area_rule = !turns_back(top, +1) && !turns_back(bottom, -1);
  if (r.area_rule) {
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
  if (!std::isfinite(best) || std::fabs(best) > prm.max_shift) return r;
  r.offset = best * mm_per_unit;
  r.lo = lo, r.hi = hi, r.q = q, r.u = u, r.bottom = bottom, r.top = top;
  return r;
}

// The column rule (EdgeLevelParams::column): the voxels of the grid line along u's dominant
// axis a through the voxel centre nearest to q, over the walk's range widened by kColumnPad
// voxels each way (the line is up to half a voxel off q on the other two axes, where the
// ramp starts up to one voxel earlier or later). For a plane and a clean partial-volume
// image, voxel k holds the fraction of its cube on the bright side, and the fractions of a
// column that starts and ends outside the ramp sum to the length of its bright part at the
// line (the mean height of a plane over a unit square is its height at the centre): the
// crossing z* = (bright end) -+ sum. Exact for every orientation, where interpolating the
// samples along an oblique line is not. The levels are the column's own end voxels (the
// walk's samples may stop a little inside the ramp's tails, and every voxel of the column
// would count the difference). Used only where both ends are plateaus (each within
// kColumnEnd of the contrast of its inner neighbour) at the walk's levels (within
// kColumnLevel): near a crease or another surface they are not, and the area rule's point
// stands. Returns the point in index space, or NaN.
constexpr int kColumnPad = 2;
constexpr double kColumnEnd = 0.02;
constexpr double kColumnLevel = 0.1;

Vec3 column_point(const Volume<float>& image, const Ramp& r) {
  const Vec3 none{std::numeric_limits<double>::quiet_NaN(), 0, 0};
  int a = 0;
  for (int k = 1; k < 3; ++k)
    if (std::fabs(r.u[k]) > std::fabs(r.u[a])) a = k;
  const int sgn = r.u[a] > 0 ? 1 : -1;  // the bright side is +a when sgn > 0
  const std::int64_t c[3] = {std::llround(r.q.x), std::llround(r.q.y), std::llround(r.q.z)};
  const double lo_a = r.q[a] + sgn * r.bottom * kStep, hi_a = r.q[a] + sgn * r.top * kStep;
  const std::int64_t k0 = std::int64_t(std::floor(std::min(lo_a, hi_a))) - kColumnPad;
  const std::int64_t k1 = std::int64_t(std::ceil(std::max(lo_a, hi_a))) + kColumnPad;
  for (int k = 0; k < 3; ++k)
    if (c[k] < 0 || c[k] >= image.dims[std::size_t(k)]) return none;
  if (k0 < 0 || k1 >= image.dims[std::size_t(a)]) return none;  // the column must not be clipped by the border
  auto value = [&](std::int64_t k) {
    std::int64_t ijk[3] = {c[0], c[1], c[2]};
    ijk[a] = k;
    return double(image(ijk[0], ijk[1], ijk[2]));
  };
  const std::int64_t kd = sgn > 0 ? k0 : k1, kb = sgn > 0 ? k1 : k0;  // dark and bright ends
  const double dark = value(kd), bright = value(kb), contrast = r.hi - r.lo;
  if (std::fabs(dark - r.lo) > kColumnLevel * contrast || std::fabs(bright - r.hi) > kColumnLevel * contrast) return none;
  if (std::fabs(value(kd + sgn) - dark) > kColumnEnd * contrast || std::fabs(value(kb - sgn) - bright) > kColumnEnd * contrast)
    return none;
  double sum = 0;
  for (std::int64_t k = k0; k <= k1; ++k) sum += (value(k) - dark) / (bright - dark);
  Vec3 x{double(c[0]), double(c[1]), double(c[2])};
  x[a] = sgn > 0 ? double(k1) + 0.5 - sum : double(k0) - 0.5 + sum;
  if (!(x[a] > double(k0) && x[a] < double(k1))) return none;
  return x;
}

// The point's new place: the column rule's where it applies, else the walk's.
struct Moved {
  Vec3 x;              // NaN: kept
  bool column = false; // placed by the column rule
};

Moved midlevel_point(const Volume<float>& image, Vec3 p, Vec3 n, const EdgeLevelParams& prm) {
  const Ramp r = analyse_ramp(image, p, n, prm);
  if (!std::isfinite(r.offset)) return {{r.offset, r.offset, r.offset}, false};
  if (prm.column && r.area_rule) {
    const Vec3 x = column_point(image, r);
    // Accepted within max_shift + 1 voxel of p (the column is up to half a voxel off p on
    // each of the other two axes).
    if (std::isfinite(x.x) && norm(x - r.q) <= prm.max_shift + 1.0) return {image.index_to_world(x), true};
  }
  return {p + r.offset * n, false};
}

}  // namespace

double edge_midlevel_offset(const Volume<float>& image, Vec3 p, Vec3 n, const EdgeLevelParams& prm) {
  return analyse_ramp(image, p, n, prm).offset;
}

EdgeLevelStats relocate_edges_to_midlevel(CannyResult& edges, const Volume<float>& image, const EdgeLevelParams& prm) {
  if (edges.edges.dims != image.dims)
    throw Error("relocate_edges_to_midlevel: the edges and the image have different grid sizes");
  const std::size_t ne = edges.position.size();
  std::vector<Moved> moved(ne);
#pragma omp parallel for schedule(static)
  for (std::int64_t e = 0; e < std::int64_t(ne); ++e)
    moved[std::size_t(e)] = midlevel_point(image, edges.position[std::size_t(e)], edges.normal[std::size_t(e)], prm);
  EdgeLevelStats st;
  double sum_abs = 0, sum = 0;
  for (std::size_t e = 0; e < ne; ++e) {
    const Vec3 x = moved[e].x;
    if (!std::isfinite(x.x)) {
      ++st.kept;
      continue;
    }
    ++st.moved;
    st.by_column += moved[e].column;
    const Vec3 shift = x - edges.position[e];
    sum_abs += norm(shift), sum += dot(shift, edges.normal[e]);
    // Kept inside the image box, like the detector's positions.
    edges.position.set(e, image.clamp_to_box(x));
  }
  if (st.moved) st.mean_shift_mm = sum_abs / double(st.moved), st.mean_signed_shift_mm = sum / double(st.moved);
  return st;
}

}  // namespace vseg
