// The stages of the vseg pipeline (thesis ch. 5), each a function from its inputs to a
// result struct. A result keeps what later stages need, says what it reports (report(): a
// JSON object, its key in report.json is the struct's `key`) and writes its own output files
// (write()). run_pipeline (vseg/pipeline.hpp) calls them in order; tools and experiments
// may call any prefix of the sequence.
//
//   load_input            file, DICOM directory or phantom -> float volume (+ truth labels)
//   filter_stage          anisotropic diffusion (ch. 5, step 1)
//   feature_stage         tissue-selective 3-D Canny edges + 3-D SUSAN corners (§5.1)
//   sizing_stage          control space: edge distance, medial axis, lfs, h (eq. 4.5, 5.1)
//   initial_mesh_stage    candidate points and their Delaunay triangulation (§5.2, Fig. 5.2a)
//   adapted_mesh_stage    the mesher's adaptation loop (§5.2) and sliver removal (issue 13)
//   segmentation_stage    tet features, FCM | GMM+EM | max-flow, merging, tissues, surfaces (§5.3)
//   bone_surface_stage    baseline: marching cubes + Taubin + QEM (§6.1)
//   voxel_fcm_stage       baseline: voxel FCM, scored against the truth when there is one
//
// Every stage times itself (StageTimer: stderr and the stage log of report.json).
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "classify/segment_mesh.hpp"
#include "core/mesh.hpp"
#include "delaunay/quality.hpp"
#include "mesh/adapt.hpp"
#include "mesh/improve.hpp"
#include "mesh/mesher.hpp"
#include "io/json.hpp"
#include "volume/canny3d.hpp"
#include "volume/corner_refine.hpp"
#include "volume/creases.hpp"
#include "volume/edge_level.hpp"
#include "volume/edge_smoothing.hpp"
#include "volume/sizing.hpp"
#include "volume/susan3d.hpp"
#include "volume/tissue_edges.hpp"
#include "volume/volume.hpp"
#include "vseg/voxel_fcm.hpp"

namespace vseg {

struct PipelineParams {
  // input
  int phantom_size = 0;           // 0: the phantom's default grid
  double phantom_noise = 20;      // HU
  std::string truth;              // a label volume on the input's grid to score against (non-phantom input)
  std::uint64_t seed = 1;
  // Intensity parameters. diffusion_kappa, midlevel_min_contrast, susan_t and segment.merge.rho
  // are stated in HU, the units of the CT tissue presets, whose windows span some 400 to 1350
  // HU; an input of other units (an MRI, a 0..1 phantom) needs them in its own. intensity_scale
  // is the factor by which they were multiplied (apply_intensity_scale), echoed in the report.
  double intensity_scale = 1;
  // preprocessing
  int diffusion_iterations = 5;
  double diffusion_kappa = 30;    // HU per mm
  // edges and corners
  std::string tissues = "bone,soft";
  std::vector<TissueWindow> windows;  // when not empty: these windows instead of `tissues`
  bool slivers_after_segmentation = true;  // remove_slivers_keeping_segmentation (false: against the image edges, before)
  bool edge_midlevel = true;      // edge points moved to the mid-level of their ramp (volume/edge_level.hpp)
  double midlevel_min_contrast = 20;  // HU: ramps of less contrast keep the detector's position (EdgeLevelParams)
  bool edge_smoothing = false;    // then onto the quadric of their neighbours (volume/edge_smoothing.hpp; opt-in)
  bool corner_refine = false;     // corners on a smooth patch of edge surface onto it (volume/corner_refine.hpp; opt-in)
  bool creases = false;           // crease points held by the mesher (volume/creases.hpp; opt-in, --creases)
  double susan_radius_mm = 4;
  double susan_t = 150;           // HU
  double susan_band_mm = 1;       // SUSAN evaluated within this distance of the edge voxels (susan_band); < 0: every voxel
  double susan_mask_spacing_mm = 1;  // SUSAN mask offsets on a lattice of about this (SusanParams::mask_spacing_mm)
  // control space (eq. 4.5, 5.1)
  double K = 0.8;
  double T_avg = 50;              // mm
  double L_min = 1.5;             // mm
  std::uint64_t max_vertices = 0;  // the mesher grows the mesh to this count; 0: the sizing field decides
  double depth_tolerance = 0;     // voxels; > 0: the mesher's depth refinement (MeshParams::depth_tolerance; opt-in)
  // > 0: eq. 4.5 on coarse cells of this size (SizingParams::coarse_cell_mm); 0: every voxel;
  // < 0 (default): auto_sizing_cell_mm, cells of L_min where the finest spacing is <= L_min / 2
  // (clinical 0.5 mm CT: eq. 4.5 20.0 -> 2.9 s at 512x512x216), every voxel otherwise (Cranium
  // at 0.96 mm, the head phantom at 1.22 mm: unchanged).
  double sizing_coarse_mm = -1;
  // mesh segmentation (§5.3); classes also sets the voxel FCM baseline's
  SegmentParams segment;
  // baselines
  double bone_iso = 300;          // HU
  std::size_t bone_faces = 50000;
  // outputs
  bool write_intermediates = false;  // also the intermediate volumes and points (input, filtered, edges, corners, sizing)
  int gzip_level = 1;                // .nii.gz outputs: zlib level (0 stored, 1 fast, 9 best)

  Json to_json() const;
};

// The intensity scale of an input whose edges come from `windows` (PipelineParams::windows):
// 1 when empty or when the first is a CT tissue preset (HU), else the first window's width /
// 1000 (the parameters' HU values read per 1000 units of the window of interest: a 0..1
// phantom with --window 0:1 gets SUSAN t 0.15 instead of 150, which no contrast of 1 reaches).
double auto_intensity_scale(const std::vector<TissueWindow>& windows);
// Multiplies the intensity parameters (PipelineParams::intensity_scale's list) by s > 0 and
// records s. Throws Error for s <= 0 or not finite.
void apply_intensity_scale(PipelineParams& p, double s);

// Throws Error when `dir` exists and is not a directory (before any work is done).
void check_output_dir(const std::string& dir);

// Where a run writes: OUTDIR (created), whether intermediate volumes are wanted and how
// volumes are compressed. The files of an earlier run in OUTDIR are removed first (issue 16:
// never a mix of old and new outputs): those its report.json lists under "outputs", or, for
// a report of a vseg run that has no such list, every name the pipeline writes. Other files
// stay. path() records each name asked for: written(), the "outputs" of this run's report.
class Outputs {
 public:
  Outputs(const std::string& dir, bool intermediates, int gzip_level = 1);
  std::string path(const std::string& name) const;
  const std::vector<std::string>& written() const { return written_; }
  bool intermediates() const { return intermediates_; }
  // A failed run: removes every file path() was asked for, and OUTDIR when this run created
  // it and it is empty now (issue 16: no half-written output).
  void discard() const noexcept;
  // OUTDIR/name (a .nii.gz) at the run's compression level, written from the volume's memory.
  template <class T>
  void volume(const std::string& name, const Volume<T>& v) const;

 private:
  std::string dir_;
  bool intermediates_;
  int gzip_level_;
  bool created_ = false;  // OUTDIR did not exist before
  mutable std::vector<std::string> written_;
};

// "none" (0), "fast" (1) or "best" (9): the zlib level of --compression; throws otherwise.
int parse_compression(const std::string& name);

struct InputStage {
  static constexpr const char* key = "volume";
  Volume<float> image;
  Volume<std::int32_t> truth;  // the phantom's labels (HeadLabel) or PipelineParams::truth; else empty
  bool truth_is_head = false;   // truth holds HeadLabel values (scored per CT tissue)
  std::string description;
  Json report() const;
  void write(const Outputs& out) const;  // input.nii.gz, truth_labels.nii.gz (intermediates)
};
// Throws naming `path` when the grid has fewer than 2 voxels along an axis (no 3-D box to mesh).
void require_solid_grid(const Grid& g, const std::string& path);
// "phantom:head" (p.phantom_size, p.phantom_noise, p.seed) or a volume file / DICOM directory
// (require_solid_grid).
InputStage load_input(const std::string& input, const PipelineParams& p);

struct FilterStage {
  Volume<float> filtered;
  void write(const Outputs& out) const;  // filtered.nii.gz (intermediates)
};
FilterStage filter_stage(const Volume<float>& image, const PipelineParams& p);

struct FeatureStage {
  CannyResult edges;
  EdgeLevelStats midlevel;               // PipelineParams::edge_midlevel
  EdgeSmoothingStats smoothing;          // PipelineParams::edge_smoothing
  SusanResult corners;
  CornerRefineStats corner_refine;       // PipelineParams::corner_refine
  CreaseStats creases;                   // PipelineParams::creases (the points: edges.creases)
  Json report() const;                   // merged into "image_stages"
  void write(const Outputs& out) const;  // edges.nii.gz, edges.xyz, corners.xyz (intermediates)
};
FeatureStage feature_stage(const Volume<float>& filtered, const PipelineParams& p);
// Throws Error naming `input` when the tissue windows found no edge in it (the mesher has
// nothing to adapt to; usually windows that do not suit the volume's intensities).
void require_edges(const FeatureStage& features, const std::string& input);

struct SizingStage {
  ControlSpace cs;  // h, edge_voxels, lfs and stats (edge_distance, medial, h_raw released)
  double coarse_cell_mm = 0;  // the cell eq. 4.5 ran on (0: every voxel)
  Json report() const;                   // merged into "image_stages"
  void write(const Outputs& out) const;  // sizing.nii.gz (intermediates)
};
SizingStage sizing_stage(const Volume<std::uint8_t>& edges, const PipelineParams& p);

struct InitialMeshStage {
  static constexpr const char* key = "initial_mesh";
  std::size_t from_corners = 0, from_edges = 0, from_box = 0;
  Triangulation tri;                          // what the adaptation starts from
  TetMesh mesh;
  QualitySummary min_dihedral, radius_ratio;  // over the tets: degrees, ratio
  Json report() const;
  void write(const Outputs& out) const;  // initial_mesh.vtu
};
InitialMeshStage initial_mesh_stage(const SizingStage& sizing, const FeatureStage& features, const PipelineParams& p);

struct AdaptedMeshStage {
  static constexpr const char* key = "adapted_mesh";
  MeshParams params;                          // what adapt_mesh ran with
  AdaptResult adapt;
  ImproveResult slivers;                      // the sliver removal after the loop (mesh/improve.hpp)
  std::string slivers_against = "image edges";  // the surfaces it kept (remove_slivers_keeping_segmentation)
  TetMesh mesh;                               // improved; with the quality cell arrays (min_dihedral, ...)
  QualitySummary min_dihedral;                // degrees, over the tets
  Json report() const;                        // the mesher's parameters, iterations, quality
  void write(const Outputs& out) const;       // adapted_mesh.vtu
};
// The mesher's parameters of a pipeline: its K, T_avg, L_min, max_vertices and
// depth_tolerance, the other MeshParams at their defaults.
MeshParams mesher_params(const PipelineParams& p);

// The mesher's adaptation loop (mesh/adapt.hpp, §5.2) from the initial triangulation, with
// mesher_params(p).
// sliver_removal false: the mesh the loop left (Delaunay); remove_slivers_keeping_segmentation
// removes the slivers after the classification.
AdaptedMeshStage adapted_mesh_stage(const InitialMeshStage& initial, const SizingStage& sizing,
                                    const FeatureStage& features, const PipelineParams& p, bool sliver_removal = true);

struct SegmentationStage {
  static constexpr const char* key = "segmentation";
  SegmentParams params;
  MeshSegmentation seg;
  TetMesh mesh;       // the adapted mesh with cell arrays label (1..R) and tissue; region = label
  Json scores = Json::array();  // per tissue (the phantom's truth): precision, recall, F
  Json truth_scores = Json::array();  // per label of a user's truth (--truth)
  Json report() const;
  void write(const Outputs& out) const;  // mesh.vtu, mesh.msh, labels.nii.gz, tissues.nii.gz, <tissue>.stl
  // mesh (with its cell arrays) and the scores from seg over `classified` (seg's tets).
  void finish(const TetMesh& classified, const InputStage& input);
};
// The adapted mesh classified over `image` (the filtered volume the edges came from); edges:
// the Canny mask, for SegmentParams::edge_tets_unclassified (none: that rule is off).
SegmentationStage segmentation_stage(const AdaptedMeshStage& adapted, const Volume<float>& image,
                                     const InputStage& input, const PipelineParams& p,
                                     const Volume<std::uint8_t>* edges = nullptr);

// The sliver removal after the classification (PipelineParams::slivers_after_segmentation):
// adapted.mesh (as the loop left it, adapted_mesh_stage(.., false)) is improved by
// remove_slivers_on_grid against the interfaces between its tissues (label_interface_points
// of s.seg.tet_tissue, with their triangles: their vertices slide on those triangles, within
// a tenth of a voxel of them, and every other vertex keeps its side),
// not against the image edges: the segmentation's boundary is then what the removal keeps,
// rather than edge surfaces the classification may not follow. The improved mesh's tets take
// the majority region of the classified label volume (relabel_segmentation); adapted (its
// mesh, quality and sliver report) and s (mesh, labels, tissues, surfaces, scores) describe
// the improved mesh afterwards. grid: the image grid.
void remove_slivers_keeping_segmentation(AdaptedMeshStage& adapted, SegmentationStage& s, const Grid& grid,
                                         const InputStage& input, const PipelineParams& p);

// The head phantom's labels as CT tissues (0 air and sinus air, 1 soft tissue, fat, CSF and
// brain, 2 cortical and cancellous bone), and P / R / F per tissue of `tissues` against them.
Volume<std::int32_t> head_truth_tissues(const Volume<std::int32_t>& truth);
Json tissue_scores(const Volume<std::int32_t>& tissues, const Volume<std::int32_t>& truth_tissues);
// A user's truth (any label numbers): our labels matched to the truth labels they overlap
// most (match_labels), then P / R / F per truth label.
Json truth_scores(const Volume<std::int32_t>& ours, const Volume<std::int32_t>& truth);

struct BoneSurfaceStage {
  static constexpr const char* key = "baseline_bone_surface";
  double iso_hu = 0;
  TriMesh surface;
  Json report() const;
  void write(const Outputs& out) const;  // bone_mc.stl
};
BoneSurfaceStage bone_surface_stage(const Volume<float>& image, const PipelineParams& p);

struct VoxelFcmStage {
  static constexpr const char* key = "baseline_voxel_fcm";
  VoxelFcmResult fcm;
  Json scores = Json::array();  // per truth label, when there is a truth
  Json tissue_scores = Json::array();  // per CT tissue (classes named by their centre's HU), with a truth
  Json report() const;
  void write(const Outputs& out) const;  // fcm_labels.nii.gz
};
// Each FCM class is named by the truth label it overlaps most; the F-measure is then per
// truth label (labels FCM never reaches score 0).
VoxelFcmStage voxel_fcm_stage(const Volume<float>& filtered, const InputStage& input, const PipelineParams& p);

// report.json's "image_stages": what the feature and sizing stages report, in one object.
Json image_stages_report(const FeatureStage& features, const SizingStage& sizing);

// {"name": seconds} of every stage finished since clear_stage_log().
Json stage_seconds();

}  // namespace vseg
