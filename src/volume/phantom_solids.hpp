// Test solids of the thesis (§6.1): box (rectangular solid), cylinder, cone, hemisphere
// (semi-sphere), square pyramid and sphere, each with an EXACT signed distance function, and a
// partial-volume rasteriser onto any Grid, with optional blur and seeded Gaussian noise.
//
// Solid frame. Every solid lives in its own local frame: q = frame^T (p - center), p in world
// mm, `frame` an orthonormal matrix whose columns are the solid's local x, y, z axes in world.
// `center` is the centre of the solid's local bounding box and `size` its full extents (mm):
//
//   kind        size = (sx, sy, sz)          local shape (q in mm)
//   box         (Lx, Ly, Lz)                 |q_a| <= L_a / 2
//   cylinder    (2r, 2r, H)                  qx^2 + qy^2 <= r^2, |qz| <= H/2            (axis z)
//   cone        (2r, 2r, H)                  base disk radius r at qz = -H/2, apex (0,0,+H/2)
//   hemisphere  (2R, 2R, R)                  |q - b| <= R and qz >= -R/2, b = (0,0,-R/2):
//                                            flat base at qz = -R/2, dome up to qz = +R/2
//   pyramid     (a, a, H)                    square base side a at qz = -H/2, apex (0,0,+H/2)
//   sphere      (2R, 2R, 2R)                 |q| <= R
//
// Signed distance (mm, negative inside, zero on the surface) is the exact Euclidean distance to
// the surface, not a bound; how each is computed is documented in phantom_solids.cpp. All six
// solids are convex, so outside the solid d is C^1 with |grad d| = 1; inside, |grad d| = 1 off
// the medial axis.
//
// Rasterisation (partial volume). Voxel (i,j,k) covers [i-1/2, i+1/2] x ... in index space
// (voxel-centre convention of volume/volume.hpp); it is split into n x n x n sub-cells whose
// centres are (i + (s + 1/2)/n - 1/2, ...), s = 0..n-1, mapped to world by Grid::index_to_world
// (so anisotropic spacing and the direction matrix are honoured). The value of a voxel is the
// mean over its sub-cells of the estimated fraction of that sub-cell inside the solid:
//     c = clamp(1/2 - d / w, 0, 1),   w = sum_a |g_a| h_a,
// d the exact signed distance at the sub-cell centre, g = grad d (unit), h_a the sub-cell edge
// lengths in mm. This is the exact fraction of a sub-cell cut by a plane parallel to one of
// its faces (box faces, caps, bases), a close estimate for any other locally flat surface, and
// it tends to plain point sampling (c in {0,1}) as n grows. Voxels whose centre is farther
// from the surface than half the voxel diagonal are exactly 0 or 1 and are not subdivided.
#pragma once
#include <cstdint>
#include <string>
#include <string_view>

#include "core/vec3.hpp"
#include "volume/volume.hpp"

namespace vseg {

enum class SolidKind : std::uint8_t { box, cylinder, cone, hemisphere, pyramid, sphere };

const char* solid_name(SolidKind k);  // "box", "cylinder", ...
// Parses a solid name; returns false when the name is none of the six.
bool parse_solid_name(std::string_view name, SolidKind& kind);

struct Solid {
  SolidKind kind = SolidKind::sphere;
  Vec3 center{0, 0, 0};           // world mm, centre of the local bounding box
  Mat3 frame = Mat3::identity();  // orthonormal; columns = local axes in world
  Vec3 size{1, 1, 1};             // full local bounding-box extents, mm (see table above)
};

// Throws Error when size is not positive/finite, the round solids have sx != sy
// (sphere: all three equal; hemisphere: sz = sx / 2), or frame is not orthonormal.
void validate_solid(const Solid& s);

// Default placement on a grid: centred at the grid's centre (index (n-1)/2 per axis), local
// axes = the grid's direction columns, sizes relative to the physical extents E_a = n_a s_a
// (a solid fits in ~70% of the box):
//   box         (0.70 Ex, 0.60 Ey, 0.50 Ez)
//   cylinder    r = 0.30 min(Ex, Ey),  H = 0.70 Ez
//   cone        r = 0.35 min(Ex, Ey),  H = 0.70 Ez
//   hemisphere  R = min(0.35 min(Ex, Ey), 0.70 Ez)
//   pyramid     a = 0.70 min(Ex, Ey),  H = 0.70 Ez
//   sphere      R = 0.35 min(Ex, Ey, Ez)
Solid default_solid(SolidKind kind, const Grid& grid);

// Exact signed distance (mm) from world point p to the solid's surface; < 0 inside.
double signed_distance(const Solid& s, Vec3 p);
// Same, with p already in the solid's local frame (q = frame^T (p - center)).
double signed_distance_local(const Solid& s, Vec3 q);
// Analytic volume (mm^3): box Lx Ly Lz, cylinder pi r^2 H, cone pi r^2 H / 3,
// hemisphere 2/3 pi R^3, pyramid a^2 H / 3, sphere 4/3 pi R^3.
double solid_volume(const Solid& s);

struct RasterOptions {
  int supersample = 4;         // n: n^3 sub-cells per voxel (>= 1)
  double blur_sigma_mm = 0;    // > 0: Gaussian blur (volume/gaussian.hpp), same sigma on all axes
  double noise_sigma = 0;      // > 0: additive Gaussian noise of this standard deviation
  std::uint64_t seed = 1;      // noise seed
  float inside = 1.0f;         // intensity of the solid
  float outside = 0.0f;        // intensity of the background
};

// Partial-volume fraction in [0,1] of every voxel of `grid` inside the solid (no blur, no
// noise). Deterministic; OpenMP over slices. Shape: grid.dims, x fastest.
Volume<float> rasterize_solid_fraction(const Solid& s, const Grid& grid, int supersample = 4);

// outside + (inside - outside) * fraction, then blur, then noise (in that order).
Volume<float> rasterize_solid(const Solid& s, const Grid& grid, const RasterOptions& opt = {});

// ---- shared by the phantoms: deterministic noise and blur ----------------------------------

// Standard normal deviate number `counter` of stream `seed`: splitmix64 hashing of
// (seed, counter) -> two 53-bit uniforms -> Box-Muller (cosine branch). A pure function of its
// arguments, so results do not depend on thread count or platform RNG implementations (only
// on std::log / std::cos being the same, as they are for one C library).
double gaussian_deviate(std::uint64_t seed, std::uint64_t counter);

// v[n] += sigma * gaussian_deviate(seed, n) for every voxel n (OpenMP, thread-independent).
void add_gaussian_noise(Volume<float>& v, double sigma, std::uint64_t seed);

// Gaussian blur with standard deviation sigma_mm on every axis (no-op when sigma_mm <= 0).
void blur_volume(Volume<float>& v, double sigma_mm);

// Mask of voxels whose value is >= threshold (1) or not (0), same geometry.
Volume<std::uint8_t> threshold_mask(const Volume<float>& v, float threshold);

}  // namespace vseg
