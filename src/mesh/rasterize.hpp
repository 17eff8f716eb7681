// Tets <-> voxels: which voxel centres lie in which tet of a mesh, decided exactly, so that
// every voxel centre of the image box belongs to exactly one tet.
//
// What needs it. The per-tet features of the mesh segmentation (thesis §5.3: mean and
// variance of the voxels inside each tet) and the labelled mode, which meshes already
// segmented data and compares the mesh with the labels by rasterising every tet into a
// volume of the original size (thesis §6.1, Fig. 6.6). Both need a partition of the voxels:
// a voxel counted twice (or not at all) because its centre lies on a face shared by two tets
// biases the statistics of small tets, and such centres are common: the mesh's vertices
// include the box corners, which are voxel centres, and points on box faces and edges.
//
// The mesh in index space. Each vertex is mapped once to continuous voxel index
// coordinates (Grid::world_to_index), and a coordinate within 1e-9 of an integer is put on
// that integer (index_coordinates below), so that box corners and points on box faces made
// by index_to_world, whose round trip is not exact in floating point, lie exactly on the box.
// These doubles ARE the mesh for this purpose: every decision below is exact for them, and
// a vertex shared by several tets has the same coordinates in each, so the index-space tets
// still fit together. Voxel centres are the integer points (i, j, k).
//
// The rule. Tet T = (v0, v1, v2, v3), ordered so that orient3d(v0, v1, v2, v3) > 0
// (predicates.hpp), has four faces (a, b, c) = (v1, v3, v2), (v0, v2, v3), (v1, v0, v3),
// (v0, v1, v2), each ordered so that the opposite corner is on its positive side. With
//   n = (b - a) x (c - a),   g(q) = orient3d(a, b, c, q) = n . (q - a)     (affine in q)
// a point q is strictly inside T iff g(q) > 0 for all four faces. A voxel centre p is
// tested as the symbolically perturbed point
//   q(eps) = p + eps d1 + eps^2 d2 + eps^3 d3,   d1 = sigma(p),  d2 = (1,0,0),  d3 = (0,1,0),
// where sigma(p) has, per axis, +1 if p lies in the lower half of the box (2 p_a <= n_a - 1)
// and -1 otherwise: d1 points into the box. As g is affine,
//   g(q(eps)) = g(p) + eps n.d1 + eps^2 n_x + eps^3 n_y,
// so its sign for infinitesimal eps > 0 is the sign of the first non-zero of
//   g(p), n.sigma, n_x, n_y                                        (face_sign below).
// They are never all zero for a non-flat face: if n_x = n_y = 0 then n.sigma = +-n_z != 0.
// g(p) is computed by the exact adaptive orient3d; n exactly in expansion arithmetic (each
// component is one 2x2 minor of the edge vectors when those are exact doubles, else a sum of
// three 2x2 minors of the original coordinates).
// p belongs to T iff all four face signs are positive (voxel_in_tet below).
//
// Why every voxel centre lands in exactly one tet. Assume the tets (their index-space
// images) have pairwise disjoint interiors and their union contains the box
// B = [0, nx-1] x [0, ny-1] x [0, nz-1], every n_a >= 2. Fix p. There are finitely many face
// planes, and each g(q(eps)) is a polynomial in eps that is not identically zero, so there
// is an eps0 > 0 such that for every real eps in (0, eps0):
//   (1) no g(q(eps)) is zero and each has the sign of its first non-zero coefficient, which
//       is what the rule computes: the rule says "p in T" iff the real point q(eps) lies in
//       the open tet T;
//   (2) q(eps) lies in the interior of B: on every axis where p is on a side of B the term
//       eps sigma_a points inwards and dominates the higher powers.
// By (2) q(eps) is in some closed tet T (the union covers B); by (1) it is on none of T's
// face planes, so it is in the open tet T; open tets are disjoint, so T is the only one.
// Hence exactly one tet. Without the covering assumption the same argument gives at most
// one: voxel centres outside the mesh (or on its boundary with sigma pointing out of it)
// belong to no tet. The perturbation must be the same for every tet tested against p, which
// is why it depends only on p and the box, never on the tet. Adjacent tets need not share
// whole faces (hanging vertices are fine): only disjoint interiors are used.
// Flat tets (orient3d = 0, which rounding of the index transform can produce from a sliver)
// contain no open set and get no voxel; they are counted in TetVoxels::flat_tets. A tet
// that is negatively oriented in index space (every tet, when det(direction) < 0) is tested
// with two corners swapped (TetVoxels::reversed_tets counts them).
//
// Cost. Per tet: its closed index-space bounding box clipped to the grid; for each slice k
// the y extent of the tet's cross-section (edge-plane intersections, widened by a rigorous
// rounding bound); for each row (j, k) an x interval estimated in floating point from the
// four face planes. Every centre of the row is then decided exactly, but mostly in bulk:
// the parts of the row left and right of the estimate are shown outside by one face that is
// certainly negative at both ends of the part (g is affine, so negative in between; one end
// suffices when the face's slope along the row is of certain sign), and inside the estimate
// the centres are tested one by one from each end only up to the first one that all four
// faces put certainly inside: everything between two such centres is inside. "Certainly"
// means a floating-point face value farther from zero than a static error bound per face
// (rasterize.cpp derives it); only values within that bound go to the exact face_sign, i.e.
// centres on or within rounding distance of a face plane (on a hull face on a side of the
// box, which has its own exact shortcut, at a vertex at a voxel centre, ...). Work is a few
// dozen floating-point operations per row plus one store per voxel found. OpenMP over fixed
// chunks of tets; each thread appends its chunks' voxels to its own buffer and the chunks
// are copied out in tet order, so the result does not depend on the thread count or the
// schedule. The scan is compiled for AVX2 and the baseline (core/target_clones.hpp).
#pragma once
#include <array>
#include <cstdint>
#include <vector>

#include "core/mesh.hpp"
#include "core/uninit_vector.hpp"
#include "volume/volume.hpp"

namespace vseg {

// The voxel centres of every tet, as CSR arrays.
struct TetVoxels {
  std::array<std::int64_t, 3> dims{0, 0, 0};  // the grid the voxel indices refer to
  // Big arrays on huge pages, written once by the (parallel) rasteriser (core/uninit_vector.hpp).
  UninitVector<std::uint64_t> begin;  // #T + 1: tet t holds voxel[begin[t] .. begin[t+1])
  UninitVector<std::uint32_t> voxel;  // linear voxel indices i + nx (j + ny k), ascending per tet
  std::size_t flat_tets = 0;         // tets of zero volume in index space (hold no voxel)
  std::size_t reversed_tets = 0;     // tets negatively oriented in index space (tested swapped)

  std::size_t num_tets() const { return begin.empty() ? 0 : begin.size() - 1; }
  std::uint64_t count(std::size_t t) const { return begin[t + 1] - begin[t]; }
};

// Index-space coordinates of the mesh points, packed (3 per point): world_to_index, then
// each coordinate within 1e-9 of an integer replaced by that integer. Throws vseg::Error on
// a non-finite coordinate or one beyond 2^40 in magnitude (the exact predicates' range).
std::vector<double> index_coordinates(const Points& points, const Grid& grid);

// The perturbation direction d1 = sigma(p) of the rule for voxel centre p: per axis +1 if
// 2 p_a <= n_a - 1, else -1.
std::array<int, 3> perturbation_sign(std::int64_t i, std::int64_t j, std::int64_t k,
                                     const std::array<std::int64_t, 3>& dims);

// The sign (+1 or -1) of orient3d(a, b, c, q(eps)) for the perturbed voxel centre q(eps) of
// p (integer coordinates stored in doubles), sigma = perturbation_sign(p); 0 only if a, b, c
// are collinear. Exact for coordinates in the predicates' range.
int face_sign(const double* a, const double* b, const double* c, const double* p, const std::array<int, 3>& sigma);

// The rule: true iff voxel centre (i, j, k) of a grid of `dims` belongs to the tet with
// index-space corners a, b, c, d (either orientation; false for a flat tet).
bool voxel_in_tet(const double* a, const double* b, const double* c, const double* d, std::int64_t i,
                  std::int64_t j, std::int64_t k, const std::array<std::int64_t, 3>& dims);

// The voxel centres of every tet of `tet` (4 ids per tet into ijk, 3 doubles per point, in
// index space, used as given), in a grid of `dims`. Throws vseg::Error when a grid has
// 2^32 voxels or more, an id is out of range or a coordinate is outside the range of
// index_coordinates.
TetVoxels rasterize_index_space(const std::vector<double>& ijk, const std::vector<std::uint32_t>& tet,
                                const std::array<std::int64_t, 3>& dims);

// rasterize_index_space(index_coordinates(mesh.points, grid), mesh.tet, grid.dims).
TetVoxels rasterize(const TetMesh& mesh, const Grid& grid);

// The inverse map: for every voxel the tet holding its centre, -1 where none; geometry of
// `grid` (whose dims must be tv.dims). A voxel in several tets (only possible when tets
// overlap) gets the largest of their ids, so the result is the same for any thread count.
Volume<std::int32_t> tet_of_voxel(const TetVoxels& tv, const Grid& grid);

// A label per voxel from a label per tet (thesis Fig. 6.6: the mesh rasterised back into
// the image): tet_labels[t] on the voxels of tet t, `outside` where no tet holds the voxel.
// Geometry of `grid`. Throws vseg::Error when tet_labels.size() != #T or dims differ.
Volume<std::int32_t> labels_to_volume(const std::vector<std::int32_t>& tet_labels, const TetVoxels& tv,
                                      const Grid& grid, std::int32_t outside = -1);
// The same from the inverse map (tet_of_voxel); its geometry is the output's.
Volume<std::int32_t> labels_to_volume(const std::vector<std::int32_t>& tet_labels,
                                      const Volume<std::int32_t>& tet_of_voxel, std::int32_t outside = -1);

// Per-tet majority label of the voxel centres it holds (ties: the smallest label). A tet that
// holds no voxel centre (small or flat tets) takes the label of its nearest voxel instead:
// the voxel at the rounded index coordinates of its centroid, clamped to the grid; those
// tets are flagged in from_nearest.
struct TetLabels {
  std::vector<std::int32_t> label;        // #T
  std::vector<std::uint8_t> from_nearest;  // #T: 1 where the tet holds no voxel centre
  std::size_t num_from_nearest = 0;
};
// labels: a label volume on the grid `tv` was made for (dims must match); mesh: the mesh
// rasterised (for the centroids, mapped with labels' geometry). Use convert_volume for
// other label types.
TetLabels majority_labels(const TetVoxels& tv, const Volume<std::int32_t>& labels, const TetMesh& mesh);
// The label of tet t's nearest voxel as majority_labels takes it for a tet without voxel
// centres (inv: inverse(labels.direction)).
std::int32_t label_at_centroid(const Volume<std::int32_t>& labels, const TetMesh& mesh, std::size_t t, const Mat3& inv);

}  // namespace vseg
