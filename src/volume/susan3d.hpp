// 3-D SUSAN corner detector [Smith & Brady 1997, extended to 3-D; thesis 5.1].
//
// Legend: R spherical mask of radius r (mm) around the nucleus p0 (voxel offsets v with
// |v|_mm <= r, p0 included), t brightness threshold, N = |R| (n_max), g geometric threshold.
//   c(v)  = exp( -((I(p0 + v) - I(p0)) / t)^6 )         similarity to the nucleus
//   n(p0) = sum_{v in R} c(v)                          USAN "area" (a volume in 3-D)
//   response(p0) = g - n(p0)  if n(p0) < g, else 0,    g = g_fraction * N
// In 3-D the USAN of a voxel inside a flat face is ~N/2, along a 90-degree box edge ~N/4 and
// at a box corner ~N/8, so g_fraction between 1/8 and 1/4 keeps corners and drops edges.
// USAN shape test (DEVIATION from the plain detector of thesis 5.1, in the spirit of Smith's
// 2-D centroid and contiguity tests): in 3-D a voxel on a box edge, or a thin line of
// partial-volume voxels along it, also has a small USAN; its c-weighted offset covariance is
// elongated, a corner's (about an octant of the mask) is not. Responses whose covariance has
// lambda_min / lambda_max < min_compactness are set to 0.
// Corners are the local maxima of the response within nms_radius_mm (ties broken towards the
// lower voxel index) whose response is at least min_response_fraction of the largest one.
// Each is reported at the least-squares intersection of the tangent planes (gradients) of
// the voxels in its mask (Foerstner's locator; sub-voxel, the meeting point of the faces),
// or at the response-weighted centroid when that system is near-singular, clamped to the
// image box, with its response as strength.
//
// Speed: c is read from a 2048-entry table of exp(-u^6) over |u| < 2 with linear
// interpolation (beyond |u| = 2, c < 1e-27 is taken as 0; table error < 1e-6). A voxel whose
// mask bounding box has max - min <= a* t with exp(-a*^6) = g_fraction has c >= g_fraction
// everywhere in the mask, so n >= g and its response is exactly 0: such voxels (flat regions,
// most of a CT) are skipped after separable min/max filters. The mask offsets are summed in
// order of increasing distance (ties by offset), and the sum stops once n >= g: the terms
// are >= 0 and float addition is monotone, so the full sum would be >= g too and the response
// is exactly 0 (the nearest offsets are the most similar ones, so a voxel of a face or of a
// flat region stops after about 0.6 N or 0.3 N terms). OpenMP over rows; deterministic.
//
// Mask lattice (issue 19; DEVIATION, off by default): with mask_spacing_mm = s > 0 the mask
// holds, on each axis of spacing h_a < s, only the offsets that are the nearest voxel of a
// multiple of s, o = round(k s / h_a) for an integer k (every offset on an axis with h_a >= s);
// N counts those, and n and g are over them: the USAN volume integral sampled on a lattice of
// about s instead of every voxel, so that a mask in mm costs about the same per voxel at any
// resolution (the pipeline: 1 mm; every offset at Cranium's 0.96 x 0.96 x 1.5 mm within its 4 mm
// radius; at 0.48 x 0.48 x 0.75 mm every second one in x and y and z offsets 0, 1, 3, 4, 5;
// the earlier strides floor(s / h_a) kept every z offset there, 2x Cranium's N).
//
// Where (issue 19; DEVIATION from the detector over every voxel): corners lie where edges
// meet, so the pipeline evaluates the response only within a band around its Canny edge
// voxels (`where`, susan_band), and responses elsewhere are 0. The mask holds ~r^3 / (sx sy sz)
// voxels, so at 0.5 mm spacing a full-volume pass costs ~8x per voxel what it does at 1 mm;
// the band holds a few percent of a CT's voxels. Within the band the response is exactly the
// full-volume one (tests: against susan_response_reference; and the corners of box phantoms
// found from the band equal those found over every voxel).
//
// Shape test from the area's own weights (issue 19; exact): a voxel whose area sum ends
// below g has computed all N terms c(v); they are kept (a per-thread buffer) and the shape
// test's moments are summed from them in the same order as the test over the image would,
// so the test costs no second pass of look-ups over the mask (tests: against
// susan_response_reference, bit for bit).
#pragma once
#include <cstdint>
#include <vector>

#include "core/mesh.hpp"
#include "volume/volume.hpp"

namespace vseg {

struct SusanParams {
  double radius_mm = 5.0;              // mask radius r
  double t = 50;                       // brightness threshold, intensity units (~ half the contrast)
  double g_fraction = 0.3;             // g = g_fraction * N
  double nms_radius_mm = 0;            // 0 = the mask radius
  double min_response_fraction = 0.1;  // drop corners weaker than this fraction of the strongest
  double min_compactness = 0.3;        // USAN shape test, lambda_min / lambda_max (0 = off)
  double mask_spacing_mm = 0;          // > 0: mask offsets on a lattice of stride floor(this / spacing_a) (below)
  // false: SusanResult::response comes back empty (the pipeline: 4 bytes a voxel released
  // inside the call); the corners are the same.
  bool with_response = true;
};

struct SusanResult {
  Volume<float> response;              // g - n where n < g, else 0 (input grid)
  std::vector<std::uint32_t> voxel;    // #C voxel index of each corner's response maximum
  Points corners;                      // #C corner positions, world mm (sub-voxel centroid)
  std::vector<float> strength;         // #C response at the maximum
  std::uint32_t mask_size = 0;         // N
};

// Throws Error for radius <= 0, t <= 0, g_fraction outside (0, 1] or mask_spacing_mm outside [0, r]. Borders replicated.
// where (optional, the input's dims): evaluate the response only where where != 0.
SusanResult susan_3d(const Volume<float>& in, const SusanParams& params, const Volume<std::uint8_t>* where = nullptr);

// The voxels within band_mm of a nonzero voxel of `mask`, per axis (a box of half-widths
// floor(band_mm / spacing_a) voxels): 1, else 0. band_mm = 0: the mask itself (0 / 1).
Volume<std::uint8_t> susan_band(const Volume<std::uint8_t>& mask, double band_mm);

// The slow twin of the response: every voxel, every mask offset in the same order, no
// skipping and no early stop; g - n where n < g, else 0; then the USAN shape test (as
// SusanResult::response).
Volume<float> susan_response_reference(const Volume<float>& in, const SusanParams& params);

}  // namespace vseg
