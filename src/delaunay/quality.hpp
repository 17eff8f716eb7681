// Element quality: tetrahedron volume, dihedral and solid angles, radius ratio, edge ratio;
// triangle angles; fixed-bin histograms and summaries over a TetMesh / TriMesh (the mesh
// quality figures of thesis ch. 6.2, Figs 6.4-6.5: histograms of minimal dihedral angles of
// the tets, and of the triangle angles of extracted surfaces).
//
// Conventions (p0..p3 the corners of a tet, angles in DEGREES unless said otherwise):
//   signed volume  V = ((p1-p0) x (p2-p0)) . (p3-p0) / 6, > 0 for the positive orientation of
//                  core/mesh.hpp; every other measure is invariant under reflection and
//                  depends on |V| only.
//   dihedral angle at edge (i,j): the interior angle between the two faces sharing the edge,
//                  in [0, 180]; the regular tet has acos(1/3) = 70.5288 deg at every edge.
//                  Edge order: (0,1) (0,2) (0,3) (1,2) (1,3) (2,3).
//   solid angle    at corner i, steradians in [0, 2 pi]; Omega_i = sum of the three dihedral
//                  angles (radians) at the edges through i, minus pi.
//   radius ratio   rho = 3 r_in / R_circ in [0, 1]: 1 for the regular tet, -> 0 for slivers,
//                  needles, caps and wedges; 0 for a flat tet.
//   edge ratio     shortest / longest edge in [0, 1] (1 for the regular tet). NOTE: it does
//                  not detect slivers (a flat square has edge ratio 1/sqrt(2)).
// A degenerate element (zero volume / area) gets 0 for every ratio; a flat tet with proper
// faces gets its limiting dihedral angles (0 and 180); an angle involving a zero-length edge
// or zero-area face is reported as 0. Nothing throws.
#pragma once
#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "core/mesh.hpp"
#include "core/vec3.hpp"

namespace vseg {

// ---- single elements ------------------------------------------------------------------
double tet_signed_volume(Vec3 p0, Vec3 p1, Vec3 p2, Vec3 p3);
// The six dihedral angles in the edge order above, degrees.
std::array<double, 6> tet_dihedral_angles(Vec3 p0, Vec3 p1, Vec3 p2, Vec3 p3);
// Solid angle at each corner, steradians (Van Oosterom & Strackee 1983:
//   tan(Omega/2) = |a.(b x c)| / (|a||b||c| + (a.b)|c| + (a.c)|b| + (b.c)|a|)).
std::array<double, 4> tet_solid_angles(Vec3 p0, Vec3 p1, Vec3 p2, Vec3 p3);
double tet_radius_ratio(Vec3 p0, Vec3 p1, Vec3 p2, Vec3 p3);
double tet_edge_ratio(Vec3 p0, Vec3 p1, Vec3 p2, Vec3 p3);
// Circumradius (infinite for a flat tet).
double tet_circumradius(Vec3 p0, Vec3 p1, Vec3 p2, Vec3 p3);
// Inradius 3|V| / (total face area).
double tet_inradius(Vec3 p0, Vec3 p1, Vec3 p2, Vec3 p3);

struct TetQuality {
  double volume = 0;        // signed, mm^3
  double min_dihedral = 0;  // degrees
  double max_dihedral = 0;  // degrees
  double radius_ratio = 0;
  double edge_ratio = 0;
};
TetQuality tet_quality(Vec3 p0, Vec3 p1, Vec3 p2, Vec3 p3);

// Interior angles of triangle (a, b, c) at a, b, c, degrees (sum 180 up to rounding).
std::array<double, 3> triangle_angles(Vec3 a, Vec3 b, Vec3 c);
double triangle_min_angle(Vec3 a, Vec3 b, Vec3 c);

// ---- whole meshes (OpenMP over elements) -------------------------------------------------
struct TetMeshQuality {
  std::vector<double> volume;        // #T
  std::vector<double> min_dihedral;  // #T
  std::vector<double> max_dihedral;  // #T
  std::vector<double> radius_ratio;  // #T
  std::vector<double> edge_ratio;    // #T
  std::vector<double> dihedral;      // 6 * #T, dihedral[6t + e] in the edge order above
};
// Throws vseg::Error if a tet references a point out of range.
TetMeshQuality tet_mesh_quality(const TetMesh& mesh);
// Appends (or replaces) the per-tet fields "volume", "min_dihedral", "max_dihedral",
// "radius_ratio" and "edge_ratio" to mesh.cell_scalars, for colouring a mesh by quality
// (thesis Fig 6.4 b).
void add_quality_fields(TetMesh& mesh);
// Same, from the measures already computed for this mesh (no second pass over the tets).
void add_quality_fields(TetMesh& mesh, const TetMeshQuality& quality);
// 3 * #F angles, angles[3f + i] at corner tri[3f + i]; throws on bad indices.
std::vector<double> tri_mesh_angles(const TriMesh& mesh);
// #F minimal angles.
std::vector<double> tri_mesh_min_angles(const TriMesh& mesh);

// ---- statistics ------------------------------------------------------------------------------
// Fixed-width bins over [lo, hi]: bin i = [lo + i w, lo + (i+1) w), w = (hi - lo) / #bins; the
// last bin also holds v == hi. Values below lo / above hi / NaN are counted separately, so
// total() always equals the number of values added.
struct Histogram {
  double lo = 0, hi = 1;
  std::vector<std::uint64_t> counts;
  std::uint64_t below = 0, above = 0, nan = 0;

  Histogram() = default;
  // Throws vseg::Error unless lo < hi and bins >= 1.
  Histogram(double lo, double hi, std::size_t bins);
  double bin_width() const { return (hi - lo) / double(counts.size()); }
  double bin_lo(std::size_t i) const { return lo + double(i) * bin_width(); }
  void add(double v);
  void add(const std::vector<double>& values);
  std::uint64_t total() const;
};
// e.g. make_histogram(q.min_dihedral, 0, 180, 180) for 1-degree bins.
Histogram make_histogram(const std::vector<double>& values, double lo, double hi,
                         std::size_t bins);

struct QualitySummary {
  std::size_t count = 0;  // number of non-NaN values
  double min = 0, max = 0, mean = 0;
  // Percentiles by linear interpolation between order statistics (position p/100 * (n-1)).
  double p1 = 0, p5 = 0, p25 = 0, p50 = 0, p75 = 0, p95 = 0, p99 = 0;
  // below[i] = number of values strictly below thresholds[i].
  std::vector<double> thresholds;
  std::vector<std::size_t> below;
};
// NaN values are ignored. Empty input gives count 0 and zeros.
QualitySummary summarize(const std::vector<double>& values,
                         const std::vector<double>& thresholds = {5, 10, 20, 30});

}  // namespace vseg
