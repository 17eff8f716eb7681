// Power-law contrast enhancement on an intensity window [thesis 5.1, tissue-selective edges]:
//   out = ((clamp(I, lo, hi) - lo) / (hi - lo))^gamma   in [0, 1].
// gamma < 1 expands the dark end of the window, gamma > 1 the bright end.
#pragma once
#include "volume/volume.hpp"

namespace vseg {

struct IntensityWindow {
  double lo = 0, hi = 1;  // input intensity units (HU for CT)
  double gamma = 1;       // > 0
};

// Throws Error when hi <= lo or gamma <= 0. OpenMP over voxels; same grid as `in`.
Volume<float> power_law(const Volume<float>& in, const IntensityWindow& w);

}  // namespace vseg
