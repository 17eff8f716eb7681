// Metro-style distance between surfaces: sample one mesh uniformly by area, measure the exact
// distance of every sample to the other mesh through a bounding-volume hierarchy of its
// triangles, and summarise (mean, RMS, max, histogram). The symmetric Hausdorff distance is
// the larger of the two directed maxima.
#pragma once
#include <cstdint>
#include <functional>
#include <vector>

#include "core/mesh.hpp"

namespace vseg {

// Closest point on triangle (a, b, c) to p (exact in real arithmetic; region test on the
// barycentric coordinates; a flat triangle: the nearest of its edges); returns the squared
// distance and sets *closest.
double point_triangle_distance2(Vec3 p, Vec3 a, Vec3 b, Vec3 c, Vec3* closest = nullptr);
// The point of segment ab nearest to p (a when a == b).
Vec3 nearest_on_segment(Vec3 p, Vec3 a, Vec3 b);

// Axis-aligned BVH over the triangles of a mesh: flat node array, leaves of <= 4 triangles,
// median split along the longest centroid extent. The mesh must outlive the tree.
class TriangleBvh {
 public:
  explicit TriangleBvh(const TriMesh& mesh);
  // Squared distance from p to the mesh; *face gets the nearest face. `bound2` is an upper
  // bound known to the caller (e.g. the previous answer plus the step), pruning the search.
  double distance2(Vec3 p, std::uint32_t* face = nullptr, double bound2 = 1e300) const;
  std::size_t num_nodes() const { return nodes_.size(); }

 private:
  struct Node {
    float lo[3], hi[3];
    std::uint32_t first;  // leaf: first index into order_; inner: right child (left = this + 1)
    std::uint32_t count;  // leaf: number of triangles; inner: 0
  };
  std::uint32_t build(std::uint32_t begin, std::uint32_t end, const std::vector<float>& boxes,
                      std::vector<float>& centroids);
  const TriMesh& mesh_;
  std::vector<Node> nodes_;
  std::vector<std::uint32_t> order_;
  std::vector<double> tri_xyz_;  // 9 per triangle in order_ order, for locality
};

// Area-uniform random samples on the mesh: each face gets floor(area * density + u) samples
// (u uniform in [0,1)), placed uniformly inside it; density = n_samples / total area.
// Deterministic for a seed. Returns points and the face each came from.
Points sample_surface(const TriMesh& mesh, std::size_t n_samples, std::uint64_t seed,
                      std::vector<std::uint32_t>* faces = nullptr);

struct DistanceStats {
  std::size_t samples = 0;
  double mean = 0, rms = 0, max = 0;
  double area = 0;                  // area of the sampled mesh
  std::vector<std::size_t> histogram;  // counts in bins of width hist_max / bins
  double hist_max = 0;
};

// Directed distance from the samples to `target`. hist_bins bins from 0 to hist_max
// (hist_max <= 0: the observed max).
DistanceStats sample_distance(const Points& samples, const TriMesh& target, int hist_bins = 20,
                              double hist_max = 0);

struct MetroResult {
  DistanceStats forward;   // samples of A measured against B
  DistanceStats backward;  // samples of B measured against A
  double hausdorff = 0;
};
MetroResult metro_distance(const TriMesh& a, const TriMesh& b, std::size_t samples_per_mesh,
                           std::uint64_t seed = 1);

// Distance of mesh samples to an analytic surface given by a signed distance function
// (|sdf(p)| per sample), e.g. the phantom solids.
DistanceStats sdf_distance(const TriMesh& mesh, const std::function<double(Vec3)>& sdf,
                           std::size_t n_samples, std::uint64_t seed = 1, int hist_bins = 20);

// Summary over given per-sample distances.
DistanceStats summarize_distances(const std::vector<double>& d, int hist_bins, double hist_max);

}  // namespace vseg
