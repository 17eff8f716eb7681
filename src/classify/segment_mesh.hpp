// The mesh segmentation stage [thesis §5.3]: from an adapted mesh and its image to
// classified tets, regions, tissues, a label volume and tissue surfaces.
//
//   rasterise (mesh/rasterize.hpp) -> per-tet features (classify/tet_features.hpp)
//   -> tet face graph (classify/tet_graph.hpp) -> FCM | GMM+EM | max-flow
//   (classify/tet_classify.hpp) -> agglomerative merging (classify/merge.hpp)
//   -> tissues by the regions' mean -> label volumes on the image grid (the rasterisation
//   read backwards) -> one closed surface per tissue (mesh/region_surface.hpp), its pinched
//   vertex copies pulled apart, filtered (surface/surface_filters.hpp: small parts, spikes).
//
// Tissues. For CT (intensities in Hounsfield units, which are physical), each region is
// named by its mean: below air_below_hu background/air (0), up to bone_above_hu soft tissue
// (1), above it bone (2). For other modalities (ct = false) the tissues are the regions
// themselves (1..R), with 0 unused.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "classify/merge.hpp"
#include "classify/tet_classify.hpp"
#include "classify/tet_features.hpp"
#include "core/mesh.hpp"
#include "io/json.hpp"
#include "mesh/rasterize.hpp"
#include "volume/volume.hpp"

namespace vseg {

struct SegmentParams {
  TetClassifyParams classify;
  MergeParams merge;
  std::uint32_t small_voxels = 1;  // tets with fewer voxel centres are small (unclassified)
  bool mixed_unclassified = true;  // tets straddling a boundary are assigned by the merging too
  // ... and so are the tets whose voxels are mostly (edge_tet_fraction of them, at least one)
  // voxels of the edge mask given to segment_mesh: a small tet inside the partial-volume layer
  // of a boundary has a low spread and a mean between the two tissues' (at a thin cortical
  // table, that of diploe: a class of its own, named bone by its mean), so the spread alone
  // does not find it. The merging gives it to the neighbour segment that fits its voxels best
  // (merge.hpp). A large tet with a few edge voxels keeps its class (the spread finds those
  // that straddle). bench_segment (2026-12-24), max-flow bone F of the head phantom's
  // variants at T_avg 28 mm (~115k vertices, where the small tets of the layer are most of
  // the error): default 0.9374 -> 0.9520, noise 10 HU 0.9370 -> 0.9526 (every edge voxel
  // counted), noise 40 HU 0.9215 -> 0.9518, thin skull 0.9578 -> 0.9577, 0.5 x 0.5 x 2 mm
  // 0.9239 -> 0.9239; at the default T_avg within +-0.001. Counting a tet with any edge voxel
  // (fraction 0) lost 0.006 soft-tissue F on the anisotropic variant's large tets.
  bool edge_tets_unclassified = true;
  double edge_tet_fraction = 0.5;
  TextureOptions texture;          // optional features of the fit (1-ring, GLCM, LBP)
  bool ct = true;
  double air_below_hu = -400;
  double bone_above_hu = 300;
  double min_part_volume_mm3 = 100;  // surface parts enclosing less are removed (0: keep all)
  // Regions (connected same-class tets) of less volume are unclassified: the merging's step 1
  // gives them to the adjacent segment of closest mean, as it gives single small tets
  // (merge.hpp; the count in voxels raises merge.min_region_voxels). 0: off; < 0:
  // min_part_volume_mm3, so that the label volumes hold no island the surfaces drop. The
  // gate S_sigma >= 0.8 keeps every island of a few homogeneous tets inside a textured region
  // (a 10-voxel tet of std 15 HU in bone of std 200 HU: S_sigma ~ 0.006), so that without
  // this labels.nii.gz has many regions: 1,728 with max-flow on the head phantom, most of
  // 9-11 voxels, against 49 at 100 mm^3. Off by default because the islands are often right:
  // at 100 mm^3, bench_segment (2026-12-24) lost bone F on every variant but noise 10, with
  // max-flow 0.9235 -> 0.9234 (default), 0.9237 -> 0.9161 (noise 40), 0.9233 -> 0.9169 (thin
  // skull) and 0.9024 -> 0.8299 (0.5 x 0.5 x 2 mm voxels: 200 voxels a region), thin bone
  // between straddling tets taken by the soft tissue around it.
  double min_region_mm3 = 0;
  double min_part_fraction = 0.01;   // ... and parts enclosing less than this fraction of the largest
  double spike_angle_deg = 180;      // surface vertices with a smaller cone angle are flattened (0: off);
                                     // 180 deg: the tip of one tet standing out of a plane
  // Appendages (remove_appendages, below): passes of the tet-level filter that segment_mesh
  // runs on the merged regions before the label volumes and surfaces are made (0: off; the
  // guard from the tets' means and the merging's region means).
  int appendage_passes = 8;
  double appendage_cone_sr = 1.0;  // the cone rule's solid angle, steradians (0: the face rule only)
  double appendage_min_shift = 0.1;  // the guard (AppendageGuard::min_shift)
  Json to_json() const;
};

inline constexpr int kTissueAir = 0, kTissueSoft = 1, kTissueBone = 2;
const char* ct_tissue_name(int tissue);  // "air", "soft", "bone"

struct TissueSurface {
  int tissue = 0;
  std::string name;          // "soft", "bone" or "region_<k>"
  TriMesh surface;           // closed, oriented, world mm
  std::size_t components_before = 0, components = 0, removed_faces = 0, spikes = 0, separated_copies = 0;
  std::vector<double> part_volumes;  // mm^3, the parts kept, largest first
  bool closed_manifold = false;
};

struct MeshSegmentation {
  TetFeatures features;
  TetTexture texture;
  TetClassification classes;
  MergeResult regions;
  std::vector<std::int32_t> region_tissue;  // R
  std::vector<std::int32_t> tet_tissue;     // #T
  Volume<std::int32_t> labels;              // 1..R on the image grid (0 where no tet: none for a covering mesh)
  Volume<std::int32_t> tissues;             // 0..2 (CT) or the labels
  std::vector<TissueSurface> surfaces;      // CT: soft, bone; else one per region
  std::size_t edge_tets = 0;                // tets unclassified for their edge voxels (and not mixed by their spread)
  std::size_t appendages = 0;               // tets that remove_appendages gave to their neighbours' tissue
  // relabel_segmentation: tets of the new mesh whose voxel centres carry several tissues of
  // the classified label volume, and those voxels' count outside each tet's majority tissue.
  bool relabelled = false;
  std::size_t relabel_mixed_tets = 0, relabel_minority_voxels = 0;
  double seconds_rasterise = 0, seconds_features = 0, seconds_graph = 0, seconds_surfaces = 0;
  Json report() const;
};

// Appendages: tets that stand out of their tissue or sit in a pit of another, found by two
// rules and given to the tissue around them (the thesis's spikes, Fig. 5.6, removed from the
// tets, so that the label volumes, the surfaces and the mesh's cell arrays agree):
//   face rule: a tet whose tissue at most one of its face neighbours shares while at least
//     three share another tissue B (hull faces have no neighbour) takes B, and the region
//     most of those B neighbours have (ties: the smaller id);
//   cone rule (cone_sr > 0): at a vertex inside the mesh (not on its hull), sum the solid
//     angles of its tets per tissue; when the smallest sum, of tissue A, is below cone_sr
//     steradians, the A tets at the vertex take the tissue of the largest sum, B, and the
//     region most B tets at the vertex have. A spike's tip is such a vertex: the tip of one
//     regular tet fills 0.55 sr, a cube's corner pi/2 = 1.57 sr, a flat face 2 pi.
// Measured (vseg run phantom:head, 2026-12-25): of the bone surface's spiky vertices (height
// over their ring's plane above half the ring's radius) most had 4-5 faces and face angles
// summing to 180-270 deg (two or three tets standing out together), which the face rule does
// not see and the surface's cone-angle filter (180 deg) keeps: 30 of them before, 9 after
// (624 tets changed); bone F 0.9706 -> 0.9712 (precision 0.9567 -> 0.9592), soft 0.9908 ->
// 0.9911; bench_segment (paper/bench_segment_2026-12-25a.txt): bone F up by 0.0003-0.0009 on
// five of the six phantom variants, -0.0003 on aniso-thin. Cranium: still one closed skull
// (18,602 faces), 1,949 tets changed.
// A tet marked by both takes the face rule, else the thinnest cone among its corners (ties:
// the earlier corner). Jacobi passes (each decides from the labels the pass began with: the
// result does not depend on the tet order or the thread count), at most `passes`, until one
// changes nothing: a spike is eaten from its tip. Returns the number of tets changed (a tet
// changed twice counts twice). tissue and region: #T each; adj: 4 #T face neighbours, -1 on
// the hull, face f opposite corner f (mesh/tet_adjacency.hpp).
// Guard (optional): a tet changes from region a to region b only if its mean intensity x lies
// at least min_shift of the way from a's mean towards b's, |x - mu_a| >= min_shift |mu_b - mu_a|:
// a tet whose own voxels are plainly of its tissue keeps it however it stands (a cube's
// corner meshed by one tet has three faces on the other tissue), while a tet straddling the
// boundary, whose mean lies between the two, goes with the shape.
struct AppendageGuard {
  const double* tet_mean;     // #T
  const double* region_mean;  // indexed by region id
  double min_shift = 0.1;
};
std::size_t remove_appendages(const TetMesh& mesh, const std::int32_t* adj, std::vector<std::int32_t>& tissue,
                              std::vector<std::int32_t>& region, int passes, double cone_sr,
                              const AppendageGuard* guard = nullptr);

// image: the volume the features are taken from, on the grid the mesh covers.
// edges (optional): the image's edge mask (nonzero at edge voxels, the grid of `image`), for
// edge_tets_unclassified. Throws Error when its dims differ from the image's.
MeshSegmentation segment_mesh(const TetMesh& mesh, const Volume<float>& image, const SegmentParams& params,
                              const Volume<std::uint8_t>* edges = nullptr);

// After the mesh of a segmentation has been changed (the sliver removal of `vseg run`, which
// keeps the tissue interfaces: vseg/stages.hpp): each tet of `mesh` takes the majority tissue
// of s.labels' regions over its voxel centres, and among the voxels of that tissue the
// majority region (ties: the smaller; the nearest voxel's region for a tet that holds none);
// when mesh.region has a value per tet it is the tet's tissue (a labelled sliver removal kept
// it), and only the region within that tissue is chosen by its voxels; s.regions.region, s.tet_tissue, s.labels, s.tissues and
// s.surfaces are rebuilt on `mesh` (grid: the image grid of s.labels). The classification's
// features, classes and region statistics stay those of the mesh that was classified.
void relabel_segmentation(MeshSegmentation& s, const TetMesh& mesh, const Grid& grid, const SegmentParams& p);

}  // namespace vseg
