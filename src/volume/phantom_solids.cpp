// Exact signed distances of the thesis test solids and their partial-volume rasteriser.
//
// Legend: q point in the solid's local frame (mm); rho = sqrt(qx^2 + qy^2) (distance to the
// local z axis); h = H/2 half height; d signed distance (< 0 inside).
//
// Solids of revolution (cylinder, cone, hemisphere). For a point at (rho, phi, z) and a
// solid point at (rho', phi', z'), |p - p'|^2 = rho^2 + rho'^2 - 2 rho rho' cos(phi - phi')
// + (z - z')^2 is smallest at phi' = phi, so the nearest surface point lies in the meridian
// half-plane of p and d is the exact 2-D distance in (rho, z) to the meridian boundary curve.
// The convex polyhedra (box, pyramid): inside, d = max over faces of the signed plane distance
// (for a convex polyhedron the nearest boundary point of an interior point is the foot on the
// nearest face plane); outside, d = distance to the nearest face polygon.
#include "volume/phantom_solids.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstring>

#include "core/error.hpp"
#include "volume/gaussian.hpp"

namespace vseg {

const char* solid_name(SolidKind k) {
  switch (k) {
    case SolidKind::box: return "box";
    case SolidKind::cylinder: return "cylinder";
    case SolidKind::cone: return "cone";
    case SolidKind::hemisphere: return "hemisphere";
    case SolidKind::pyramid: return "pyramid";
    case SolidKind::sphere: return "sphere";
  }
  return "?";
}

bool parse_solid_name(std::string_view name, SolidKind& kind) {
  for (SolidKind k : {SolidKind::box, SolidKind::cylinder, SolidKind::cone, SolidKind::hemisphere,
                      SolidKind::pyramid, SolidKind::sphere})
    if (name == solid_name(k)) {
      kind = k;
      return true;
    }
  return false;
}

void validate_solid(const Solid& s) {
  const std::string what = std::string("solid ") + solid_name(s.kind);
  for (int a = 0; a < 3; ++a)
    if (!(s.size[a] > 0) || !std::isfinite(s.size[a])) throw Error(what + ": size must be positive and finite");
  const Mat3 ftf = transpose(s.frame) * s.frame;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c)
      if (!(std::fabs(ftf(r, c) - (r == c ? 1.0 : 0.0)) <= 1e-6)) throw Error(what + ": frame is not orthonormal");
  auto rel_eq = [](double x, double y) { return std::fabs(x - y) <= 1e-9 * std::max(x, y); };
  switch (s.kind) {
    case SolidKind::cylinder:
    case SolidKind::cone:
    case SolidKind::pyramid:
      if (!rel_eq(s.size.x, s.size.y)) throw Error(what + ": size x and y must be equal");
      break;
    case SolidKind::hemisphere:
      if (!rel_eq(s.size.x, s.size.y) || !rel_eq(s.size.z, s.size.x / 2))
        throw Error(what + ": size must be (2R, 2R, R)");
      break;
    case SolidKind::sphere:
      if (!rel_eq(s.size.x, s.size.y) || !rel_eq(s.size.x, s.size.z)) throw Error(what + ": size must be (2R, 2R, 2R)");
      break;
    case SolidKind::box: break;
  }
}

Solid default_solid(SolidKind kind, const Grid& grid) {
  validate_grid(grid, "phantom grid");
  Solid s;
  s.kind = kind;
  s.center = grid.index_to_world({0.5 * double(grid.nx() - 1), 0.5 * double(grid.ny() - 1), 0.5 * double(grid.nz() - 1)});
  s.frame = grid.direction;
  const double ex = double(grid.nx()) * grid.spacing.x, ey = double(grid.ny()) * grid.spacing.y,
               ez = double(grid.nz()) * grid.spacing.z;
  const double exy = std::min(ex, ey);
  switch (kind) {
    case SolidKind::box: s.size = {0.70 * ex, 0.60 * ey, 0.50 * ez}; break;
    case SolidKind::cylinder: s.size = {0.60 * exy, 0.60 * exy, 0.70 * ez}; break;
    case SolidKind::cone: s.size = {0.70 * exy, 0.70 * exy, 0.70 * ez}; break;
    case SolidKind::hemisphere: {
      double r = std::min(0.35 * exy, 0.70 * ez);
      s.size = {2 * r, 2 * r, r};
      break;
    }
    case SolidKind::pyramid: s.size = {0.70 * exy, 0.70 * exy, 0.70 * ez}; break;
    case SolidKind::sphere: {
      double r = 0.35 * std::min(exy, ez);
      s.size = {2 * r, 2 * r, 2 * r};
      break;
    }
  }
  return s;
}

double solid_volume(const Solid& s) {
  const double pi = 3.14159265358979323846;
  const double r = s.size.x / 2;
  switch (s.kind) {
    case SolidKind::box: return s.size.x * s.size.y * s.size.z;
    case SolidKind::cylinder: return pi * r * r * s.size.z;
    case SolidKind::cone: return pi * r * r * s.size.z / 3;
    case SolidKind::hemisphere: return 2.0 / 3.0 * pi * r * r * r;
    case SolidKind::pyramid: return s.size.x * s.size.x * s.size.z / 3;
    case SolidKind::sphere: return 4.0 / 3.0 * pi * r * r * r;
  }
  return 0;
}

namespace {

// Squared distance from (px, py) to the segment (ax, ay)-(bx, by) in 2-D.
double seg_dist2(double px, double py, double ax, double ay, double bx, double by) {
  double ux = bx - ax, uy = by - ay, wx = px - ax, wy = py - ay;
  double l2 = ux * ux + uy * uy;
  double t = l2 > 0 ? std::clamp((wx * ux + wy * uy) / l2, 0.0, 1.0) : 0.0;
  double dx = wx - t * ux, dy = wy - t * uy;
  return dx * dx + dy * dy;
}

// Squared distance from p to triangle (a, b, c): closest point by Voronoi regions of the
// vertices, edges and face (Ericson, Real-Time Collision Detection, §5.1.5).
double tri_dist2(Vec3 p, Vec3 a, Vec3 b, Vec3 c) {
  Vec3 ab = b - a, ac = c - a, ap = p - a;
  double d1 = dot(ab, ap), d2 = dot(ac, ap);
  if (d1 <= 0 && d2 <= 0) return norm2(ap);
  Vec3 bp = p - b;
  double d3 = dot(ab, bp), d4 = dot(ac, bp);
  if (d3 >= 0 && d4 <= d3) return norm2(bp);
  double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return norm2(ap - (d1 / (d1 - d3)) * ab);
  Vec3 cp = p - c;
  double d5 = dot(ab, cp), d6 = dot(ac, cp);
  if (d6 >= 0 && d5 <= d6) return norm2(cp);
  double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return norm2(ap - (d2 / (d2 - d6)) * ac);
  double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) return norm2(bp - ((d4 - d3) / ((d4 - d3) + (d5 - d6))) * (c - b));
  double den = 1.0 / (va + vb + vc);
  double v = vb * den, w = vc * den;
  return norm2(ap - v * ab - w * ac);
}

// Box: e_a = |q_a| - L_a/2; d = |max(e, 0)| + min(max_a e_a, 0). Outside, max(e,0) is the
// offset to the nearest point of the box (clamping is the projection onto a box); inside, the
// nearest face is the one with the largest (least negative) e_a.
double sd_box(Vec3 q, Vec3 size) {
  double ex = std::fabs(q.x) - size.x / 2, ey = std::fabs(q.y) - size.y / 2, ez = std::fabs(q.z) - size.z / 2;
  double ox = std::max(ex, 0.0), oy = std::max(ey, 0.0), oz = std::max(ez, 0.0);
  return std::sqrt(ox * ox + oy * oy + oz * oz) + std::min(std::max(ex, std::max(ey, ez)), 0.0);
}

// Cylinder: the meridian section is the rectangle [0, r] x [-h, h]; the same clamping formula
// in 2-D with e = (rho - r, |z| - h).
double sd_cylinder(Vec3 q, Vec3 size) {
  double rho = std::hypot(q.x, q.y);
  double e1 = rho - size.x / 2, e2 = std::fabs(q.z) - size.z / 2;
  double o1 = std::max(e1, 0.0), o2 = std::max(e2, 0.0);
  return std::sqrt(o1 * o1 + o2 * o2) + std::min(std::max(e1, e2), 0.0);
}

// Cone: the meridian boundary is the base segment (0,-h)-(r,-h) and the slant segment
// (r,-h)-(0,h); d = +-sqrt(min of the two squared segment distances), which covers the rim
// edge and the apex as segment end points. Inside iff z >= -h and rho * H <= r (h - z).
double sd_cone(Vec3 q, Vec3 size) {
  const double r = size.x / 2, H = size.z, h = H / 2;
  const double rho = std::hypot(q.x, q.y), z = q.z;
  double d2 = std::min(seg_dist2(rho, z, 0, -h, r, -h), seg_dist2(rho, z, r, -h, 0, h));
  bool inside = z >= -h && rho * H <= r * (h - z);
  double d = std::sqrt(d2);
  return inside ? -d : d;
}

// Hemisphere: ball of radius R centred at b = (0,0,-R/2) cut by the plane z >= -R/2.
// With z' = z + R/2 and L = |(rho, z')|:
//   z' >= 0, L <= R : inside,  d = -min(R - L, z')    (dome or base, whichever is nearer)
//   z' >= 0, L >  R : outside, d = L - R              (radial projection lies on the dome)
//   z' <  0, rho <= R : outside, d = -z'              (foot on the base disk)
//   z' <  0, rho >  R : outside, d = |(rho - R, z')|  (nearest point is the rim circle)
double sd_hemisphere(Vec3 q, Vec3 size) {
  const double R = size.x / 2;
  const double rho = std::hypot(q.x, q.y), zp = q.z + R / 2;
  if (zp >= 0) {
    double L = std::hypot(rho, zp);
    if (L <= R) return -std::min(R - L, zp);
    return L - R;
  }
  if (rho <= R) return -zp;
  return std::hypot(rho - R, zp);
}

// Square pyramid, base side a at z = -h, apex (0,0,h). Symmetric under x -> -x, y -> -y and
// x <-> y, so q is folded into the wedge x >= y >= 0, where the nearest point of the (convex,
// equally symmetric) solid also lies. Face planes: base z = -h and the slant face through
// (a/2, +-a/2, -h) and the apex, with outward normal n ~ (H, 0, a/2):
//   f_side(q) = (H x + (a/2)(z - h)) / sqrt(H^2 + a^2/4).
// Inside: d = max(f_side, -(z + h)) (the +y face has f <= f_side in the wedge).
// Outside: d = min(distance to the +x face triangle, distance to the base square).
double sd_pyramid(Vec3 q, Vec3 size) {
  const double a = size.x, H = size.z, h = H / 2, ha = a / 2;
  double x = std::fabs(q.x), y = std::fabs(q.y);
  if (y > x) std::swap(x, y);
  const double z = q.z;
  const double f_side = (H * x + ha * (z - h)) / std::sqrt(H * H + ha * ha);
  const double f_base = -(z + h);
  const double f = std::max(f_side, f_base);
  if (f <= 0) return f;
  Vec3 p{x, y, z};
  double d2_side = tri_dist2(p, Vec3{ha, -ha, -h}, Vec3{ha, ha, -h}, Vec3{0, 0, h});
  double ox = std::max(x - ha, 0.0), oy = std::max(y - ha, 0.0), oz = z + h;
  double d2_base = ox * ox + oy * oy + oz * oz;
  return std::sqrt(std::min(d2_side, d2_base));
}

double sd_sphere(Vec3 q, Vec3 size) { return norm(q) - size.x / 2; }

}  // namespace

double signed_distance_local(const Solid& s, Vec3 q) {
  switch (s.kind) {
    case SolidKind::box: return sd_box(q, s.size);
    case SolidKind::cylinder: return sd_cylinder(q, s.size);
    case SolidKind::cone: return sd_cone(q, s.size);
    case SolidKind::hemisphere: return sd_hemisphere(q, s.size);
    case SolidKind::pyramid: return sd_pyramid(q, s.size);
    case SolidKind::sphere: return sd_sphere(q, s.size);
  }
  return 0;
}

double signed_distance(const Solid& s, Vec3 p) {
  return signed_distance_local(s, transpose(s.frame) * (p - s.center));
}

// ---- rasteriser ------------------------------------------------------------------------------

Volume<float> rasterize_solid_fraction(const Solid& s, const Grid& grid, int supersample) {
  validate_grid(grid, "phantom grid");
  validate_solid(s);
  if (supersample < 1 || supersample > 64) throw Error("phantom: supersample must be in 1..64");
  const int n = supersample;
  Volume<float> out(grid, 0.0f);
  // Index -> local solid frame in one affine map: q = M (i, j, k) + q0.
  const Mat3 ft = transpose(s.frame);
  const Mat3 m = ft * grid.index_to_world_matrix();
  const Vec3 q0 = ft * (grid.origin - s.center);
  const Vec3 cols[3] = {m.col(0), m.col(1), m.col(2)};  // local-frame step per unit index
  const double hv[3] = {grid.spacing.x, grid.spacing.y, grid.spacing.z};
  const double half_diag = 0.5 * norm(grid.spacing);
  const double hs[3] = {hv[0] / n, hv[1] / n, hv[2] / n};  // sub-cell edges (mm)
  const double sub_skip = 0.5 * (hs[0] + hs[1] + hs[2]);    // >= half sub-cell diagonal
  const double fd = 1e-4 * std::min(hs[0], std::min(hs[1], hs[2]));  // finite-difference step
  const double inv_n3 = 1.0 / (double(n) * n * n);
  const std::int64_t nx = grid.nx(), ny = grid.ny(), nz = grid.nz();

#pragma omp parallel for schedule(dynamic, 1)
  for (std::int64_t k = 0; k < nz; ++k) {
    for (std::int64_t j = 0; j < ny; ++j) {
      for (std::int64_t i = 0; i < nx; ++i) {
        const Vec3 qc = q0 + m * Vec3{double(i), double(j), double(k)};
        const double dc = signed_distance_local(s, qc);
        float value;
        if (dc >= half_diag) {
          value = 0.0f;
        } else if (dc <= -half_diag) {
          value = 1.0f;
        } else {
          double acc = 0;
          for (int sk = 0; sk < n; ++sk)
            for (int sj = 0; sj < n; ++sj)
              for (int si = 0; si < n; ++si) {
                const double u = (si + 0.5) / n - 0.5, v = (sj + 0.5) / n - 0.5, w = (sk + 0.5) / n - 0.5;
                const Vec3 q = qc + u * cols[0] + v * cols[1] + w * cols[2];
                const double d = signed_distance_local(s, q);
                if (d >= sub_skip) continue;
                if (d <= -sub_skip) { acc += 1; continue; }
                // c = clamp(1/2 - d / w), w = sum_a |g . e_a| h_a (e_a unit grid axes in the
                // local frame, g the unit gradient by central differences).
                Vec3 g{signed_distance_local(s, q + Vec3{fd, 0, 0}) - signed_distance_local(s, q - Vec3{fd, 0, 0}),
                       signed_distance_local(s, q + Vec3{0, fd, 0}) - signed_distance_local(s, q - Vec3{0, fd, 0}),
                       signed_distance_local(s, q + Vec3{0, 0, fd}) - signed_distance_local(s, q - Vec3{0, 0, fd})};
                double gn = norm(g);
                double width = 0;
                if (gn > 0) {
                  for (int a = 0; a < 3; ++a) width += std::fabs(dot(g, cols[a])) / (gn * hv[a]) * hs[a];
                } else {
                  width = sub_skip;
                }
                acc += std::clamp(0.5 - d / width, 0.0, 1.0);
              }
          value = float(acc * inv_n3);
        }
        out.data[grid.index(i, j, k)] = value;
      }
    }
  }
  return out;
}

Volume<float> rasterize_solid(const Solid& s, const Grid& grid, const RasterOptions& opt) {
  Volume<float> v = rasterize_solid_fraction(s, grid, opt.supersample);
  const float lo = opt.outside, span = opt.inside - opt.outside;
  for (float& x : v.data) x = lo + span * x;
  blur_volume(v, opt.blur_sigma_mm);
  add_gaussian_noise(v, opt.noise_sigma, opt.seed);
  return v;
}

// ---- noise and blur --------------------------------------------------------------------------

namespace {
inline std::uint64_t splitmix64(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}
}  // namespace

double gaussian_deviate(std::uint64_t seed, std::uint64_t counter) {
  const std::uint64_t key = splitmix64(seed ^ 0x5eed5eed5eed5eedull);
  const std::uint64_t a = splitmix64(key ^ (2 * counter)), b = splitmix64(key ^ (2 * counter + 1));
  const double u1 = double((a >> 11) + 1) * 0x1.0p-53;  // (0, 1]
  const double u2 = double(b >> 11) * 0x1.0p-53;        // [0, 1)
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
}

void add_gaussian_noise(Volume<float>& v, double sigma, std::uint64_t seed) {
  if (!(sigma > 0)) return;
  const std::int64_t total = std::int64_t(v.data.size());
#pragma omp parallel for schedule(static)
  for (std::int64_t n = 0; n < total; ++n) v.data[n] = float(v.data[n] + sigma * gaussian_deviate(seed, std::uint64_t(n)));
}

void blur_volume(Volume<float>& v, double sigma_mm) {
  if (!(sigma_mm > 0)) return;
  v = gaussian_filter(v, Vec3{sigma_mm, sigma_mm, sigma_mm});
}

Volume<std::uint8_t> threshold_mask(const Volume<float>& v, float threshold) {
  Volume<std::uint8_t> m(v.grid(), 0);
  for (std::size_t n = 0; n < v.data.size(); ++n) m.data[n] = v.data[n] >= threshold ? 1 : 0;
  return m;
}

}  // namespace vseg
