// Edge localisation at the mid-level of the intensity ramp: where, across a detected edge, the
// image is halfway between the two tissues it separates.
//
// The tissue-selective Canny detector (tissue_edges.hpp) finds an edge where the gradient of a
// window's power-law contrast is largest. That detects faint and thin structures well, but it
// does not place them: a window clips the ramp (the soft window, -200..200 HU, sees a soft
// tissue / bone ramp of 40 -> 1650 HU only at its foot), gamma < 1 moves the steepest point to
// the dark end, and the gradient maxima of a layer thinner than the blur move apart. On the
// head phantom (1.22 mm voxels, 0.6 mm PSF) the bone boundary came out ~1/2 voxel outside
// the true one: 95% of the false-positive bone voxels lay in the first voxel shell outside.
//
// For a step between intensities lo and hi blurred by a symmetric point-spread function, the
// interface is where the profile crosses (lo + hi) / 2; this is also where a voxel is half one
// tissue and half the other (the partial-volume fraction 1/2). For each edge point p with
// unit normal n (towards brighter), the profile S(p + s n) of the image the edges came from is
// sampled at quarter-voxel steps (a voxel measured along n's dominant grid axis) within
// max_walk voxels each way. From the steepest sample near p it walks up while the profile
// keeps rising with a slope that does not grow again (the next ramp, say scalp then skull,
// begins where the slope has a local minimum) and down likewise; the values where the walks
// stop are hi and lo. The point moves along n to the crossing of (lo + hi) / 2 between the two
// stops (linear between samples), by at most max_shift voxels. Points whose ramp has less
// contrast than min_contrast (image units) stay where they are.
//
// The column rule (params.column, the default) then refines that point where it can: along
// the grid line of n's dominant axis through the nearest voxel centre, the voxel values of a
// column from one plateau to the other, rescaled to 0..1 by its two end voxels, sum to the
// length of the column's bright part, so the interface crosses the line at (bright end) -+
// sum. For a plane and a partial-volume image (each voxel the fraction of its cube on the
// bright side) this is exact at every orientation: interpolating samples along an oblique
// line is not (on the clean solids of bench_mesher, mean |distance| of the edge points to the
// true surface, area rule -> column rule: sphere 0.0375 -> 0.0075 mm, hemisphere 0.028 ->
// 0.005, cone 0.032 -> 0.007, box 0.0022 -> 0.0000). The point moves to the line (up to half a
// voxel sideways: it is a sample of the same surface). Where the column's ends are not
// plateaus at the walk's levels (a crease, a corner, another surface within the column, the
// image border), the area rule's point stands.
//
// Positions and counts change, nothing else: the edge voxels, normals and magnitudes stay the
// detector's. Every point is independent: OpenMP over points, the same result for any thread
// count.
#pragma once
#include <cstddef>

#include "volume/canny3d.hpp"
#include "volume/volume.hpp"

namespace vseg {

struct EdgeLevelParams {
  double max_walk = 3;       // voxels each way along the normal
  double max_shift = 1;      // voxels: the largest move
  double min_contrast = 20;  // image units (HU for CT): lower ramps keep the detector's position
  bool column = true;        // the column rule where it applies (header); false: the area rule only
};

struct EdgeLevelStats {
  std::size_t moved = 0, kept = 0;  // points moved / left (low contrast or no crossing)
  std::size_t by_column = 0;        // of the moved: placed by the column rule
  double mean_shift_mm = 0;         // mean |move| of the moved points
  double mean_signed_shift_mm = 0;  // mean move along the normal (> 0: towards brighter)
};

// The profile walk for one point (header): the signed distance s (mm, along n) of the
// mid-level crossing from p, or NaN when the point is kept. Exposed for the tests.
double edge_midlevel_offset(const Volume<float>& image, Vec3 p, Vec3 n, const EdgeLevelParams& params = {});

// Moves every edge point of `edges` (detected on a contrast of `image`) to its mid-level
// crossing in `image`. Throws Error when the two do not share a grid size.
EdgeLevelStats relocate_edges_to_midlevel(CannyResult& edges, const Volume<float>& image,
                                          const EdgeLevelParams& params = {});

}  // namespace vseg
