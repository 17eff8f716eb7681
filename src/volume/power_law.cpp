// Power-law contrast enhancement (see power_law.hpp):
//   out = ((clamp(I, lo, hi) - lo) / (hi - lo))^gamma.
#include "volume/power_law.hpp"

#include <cmath>
#include <string>

namespace vseg {

Volume<float> power_law(const Volume<float>& in, const IntensityWindow& w) {
  if (!(w.hi > w.lo) || !std::isfinite(w.lo) || !std::isfinite(w.hi))
    throw Error("power_law: window needs finite lo < hi, got " + std::to_string(w.lo) + ":" + std::to_string(w.hi));
  if (!(w.gamma > 0) || !std::isfinite(w.gamma))
    throw Error("power_law: gamma must be > 0, got " + std::to_string(w.gamma));
  Volume<float> out(in.grid());
  const double lo = w.lo, inv = 1.0 / (w.hi - w.lo), g = w.gamma;
  const bool linear = g == 1.0;
  const std::int64_t n = std::int64_t(in.data.size());
  const float* src = in.data.data();
  float* dst = out.data.data();
#pragma omp parallel for schedule(static)
  for (std::int64_t q = 0; q < n; ++q) {
    double t = (double(src[q]) - lo) * inv;
    t = t < 0 ? 0 : (t > 1 ? 1 : t);
    dst[q] = float(linear ? t : std::pow(t, g));
  }
  return out;
}

}  // namespace vseg
