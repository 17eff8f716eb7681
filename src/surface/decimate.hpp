// Quadric edge-collapse decimation (Garland & Heckbert 1997).
//
// Each vertex carries the quadric Q = sum over its faces of area * (n.p + d)^2 (n, d the
// face's unit plane). Collapsing edge (u, v) to p costs p^T (Q_u + Q_v) p; p is the
// minimiser of that quadric when its 3x3 system is well conditioned, else the best of u, v
// and the midpoint. Edges are taken cheapest-first from a heap with lazy invalidation
// (a per-vertex version number). A collapse is refused when it would
//   - change the topology: the link condition (u and v share exactly the vertices opposite
//     the edge) — keeps a closed 2-manifold closed and manifold;
//   - flip a face: the normal of a moved face turns by more than max_normal_angle_deg;
//   - create a degenerate face (zero area);
//   - move a boundary vertex, when preserve_boundary is set.
// planar_weight adds, per vertex, weight * mean face area * |p - v|^2, a small isotropic
// quadric that keeps flat regions from drifting and sliding (like MeshLab's PlanarQuadric).
//
// MeshLab 2020.09 equivalence ("Simplification: Quadric Edge Collapse Decimation"; the
// thesis's setting PreserveNormal + PreserveTopology + PlanarQuadric), compared side by side
// by tools/bench/compare_meshlab.py: preserve_normals + max_normal_angle_deg 90 ~ PreserveNormal
// (MeshLab's normal threshold is also 90 deg); preserve_topology ~ PreserveTopology (link
// condition); planar_weight 1e-3 ~ PlanarWeight 0.001 (MeshLab adds edge-perpendicular planes,
// vseg the isotropic point term above); optimal_placement ~ OptimalPlacement. MeshLab's
// QualityThr 0.3 (penalising badly shaped faces) has no counterpart here: without it vseg
// met compare_meshlab.py's criterion (mean and RMS distance to the true surface within 10% of
// MeshLab's, or better) on the six solids in every cell of its first full run (figures:
// paper/measurements_from_code_comments.md), so the defaults below are kept as they are.
#pragma once
#include "core/mesh.hpp"

namespace vseg {

struct DecimateParams {
  std::size_t target_faces = 10000;
  bool preserve_boundary = true;
  bool preserve_topology = true;
  bool preserve_normals = true;
  double max_normal_angle_deg = 90;
  double planar_weight = 1e-3;
  bool optimal_placement = true;  // false: best of the end points and the midpoint
};

struct DecimateStats {
  std::size_t collapses = 0, rejected_topology = 0, rejected_flip = 0, rejected_boundary = 0;
  std::size_t heap_pops = 0, heap_repushes = 0;  // lazy re-evaluation traffic
};

// Decimates in place; faces come out compacted and unused vertices removed (face_label kept).
void decimate_qem(TriMesh& mesh, const DecimateParams& params, DecimateStats* stats = nullptr);

}  // namespace vseg
