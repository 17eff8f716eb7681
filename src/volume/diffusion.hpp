// Anisotropic (edge-preserving) diffusion [thesis ch. 5, step 1; Perona & Malik 1990;
// curvature variant after Whitaker & Xue 2001 (ITK's "modified curvature diffusion")].
//
// Legend: I image, t time (mm^2, the spacing enters as 1/s_a^2), s_a spacing of grid axis a
// (mm), kappa the conductance parameter (intensity per mm, compared with |grad I|),
// c(.) the conductance function:
//   exponential (Perona-Malik 1):  c(x) = exp(-(x / kappa)^2)
//   quadratic   (Perona-Malik 2):  c(x) = 1 / (1 + (x / kappa)^2)
//
// perona_malik:  dI/dt = div( c(|grad I|) grad I ), discretised in flux form on the six
//   faces of each voxel, with |grad I| on a face taken as the one-sided difference across it:
//     I' = I + dt * sum_a sum_{+-} c(|D|/s_a) D / s_a^2,   D = I(p +- e_a) - I(p).
//   Fluxes are antisymmetric, so the mean is conserved (Neumann: no flux across borders).
//   Stable (the update is a convex combination) for dt <= 1 / (2 sum_a 1/s_a^2).
// curvature:  dI/dt = |grad I| div( c(|grad I|) grad I / |grad I| ): level sets move by
//   a conductance-weighted mean curvature; the face gradient uses the normal difference and
//   the tangential central differences averaged over the two voxels of the face; |grad I|
//   at the voxel by central differences. Stability bound taken 3/8 of the Perona-Malik one
//   (= ITK's 1/2^(N+1) = 1/16 for unit spacing in 3-D).
//
// Borders: Neumann (zero flux), i.e. replicated voxels. OpenMP over slices; each voxel is
// updated by one thread with a fixed operation order, so results do not depend on the
// number of threads.
#pragma once
#include "core/vec3.hpp"
#include "volume/volume.hpp"

namespace vseg {

enum class Conductance { exponential, quadratic };
enum class DiffusionScheme { perona_malik, curvature };

struct DiffusionParams {
  DiffusionScheme scheme = DiffusionScheme::perona_malik;
  Conductance conductance = Conductance::exponential;
  double kappa = 20;      // conductance parameter, intensity units per mm
  double time_step = 0;   // mm^2; 0 = the largest stable step for the spacing
  int iterations = 5;
};

// Largest stable explicit time step for the scheme on a grid with this spacing (mm^2).
double diffusion_max_time_step(Vec3 spacing, DiffusionScheme scheme);

// Runs params.iterations explicit steps. Throws Error when kappa <= 0, iterations < 0 or the
// time step exceeds diffusion_max_time_step (the stability bound is enforced, not clamped).
Volume<float> anisotropic_diffusion(const Volume<float>& in, const DiffusionParams& params);

}  // namespace vseg
