// Validation of sample buffers; see samples.hpp.
#include "cluster/samples.hpp"

#include <cmath>
#include <string>

#include "core/error.hpp"

namespace vseg::cluster {

void validate_samples(const SampleView& s, const char* what) {
  if (s.d < 1) throw Error(std::string(what) + ": feature dimension must be >= 1");
  if (s.n == 0) throw Error(std::string(what) + ": no samples");
  if (!s.x) throw Error(std::string(what) + ": null sample buffer");
  double total = 0;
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
  }
  if (!(total > 0)) throw Error(std::string(what) + ": total sample weight is zero");
}

}  // namespace vseg::cluster
