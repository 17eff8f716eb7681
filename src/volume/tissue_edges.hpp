// Tissue-selective edge detection [thesis 5.1, Fig. 5.1]: for every tissue window the volume
// is contrast-enhanced by the power law of that window (power_law.hpp), edges are detected by
// 3-D Canny (canny3d.hpp), and the edge sets of all windows are merged into one.
//
// Merging: the union of the edge voxels; a voxel found by several windows keeps the
// sub-voxel position and direction of the window with the largest |grad| there (all windows
// map intensities to [0, 1], so magnitudes are comparable). Output ordered by voxel index.
//
// CT presets (HU). Canny thresholds are in window units per mm (1 = the full window):
//   soft: window -200..200 HU, gamma 1.0, sigma 1.0 mm, low 0.04, high 0.10
//   bone: window  150..1500 HU, gamma 0.5, sigma 0.8 mm, low 0.06, high 0.15
// (gamma < 1 lifts the low end of the bone window, so thin and cancellous bone keeps its
// edge.) The vseg Params configuration should carry these presets; they live here as
// functions until it does.
#pragma once
#include <string>
#include <vector>

#include "volume/canny3d.hpp"
#include "volume/power_law.hpp"

namespace vseg {

struct TissueWindow {
  std::string name;
  IntensityWindow window;
  CannyParams canny;
};

// "soft" or "bone"; throws Error naming the unknown preset.
TissueWindow tissue_preset(const std::string& name);
// Comma-separated preset names, e.g. "bone,soft".
std::vector<TissueWindow> tissue_presets(const std::string& names);

// Runs every window and merges the edges (see above). Throws Error for an empty list.
CannyResult tissue_edges(const Volume<float>& in, const std::vector<TissueWindow>& windows);

}  // namespace vseg
