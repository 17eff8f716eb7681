// CT head phantom in Hounsfield units with its ground-truth tissue labels.
//
// Anatomy (adult size at head_scale = 1, world frame LPS, head centre at the world origin,
// which is also the centre of the grid): a deformed ellipsoidal head of semi-axes about
// 74 (left-right) x 94 (anterior-posterior) x 86 (superior-inferior) mm, built from nested
// star-shaped surfaces r = rho_k(w) (w the unit direction from the centre, r the distance),
// each a low-frequency deformation of the one outside it, from outside in:
//   skin 1.5 mm (soft tissue) | subcutaneous fat 3-4 mm | galea / temporalis muscle
//   1.5-9.5 mm (soft tissue) | skull: outer cortical table, diploe, inner cortical table |
//   subarachnoid CSF 1.5-2.5 mm | grey matter 2.5-4.5 mm | white matter,
// with two lateral ventricles (bent ellipsoids, CSF) in the white matter and three air
// sinuses (frontal, left and right maxillary) inside thickened bone, each wrapped in a
// 1.2 mm cortical shell. The skull is 5-9 mm thick over the vault, thickened to ~17 mm
// (frontal) and ~30 mm (maxillary region) around the sinuses, and thins smoothly towards the
// two temporal squamae at w = (+-1, 0, 0), where it is exactly min_skull_thickness_vox voxels
// (of spacing x) thick and all cortical; there every surface is normal to the x axis, so
// the thickness along the grid row through the centre is the true (normal) thickness.
//
// Label legend (uint8) and intensities (HU, before blur and noise):
//   0 air outside the head      -1000
//   1 soft tissue (skin, muscle)   40
//   2 fat                         -90
//   3 cortical bone              1650 outer table, 1500 inner table, 1400 sinus walls
//   4 diploe (cancellous bone)    550 +- 60 (smooth spatial variation)
//   5 CSF (subarachnoid, ventricles) 5
//   6 grey matter                  38
//   7 white matter                 28
//   8 sinus air                  -960
// Documented ranges of the per-label mean (what tests check): air [-1000,-1000], soft
// [30,50], fat [-110,-70], cortical [1200,1800], diploe [400,700], CSF [0,15], grey [30,45],
// white [20,35], sinus [-1000,-900].
//
// Partial volume: each voxel is split into n^3 sub-cells (centres as in volume/volume.hpp's
// voxel-centre convention, see phantom_solids.hpp); the HU value is the mean of the tissue
// HU over the sub-cells and the label is the most frequent sub-cell tissue (ties: the tissue
// at the voxel centre). All tissue interfaces are zero sets of smooth functions f_m; voxels
// whose centre satisfies |f_m| > L |h| / 2 for every m (L = 2.5 bounds |grad f_m|, |h| the
// voxel diagonal) are uniform. In the others each f_m is replaced by its first-order Taylor
// expansion about the voxel centre (gradient by central differences) to classify the
// sub-cells, an O(h^2 curvature) approximation of the true surfaces (ventricles and sinuses,
// small and strongly curved, are evaluated exactly at every sub-cell); `exhaustive = true`
// evaluates every f_m exactly at every sub-cell instead (the slow reference).
// Then an optional Gaussian PSF (volume/gaussian.hpp) and additive Gaussian noise
// (phantom_solids.hpp's counter-based generator: identical for any thread count).
// Cost: the rasterisation dominates; the PSF and the noise add little (figures:
// paper/measurements_from_code_comments.md).
#pragma once
#include <array>
#include <cstdint>

#include "core/vec3.hpp"
#include "volume/volume.hpp"

namespace vseg {

enum class HeadLabel : std::uint8_t {
  air = 0, soft = 1, fat = 2, cortical = 3, diploe = 4, csf = 5, grey = 6, white = 7, sinus = 8
};
inline constexpr int kHeadLabelCount = 9;
const char* head_label_name(HeadLabel l);  // "air", "soft", ...

// Documented range [lo, hi] of the mean HU of each label (see the legend above).
std::array<double, 2> head_label_hu_range(HeadLabel l);

struct HeadPhantomParams {
  // Grid. dims 0 and spacing 0: 176^3 with isotropic spacing chosen so the head's bounding
  // box fills fit_fraction of the field of view (about 1.25 mm at 176^3).
  // dims given, spacing 0: isotropic spacing chosen the same way.
  // spacing given, dims 0: dims chosen so the adult head fits (e.g. 0.5,0.5,1.25 mm).
  // both given: the head is shrunk (head_scale < 1) if it would not fit.
  std::array<std::int64_t, 3> dims{0, 0, 0};
  Vec3 spacing{0, 0, 0};          // mm
  double fit_fraction = 0.9;      // head bounding box / field of view, per axis (0, 1]
  double head_scale = 0;          // 0 = automatic (1 unless the field of view is too small)

  int supersample = 4;            // n: n^3 sub-cells per voxel (1 = centre sampling)
  bool exhaustive = false;        // true: evaluate every sub-cell exactly (slow reference)
  double blur_sigma_mm = 0.6;     // scanner PSF, Gaussian sigma in mm on every axis (0 = none)
  double noise_sigma_hu = 20;     // additive Gaussian noise, HU (0 = none)
  std::uint64_t seed = 1;         // noise seed

  double min_skull_thickness_vox = 1.5;  // skull thickness at the temporal squamae, in voxels
                                         // of spacing x (> 0)

  // Tissue intensities (HU).
  double hu_air = -1000, hu_soft = 40, hu_fat = -90;
  double hu_outer_table = 1650, hu_inner_table = 1500, hu_sinus_wall = 1400;
  double hu_diploe = 550, hu_diploe_variation = 60;
  double hu_csf = 5, hu_grey = 38, hu_white = 28, hu_sinus = -960;
};

struct HeadPhantom {
  Volume<float> hu;               // Hounsfield units, grid = head_phantom_grid(params)
  Volume<std::uint8_t> labels;    // HeadLabel values, same grid
  double head_scale = 1;          // the scale actually used
};

// The grid the phantom is built on (dims, spacing, origin centring the head; identity
// direction). Throws Error for invalid parameters.
Grid head_phantom_grid(const HeadPhantomParams& p);
// The head scale used for that grid (see HeadPhantomParams::head_scale).
double head_phantom_scale(const HeadPhantomParams& p);

HeadPhantom make_head_phantom(const HeadPhantomParams& p);

// Model skull thickness (mm, along the radial direction w from the head centre, outer skull
// surface to inner) for the resolved grid of p; its minimum over w is
// min_skull_thickness_vox * spacing.x, at w = (+-1, 0, 0).
double head_skull_thickness_mm(const HeadPhantomParams& p, Vec3 w);

}  // namespace vseg
