// Lab 04, your file (labs/04-edt/README.md). Not allowed: the engine's volume/edt.hpp.
#include <cmath>
#include <limits>
#include <vector>

#include "common/lab.hpp"
#include "lab.hpp"

namespace lab04 {

// Felzenszwalb & Huttenlocher's algorithm: sweep q = 0 .. n-1 keeping the envelope as roots
// v[0..k] and boundaries z[0..k+1] (parabola v[j] is lowest on [z[j], z[j+1]]); a new
// parabola at q intersects the one at r = v[k] at
//   s = ((f[q] + w q^2) - (f[r] + w r^2)) / (2 w (q - r));
// pop while s <= z[k]. Then a second sweep reads the envelope back into d and arg.
// Skip the samples with f = +inf.
void envelope_1d(const double* f, std::int64_t n, double w, double* d, std::int64_t* arg) {
  (void)f, (void)n, (void)w, (void)d, (void)arg;
  throw lab::NotImplemented("envelope_1d");
}

// Three passes of envelope_1d: along x on f = 0 at features and +inf elsewhere (w = sx^2),
// then along y on the result (w = sy^2), then along z (w = sz^2). Gather each y / z column
// into a buffer first. For `nearest`, carry the argmin: after the x pass a voxel's nearest
// feature is (arg, j, k); after the y pass it is the nearest of voxel (i, arg, k); and so on.
vseg::Volume<double> edt_squared(const vseg::Volume<std::uint8_t>& features, std::vector<std::uint32_t>* nearest) {
  (void)features, (void)nearest;
  throw lab::NotImplemented("edt_squared");
}

}  // namespace lab04
