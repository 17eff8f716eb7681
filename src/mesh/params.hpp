// The mesher's parameters (thesis ch. 4, §5.2), with the thesis's names, units and defaults,
// read from and written to JSON (`vseg mesh --config FILE`, and echoed in every report).
//
// One table (mesh_param_fields()) lists every field with its JSON key, unit and meaning;
// to_json, from_json and the documentation are made from it, so they cannot disagree.
// JSON keys are the thesis's symbols where it has one (K, T_avg, L_min, alpha, T, alpha_min).
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "io/json.hpp"

namespace vseg {

struct MeshParams {
  // control space (eq. 4.5, 5.1)
  double K = 0.8;              // gradation of the sizing field (0: uniform)
  double T_avg = 50;           // mm, desired mean edge length
  double L_min = 1.5;          // mm, minimal edge length (guard)
  // isotropic edge splitting (§5.2, eq. 4.1-4.3)
  double alpha = 10;           // degrees: mesh edges within alpha of parallel to an image edge are not split
  double T = 0.1;              // eq. 4.2: sub-edges are halved until l_H < T
  double min_metric_spacing = 0.5;  // new points closer than this in the control-space metric are dropped
  double alpha_min = 1;        // degrees: a new point whose insertion would create a tet with a smaller
                               // min dihedral angle is dropped (§5.2; 0: no guard). The default stops
                               // only near-flat insertions: larger values drop many points, and the
                               // boundary fidelity and the quality after the loop suffer
  // variational step (eq. 4.4) and boundary attraction
  double corner_weight = 1000; // weight of a corner point against an edge point in the attraction (mesh/variational.hpp)
  double attraction_slab = 0;  // voxels; > 0: the surface attraction (mesh/variational.hpp): boundary vertices
                               // go to the mean of their edge points within this slab of their nearest edge
                               // point's tangent plane, projected onto it; 0: the thesis's distance-weighted
                               // mean of all their edge points. Measured at 0.5 (2026-12-24): head phantom
                               // oracle F bone 0.9253 -> 0.9281, soft 0.9682 -> 0.9692; bench_mesher box mean
                               // distance 0.112 -> 0.083 mm (5k faces), sphere and cone Hausdorff ~10% lower,
                               // but pyramid mean 0.064 -> 0.106 mm (30k faces: its creases are pulled onto
                               // one face's plane). Mixed, so not the default
  double depth_tolerance = 0;  // voxels (of the finest spacing); > 0: step 4 of the loop, depth refinement
                               // (mesh/depth_refine.hpp): a tet holding an edge point deeper than this
                               // inside it gets its deepest one as a vertex; 0: off. Measured at 0.5
                               // (bench_mesher, 2026-12-25): the box's mean surface distance at 5k / 12k
                               // faces 0.0945 / 0.0506 -> 0.0621 / 0.0473 mm (with crease points 0.0275
                               // -> 0.0185 at 5k), the cylinder's 0.0624 -> 0.0520, the other solids and
                               // the finer settings unchanged; but on the Cranium CT 7 iterations, 50.0k
                               // vertices, sliver removal 20 s, min dihedral 5.7 deg, 94.7% >= 30 deg
                               // (off: 18.9 deg, 99.55%). So off by default
  // loop control
  int iterations = 10;         // at most this many adaptation iterations
  std::uint64_t max_vertices = 0;  // 0: the sizing field decides; else the mesh is grown to this count
                                   // (+-10%) by scaling the sizing field (mesh/adapt.hpp)
  double tolerance = 0.01;     // converged when an iteration adds fewer than tolerance * #V vertices

  Json to_json() const;
  // Starts from the defaults and sets the members present; an unknown key, a value of the
  // wrong type or out of range throws Error("<what>: ...") naming the key.
  static MeshParams from_json(const Json& j, const std::string& what = "mesh parameters");
  // Throws Error naming the parameter when a value is outside its range.
  void validate(const std::string& what = "mesh parameters") const;
};

// The table behind to_json / from_json (and the `vseg mesh --help` lines of issue 13).
struct MeshParamField {
  const char* key;     // JSON key
  const char* unit;    // "mm", "deg", "" (a ratio or a count)
  const char* meaning; // one line, with the thesis equation or section
  double lo, hi;       // valid range (inclusive)
  bool integer;        // an integral count
  double (*get)(const MeshParams&);
  void (*set)(MeshParams&, double);
};
const std::vector<MeshParamField>& mesh_param_fields();

}  // namespace vseg
