// Validation of sample buffers; see samples.hpp.
#include "cluster/samples.hpp"

#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

#include "core/error.hpp"

namespace vseg::cluster {

void validate_samples(const SampleView& s, const char* what) {
  if (s.d < 1) throw Error(std::string(what) + ": feature dimension must be >= 1");
  if (s.n == 0) throw Error(std::string(what) + ": no samples");
  if (!s.x) throw Error(std::string(what) + ": null sample buffer");
  double total = 0, peak = 0;
  std::size_t peak_at = 0;
  for (std::size_t i = 0; i < s.n; ++i) {
    double w = s.weight(i);
    if (!(w >= 0) || !std::isfinite(w))
      throw Error(std::string(what) + ": weight of sample " + std::to_string(i) + " is negative or not finite");
    total += w;
    const double* r = s.row(i);
    for (int c = 0; c < s.d; ++c)
      if (!std::isfinite(r[c]))
        throw Error(std::string(what) + ": feature " + std::to_string(c) + " of sample " + std::to_string(i) +
                    " is not finite");
      else if (std::abs(r[c]) > peak) peak = std::abs(r[c]), peak_at = i;
  }
  if (!(total > 0)) throw Error(std::string(what) + ": total sample weight is zero");
  if (!std::isfinite(total))
    throw Error(std::string(what) + ": the sample weights add up to more than the double range");
  // Every method sums weighted squared distances between samples and centres inside the
  // data's range: W d (2 M)^2 must stay finite (W = total weight, M = largest |feature|).
  const double bound = std::sqrt(std::numeric_limits<double>::max() / (total * double(s.d))) / 2;
  if (!(peak <= bound)) {
    char b[160];
    std::snprintf(b, sizeof b, ": feature value %.6g (sample %zu) overflows the squared distances (|values| up to %.3g fit for this total weight %.6g); rescale the samples",
                  peak, peak_at, bound, total);
    throw Error(std::string(what) + b);
  }
}

}  // namespace vseg::cluster
