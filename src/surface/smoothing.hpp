// Mesh smoothing on TriMesh with CSR vertex adjacency (uniform umbrella operator).
//
//   L(p_i) = (1/|N(i)|) sum_{j in N(i)} p_j - p_i
//
// Taubin lambda|mu (Taubin 1995): each step applies p += lambda L(p) then p += mu L(p) with
// mu < -lambda < 0; a low-pass filter that does not shrink the mesh the way repeated
// Laplacian smoothing does. Defaults lambda = 0.5, mu = -0.53 (the thesis's MeshLab run).
//
// HC Laplacian (Vollmer, Mencl, Mueller 1999): per iteration, with o the original points
// and q the points before the iteration,
//   p_i = (1/|N(i)|) sum_j q_j                            (Laplacian step)
//   b_i = p_i - (alpha o_i + (1 - alpha) q_i)             (how far it moved away)
//   p_i = p_i - (beta b_i + (1 - beta)/|N(i)| sum_j b_j)  (push back)
// Defaults alpha = 0, beta = 0.5.
// Boundary vertices (on an edge with one face) are kept fixed when keep_boundary is set.
// MeshLab 2020.09's "Taubin Smooth" (lambda 0.5, mu -0.53, stepSmoothNum 10) and "HC Laplacian
// Smooth" (no parameters, one step) are the comparison arms of tools/bench/compare_meshlab.py;
// TaubinParams{} with steps 10 and HcParams{} (one iteration) are the matching vseg settings.
#pragma once
#include "core/mesh.hpp"

namespace vseg {

struct TaubinParams {
  double lambda = 0.5;
  double mu = -0.53;
  int steps = 10;  // each step is one lambda pass and one mu pass
  bool keep_boundary = true;
};
void taubin_smooth(TriMesh& mesh, const TaubinParams& params = {});

struct HcParams {
  double alpha = 0.0;
  double beta = 0.5;
  int iterations = 1;
  bool keep_boundary = true;
};
void hc_smooth(TriMesh& mesh, const HcParams& params = {});

// One plain Laplacian pass p += factor * L(p) (a building block and a teaching baseline).
void laplacian_smooth(TriMesh& mesh, double factor, int iterations, bool keep_boundary = true);

}  // namespace vseg
