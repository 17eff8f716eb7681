#include "vseg/stages.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <type_traits>
#include <variant>
#ifdef __GLIBC__
#include <malloc.h>  // malloc_trim (sizing_stage)
#endif

#include "core/error.hpp"
#include "core/file_util.hpp"
#include "core/report.hpp"
#include "delaunay/triangulation.hpp"
#include "io/mesh_io.hpp"
#include "io/nifti.hpp"
#include "io/volume_io.hpp"
#include "mesh/region_surface.hpp"
#include "mesh/tet_adjacency.hpp"
#include "surface/decimate.hpp"
#include "surface/marching_cubes.hpp"
#include "surface/mesh_topology.hpp"
#include "surface/smoothing.hpp"
#include "volume/diffusion.hpp"
#include "volume/label_metrics.hpp"
#include "volume/phantom_head.hpp"
#include "volume/tissue_edges.hpp"

namespace vseg {

Json PipelineParams::to_json() const {
  Json j = Json::object();
  j.set("K", K);
  j.set("T_avg_mm", T_avg);
  j.set("L_min_mm", L_min);
  if (!truth.empty()) j.set("truth", truth);
  j.set("max_vertices", (unsigned long long)max_vertices);
  j.set("sizing_coarse_mm", sizing_coarse_mm);
  j.set("intensity_scale", intensity_scale);
  j.set("diffusion_iterations", diffusion_iterations);
  j.set("diffusion_kappa", diffusion_kappa);
  if (windows.empty()) {
    j.set("tissues", tissues);
  } else {
    Json w = Json::array();
    for (const TissueWindow& t : windows) {
      Json row = Json::object();
      row.set("name", t.name);
      row.set("window", Json::array({t.window.lo, t.window.hi, t.window.gamma}));
      row.set("canny_sigma_mm", t.canny.sigma_mm);
      row.set("canny_low", t.canny.low);
      row.set("canny_high", t.canny.high);
      w.push_back(row);
    }
    j.set("windows", w);
  }
  j.set("edge_midlevel", edge_midlevel);
  j.set("corner_refine", corner_refine);
  j.set("creases", creases);
  j.set("depth_tolerance", depth_tolerance);
  j.set("edge_smoothing", edge_smoothing);
  j.set("slivers_after_segmentation", slivers_after_segmentation);
  j.set("susan_radius_mm", susan_radius_mm);
  j.set("susan_t", susan_t);
  j.set("midlevel_min_contrast", midlevel_min_contrast);
  j.set("susan_band_mm", susan_band_mm);
  j.set("susan_mask_spacing_mm", susan_mask_spacing_mm);
  j.set("bone_iso_hu", bone_iso);
  j.set("bone_faces", (unsigned long long)bone_faces);
  j.set("write_intermediates", write_intermediates);
  j.set("gzip_level", gzip_level);
  j.set("segmentation", segment.to_json());
  j.set("seed", (unsigned long long)seed);
  return j;
}

void check_output_dir(const std::string& dir) {
  std::error_code ec;
  if (std::filesystem::exists(dir, ec) && !std::filesystem::is_directory(dir, ec)) fail(dir, "exists and is not a directory");
}

namespace {

// The names an earlier run left in dir (see Outputs): its report's "outputs", or every name
// the pipeline writes when the report is a vseg run's without that list; none otherwise.
std::vector<std::string> earlier_outputs(const std::filesystem::path& dir) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path report = dir / "report.json";
  if (!fs::is_regular_file(report, ec)) return {};
  Json j;
  try {
    const std::vector<std::uint8_t> b = read_file_bytes(report.string());
    j = Json::parse(std::string(b.begin(), b.end()), report.string());
  } catch (const Error&) {
    return {};  // not a report of ours: nothing is known to be stale
  }
  std::vector<std::string> names;
  if (!j.is_object()) return names;
  if (const Json* outs = j.find("outputs"); outs && outs->is_array()) {
    for (const Json& o : outs->items())
      if (o.is_string()) names.push_back(o.as_string());
  } else if (j.contains("stage_seconds")) {
    names = {"input.nii.gz",     "truth_labels.nii.gz", "filtered.nii.gz", "edges.nii.gz",      "edges.xyz",
             "corners.xyz",      "sizing.nii.gz",       "initial_mesh.vtu", "adapted_mesh.vtu", "mesh.vtu",
             "mesh.msh",         "labels.nii.gz",       "tissues.nii.gz",  "soft.stl",          "bone.stl",
             "bone_mc.stl",      "fcm_labels.nii.gz",   "report.json"};
    for (const fs::directory_entry& e : fs::directory_iterator(dir, ec)) {
      const std::string n = e.path().filename().string();
      if (n.rfind("region_", 0) == 0 && n.size() > 11 && n.compare(n.size() - 4, 4, ".stl") == 0) names.push_back(n);
    }
  }
  // Plain names in dir only: a list naming "../x" or "a/b" removes nothing there.
  std::vector<std::string> plain;
  for (const std::string& n : names)
    if (!n.empty() && n != "." && n != ".." && n.find('/') == std::string::npos) plain.push_back(n);
  return plain;
}

}  // namespace

Outputs::Outputs(const std::string& dir, bool intermediates, int gzip_level)
    : dir_(dir), intermediates_(intermediates), gzip_level_(gzip_level) {
  std::error_code ec;
  created_ = !std::filesystem::exists(dir_, ec);
  std::filesystem::create_directories(dir_, ec);
  if (ec) fail(dir_, "cannot create output directory (" + ec.message() + ")");
  for (const std::string& n : earlier_outputs(dir_)) {
    const std::filesystem::path f = std::filesystem::path(dir_) / n;
    if (std::filesystem::is_regular_file(std::filesystem::symlink_status(f, ec))) std::filesystem::remove(f, ec);
  }
}

void Outputs::discard() const noexcept {
  std::error_code ec;
  for (const std::string& n : written_) std::filesystem::remove(std::filesystem::path(dir_) / n, ec);
  if (created_ && std::filesystem::is_empty(dir_, ec) && !ec) std::filesystem::remove(dir_, ec);
}

std::string Outputs::path(const std::string& name) const {
  if (std::find(written_.begin(), written_.end(), name) == written_.end()) written_.push_back(name);
  return (std::filesystem::path(dir_) / name).string();
}

template <class T>
void Outputs::volume(const std::string& name, const Volume<T>& v) const {
  NiftiWriteOptions o;
  o.gzip_level = gzip_level_;
  write_nifti(path(name), v, o);
}

int parse_compression(const std::string& name) {
  if (name == "none") return 0;
  if (name == "fast") return 1;
  if (name == "best") return 9;
  throw Error("--compression: expected fast, best or none, got '" + name + "'");
}

Json stage_seconds() {
  Json t = Json::object();
  for (const StageTime& s : stage_log()) t.set(s.name, s.seconds);
  return t;
}

// ---- input ------------------------------------------------------------------------------

void require_solid_grid(const Grid& g, const std::string& path) {
  if (g.nx() < 2 || g.ny() < 2 || g.nz() < 2)
    throw Error(path + ": a " + std::to_string(g.nx()) + " x " + std::to_string(g.ny()) + " x " + std::to_string(g.nz()) +
                " grid is flat: the mesher tessellates the 3-D box of the voxel centres and needs at least 2 voxels "
                "along each axis");
}

InputStage load_input(const std::string& input, const PipelineParams& p) {
  StageTimer t("input");
  InputStage in;
  if (input == "phantom:head") {
    HeadPhantomParams hp;
    if (p.phantom_size > 0) hp.dims = {p.phantom_size, p.phantom_size, p.phantom_size};
    hp.noise_sigma_hu = p.phantom_noise;
    hp.seed = p.seed;
    HeadPhantom h = make_head_phantom(hp);
    in.image = std::move(h.hu);
    in.truth = convert_volume<std::int32_t>(h.labels);
    in.truth_is_head = true;
    in.description = "built-in CT head phantom";
    return in;
  }
  if (input.rfind("phantom:", 0) == 0)
    throw Error(input + ": unknown phantom (the pipeline runs on phantom:head or a volume file)");
  {
    const AnyVolume any = read_volume(input);
    // Every stage computes in float32: a NaN, infinite or out-of-range voxel is refused here,
    // by name, instead of surfacing as a clustering error far downstream.
    require_float_range(any, input);
    require_solid_grid(grid_of(any), input);
    in.image = convert_volume<float>(any);
  }
  in.description = input;
  if (!p.truth.empty()) {
    in.truth = convert_volume<std::int32_t>(read_volume(p.truth));
    if (in.truth.grid().dims != in.image.grid().dims)
      throw Error(p.truth + ": the truth's grid (" + std::to_string(in.truth.nx()) + " x " + std::to_string(in.truth.ny()) +
                  " x " + std::to_string(in.truth.nz()) + ") differs from the input's");
  }
  return in;
}

Json InputStage::report() const {
  const Grid& g = image.grid();
  Json j = Json::object();
  j.set("description", description);
  j.set("dims", Json::array({g.dims[0], g.dims[1], g.dims[2]}));
  j.set("spacing_mm", Json::array({g.spacing.x, g.spacing.y, g.spacing.z}));
  return j;
}

void InputStage::write(const Outputs& out) const {
  if (!out.intermediates()) return;
  StageTimer t("write input");
  out.volume("input.nii.gz", image);
  if (truth_is_head) out.volume("truth_labels.nii.gz", convert_volume<std::uint8_t>(truth));
}

// ---- image stages -----------------------------------------------------------------------

FilterStage filter_stage(const Volume<float>& image, const PipelineParams& p) {
  StageTimer t("anisotropic diffusion");
  DiffusionParams dp;
  dp.iterations = p.diffusion_iterations;
  dp.kappa = p.diffusion_kappa;
  return {anisotropic_diffusion(image, dp)};
}

void FilterStage::write(const Outputs& out) const {
  if (!out.intermediates()) return;
  StageTimer t("write filtered");
  out.volume("filtered.nii.gz", filtered);
}

double auto_intensity_scale(const std::vector<TissueWindow>& windows) {
  if (windows.empty()) return 1;
  const TissueWindow& w = windows[0];
  if (w.name == "soft" || w.name == "bone") {  // a CT preset (--tissue): HU
    const IntensityWindow preset = tissue_preset(w.name).window;
    if (preset.lo == w.window.lo && preset.hi == w.window.hi) return 1;
  }
  const double width = std::fabs(w.window.hi - w.window.lo);
  return width > 0 ? width / 1000.0 : 1;
}

void apply_intensity_scale(PipelineParams& p, double s) {
  if (!(s > 0) || !std::isfinite(s)) throw Error("intensity scale: must be a number > 0");
  p.diffusion_kappa *= s;
  p.susan_t *= s;
  p.midlevel_min_contrast *= s;
  p.segment.merge.rho *= s;
  p.intensity_scale *= s;
}

FeatureStage feature_stage(const Volume<float>& filtered, const PipelineParams& p) {
  FeatureStage f;
  {
    StageTimer t("tissue edges");
    f.edges = tissue_edges(filtered, p.windows.empty() ? tissue_presets(p.tissues) : p.windows);
  }
  if (p.edge_midlevel) {
    StageTimer t("edge mid-level");
    EdgeLevelParams ep;
    ep.min_contrast = p.midlevel_min_contrast;
    f.midlevel = relocate_edges_to_midlevel(f.edges, filtered, ep);
  }
  if (p.edge_smoothing) {
    StageTimer t("edge smoothing");
    f.smoothing = smooth_edge_points(f.edges);
  }
  {
    StageTimer t("susan corners");
    SusanParams sp;
    sp.radius_mm = p.susan_radius_mm;
    sp.t = p.susan_t;
    sp.mask_spacing_mm = std::min(p.susan_mask_spacing_mm, p.susan_radius_mm);
    sp.with_response = false;  // not needed downstream: no response volume, the shape test on demand
    if (p.susan_band_mm >= 0) {
      const Volume<std::uint8_t> band = susan_band(f.edges.edges, p.susan_band_mm);
      f.corners = susan_3d(filtered, sp, &band);
    } else {
      f.corners = susan_3d(filtered, sp);
    }
  }
  if (p.corner_refine) {
    StageTimer t("corner refinement");
    f.corner_refine = refine_corners(f.corners.corners, f.edges, filtered.grid());
  }
  if (p.creases) {
    StageTimer t("crease points");
    f.edges.creases = crease_points(f.edges, filtered.grid(), {}, &f.creases);
  }
  return f;
}

namespace {
// The counts of a stage that moves points (edge mid-level, corner refinement, edge smoothing).
Json moved_and_kept(std::size_t moved, std::size_t kept) {
  Json m = Json::object();
  m.set("moved", (unsigned long long)moved);
  m.set("kept", (unsigned long long)kept);
  return m;
}
}  // namespace

Json FeatureStage::report() const {
  Json j = Json::object();
  j.set("edge_voxels", (unsigned long long)edges.voxel.size());
  if (midlevel.moved + midlevel.kept) {
    Json m = moved_and_kept(midlevel.moved, midlevel.kept);
    m.set("by_column_rule", (unsigned long long)midlevel.by_column);
    m.set("mean_shift_mm", midlevel.mean_shift_mm);
    m.set("mean_signed_shift_mm", midlevel.mean_signed_shift_mm);
    j.set("edge_midlevel", m);
  }
  if (creases.edge_points) j.set("crease_points", (unsigned long long)creases.points);
  if (corner_refine.moved + corner_refine.kept) {
    Json m = moved_and_kept(corner_refine.moved, corner_refine.kept);
    m.set("mean_move_mm", corner_refine.mean_move_mm);
    j.set("corner_refine", m);
  }
  if (smoothing.moved + smoothing.kept) {
    Json m = moved_and_kept(smoothing.moved, smoothing.kept);
    m.set("mean_shift_mm", smoothing.mean_shift_mm);
    j.set("edge_smoothing", m);
  }
  j.set("corners", (unsigned long long)corners.corners.size());
  return j;
}

void FeatureStage::write(const Outputs& out) const {
  if (!out.intermediates()) return;
  StageTimer t("write edges and corners");
  out.volume("edges.nii.gz", edges.edges);
  write_points_xyz(out.path("edges.xyz"), edges.position);
  write_points_xyz(out.path("corners.xyz"), corners.corners);
}

SizingStage sizing_stage(const Volume<std::uint8_t>& edges, const PipelineParams& p) {
  StageTimer t("sizing field");
#ifdef __GLIBC__
  // The stage's buffers come on top of what is resident: first give back the heap memory
  // that earlier stages freed and malloc still holds (issue 19, the peak of a clinical-size run).
  malloc_trim(0);
#endif
  SizingParams sp;
  sp.K = p.K;
  sp.T_avg = p.T_avg;
  sp.L_min = p.L_min;
  sp.coarse_cell_mm = p.sizing_coarse_mm < 0 ? auto_sizing_cell_mm(edges.grid(), p.L_min) : p.sizing_coarse_mm;
  sp.keep_intermediates = false;  // only h goes on (the mesher's control space)
  SizingStage s{control_space(edges, sp)};
  s.coarse_cell_mm = sp.coarse_cell_mm;
  return s;
}

Json SizingStage::report() const {
  double lo = 1e300, hi = 0, sum = 0;
  for (float v : cs.h.data) lo = std::min(lo, double(v)), hi = std::max(hi, double(v)), sum += v;
  Json j = Json::object();
  j.set("sizing_min_mm", lo);
  j.set("sizing_max_mm", hi);
  j.set("sizing_mean_mm", sum / double(cs.h.data.size()));
  j.set("sizing_coarse_cell_mm", coarse_cell_mm);
  return j;
}

void SizingStage::write(const Outputs& out) const {
  if (!out.intermediates()) return;
  StageTimer t("write sizing");
  out.volume("sizing.nii.gz", cs.h);
}

Json image_stages_report(const FeatureStage& features, const SizingStage& sizing) {
  Json j = features.report();
  const Json s = sizing.report();
  for (const auto& [k, v] : s.members()) j.set(k, v);
  return j;
}

// ---- initial mesh -----------------------------------------------------------------------

InitialMeshStage initial_mesh_stage(const SizingStage& sizing, const FeatureStage& features, const PipelineParams& p) {
  InitialMeshStage m;
  InitialMesh initial = initial_mesh(sizing.cs.h, features.edges, features.corners.corners, p.L_min);
  m.from_corners = initial.from_corners;
  m.from_edges = initial.from_edges;
  m.from_box = initial.from_box;
  m.tri = std::move(initial.tri);
  StageTimer t("initial mesh quality");
  m.mesh = m.tri.to_tet_mesh();
  const TetMeshQuality q = tet_mesh_quality(m.mesh);
  m.min_dihedral = summarize(q.min_dihedral);
  m.radius_ratio = summarize(q.radius_ratio);
  return m;
}

Json InitialMeshStage::report() const {
  Json j = Json::object();
  j.set("candidate_points", (unsigned long long)(from_corners + from_edges + from_box));
  j.set("from_corners", (unsigned long long)from_corners);
  j.set("from_edges", (unsigned long long)from_edges);
  j.set("from_box", (unsigned long long)from_box);
  j.set("vertices", (unsigned long long)mesh.num_points());
  j.set("tets", (unsigned long long)mesh.num_tets());
  j.set("min_dihedral_deg", min_dihedral.min);
  j.set("median_min_dihedral_deg", min_dihedral.p50);
  j.set("mean_radius_ratio", radius_ratio.mean);
  return j;
}

void InitialMeshStage::write(const Outputs& out) const {
  StageTimer t("write initial mesh");
  write_tet_mesh(out.path("initial_mesh.vtu"), mesh);
}

MeshParams mesher_params(const PipelineParams& p) {
  MeshParams m;
  m.K = p.K;
  m.T_avg = p.T_avg;
  m.L_min = p.L_min;
  m.max_vertices = p.max_vertices;
  m.depth_tolerance = p.depth_tolerance;
  return m;
}

AdaptedMeshStage adapted_mesh_stage(const InitialMeshStage& initial, const SizingStage& sizing,
                                    const FeatureStage& features, const PipelineParams& p, bool sliver_removal) {
  AdaptedMeshStage m;
  m.params = mesher_params(p);
  MesherResult r = run_mesher(&initial.tri, sizing.cs.h.grid(), sizing.cs.h, features.edges, features.corners.corners,
                              m.params, 0, sliver_removal);
  if (!sliver_removal) m.slivers_against = "none yet";
  m.adapt = std::move(r.adapt);
  m.slivers = std::move(r.slivers);
  m.mesh = std::move(r.mesh);
  const TetMeshQuality q = tet_mesh_quality(m.mesh);
  add_quality_fields(m.mesh, q);
  m.min_dihedral = summarize(q.min_dihedral, {10, 20, 30});
  return m;
}

Json AdaptedMeshStage::report() const {
  Json j = adapt.report();
  j.set("mesh_parameters", params.to_json());
  j.set("sliver_removal", slivers.report());
  j.set("sliver_removal_surfaces", slivers_against);
  j.set("min_dihedral_deg", min_dihedral.min);
  j.set("median_min_dihedral_deg", min_dihedral.p50);
  const double n = double(std::max<std::size_t>(1, min_dihedral.count));
  j.set("fraction_below_10_deg", double(min_dihedral.below[0]) / n);
  j.set("fraction_below_30_deg", double(min_dihedral.below[2]) / n);
  return j;
}

void AdaptedMeshStage::write(const Outputs& out) const {
  StageTimer t("write adapted mesh");
  write_tet_mesh(out.path("adapted_mesh.vtu"), mesh);
}

void require_edges(const FeatureStage& features, const std::string& input) {
  if (features.edges.position.size() == 0)
    throw Error(input + ": no image edges found with these tissue windows (check --tissue / --window against the "
                        "volume's intensity range)");
}

// ---- mesh segmentation --------------------------------------------------------------------

Volume<std::int32_t> head_truth_tissues(const Volume<std::int32_t>& truth) {
  Volume<std::int32_t> t(truth.grid());
  for (std::size_t i = 0; i < t.data.size(); ++i) {
    const HeadLabel l = HeadLabel(truth.data[i]);
    t.data[i] = l == HeadLabel::air || l == HeadLabel::sinus                   ? kTissueAir
                : l == HeadLabel::cortical || l == HeadLabel::diploe           ? kTissueBone
                                                                               : kTissueSoft;
  }
  return t;
}

Json tissue_scores(const Volume<std::int32_t>& tissues, const Volume<std::int32_t>& truth_tissues) {
  Json rows = Json::array();
  for (const LabelScore& s : label_scores(tissues, truth_tissues)) {
    if (s.label < kTissueAir || s.label > kTissueBone) continue;
    Json row = Json::object();
    row.set("tissue", ct_tissue_name(s.label));
    row.set("precision", s.precision);
    row.set("recall", s.recall);
    row.set("f_measure", s.f_measure);
    rows.push_back(row);
  }
  return rows;
}

Json truth_scores(const Volume<std::int32_t>& ours, const Volume<std::int32_t>& truth) {
  Json rows = Json::array();
  for (const LabelScore& s : label_scores(match_labels(ours, truth), truth)) {
    if (s.in_b == 0) continue;  // a label only ours has (matched to no truth label)
    Json row = Json::object();
    row.set("label", s.label);
    row.set("precision", s.precision);
    row.set("recall", s.recall);
    row.set("f_measure", s.f_measure);
    rows.push_back(row);
  }
  return rows;
}

SegmentationStage segmentation_stage(const AdaptedMeshStage& adapted, const Volume<float>& image,
                                     const InputStage& input, const PipelineParams& p,
                                     const Volume<std::uint8_t>* edges) {
  StageTimer timer("mesh segmentation");
  SegmentationStage s;
  s.params = p.segment;
  s.params.classify.seed = p.seed;
  s.seg = segment_mesh(adapted.mesh, image, s.params, edges);
  s.finish(adapted.mesh, input);
  return s;
}

void SegmentationStage::finish(const TetMesh& classified, const InputStage& input) {
  SegmentationStage& s = *this;
  const Volume<std::int32_t>& truth = input.truth;
  s.mesh = TetMesh();
  s.mesh.points = classified.points;
  s.mesh.tet = classified.tet;
  const std::size_t T = s.mesh.num_tets();
  s.mesh.region.resize(T);
  ScalarField label{"label", std::vector<double>(T)}, tissue{"tissue", std::vector<double>(T)};
  for (std::size_t t = 0; t < T; ++t) {
    s.mesh.region[t] = s.seg.regions.region[t] + 1;
    label.values[t] = double(s.mesh.region[t]);
    tissue.values[t] = double(s.seg.tet_tissue[t]);
  }
  s.mesh.cell_scalars = {std::move(label), std::move(tissue)};
  if (!truth.data.empty()) {
    if (input.truth_is_head && s.params.ct)
      s.scores = tissue_scores(s.seg.tissues, head_truth_tissues(truth));
    else if (!input.truth_is_head)
      s.truth_scores = vseg::truth_scores(s.params.ct ? s.seg.tissues : s.seg.labels, truth);
  }
}

void remove_slivers_keeping_segmentation(AdaptedMeshStage& adapted, SegmentationStage& s, const Grid& grid,
                                         const InputStage& input, const PipelineParams& p) {
  TetMesh mesh;
  mesh.points = std::move(adapted.mesh.points);
  mesh.tet = std::move(adapted.mesh.tet);
  adapted.mesh = TetMesh();
  LabelInterfacePoints iface;
  {
    const TetAdjacency adj = tet_adjacency(mesh);
    iface = label_interface_points(mesh, adj, s.seg.tet_tissue);
  }
  // The tets carry their tissue through the removal: no operation mixes tissues (improve.hpp).
  mesh.region.assign(s.seg.tet_tissue.begin(), s.seg.tet_tissue.end());
  adapted.slivers = remove_slivers_on_grid(mesh, grid, iface.points, p.max_vertices, &iface.surface);
  adapted.slivers_against = "tissue interfaces";
  {
    StageTimer t("relabel after sliver removal");
    relabel_segmentation(s.seg, mesh, grid, s.params);
    mesh.region.clear();
    s.finish(mesh, input);
  }
  adapted.mesh = std::move(mesh);
  const TetMeshQuality q = tet_mesh_quality(adapted.mesh);
  add_quality_fields(adapted.mesh, q);
  adapted.min_dihedral = summarize(q.min_dihedral, {10, 20, 30});
}

Json SegmentationStage::report() const {
  Json j = seg.report();
  j.set("parameters", params.to_json());
  if (!scores.items().empty()) j.set("tissue_scores", scores);
  if (!truth_scores.items().empty()) j.set("truth_scores", truth_scores);
  return j;
}

void SegmentationStage::write(const Outputs& out) const {
  StageTimer t("write segmentation");
  write_tet_mesh(out.path("mesh.vtu"), mesh);
  write_tet_mesh(out.path("mesh.msh"), mesh);
  if (seg.regions.num_regions() < 65536)
    out.volume("labels.nii.gz", convert_volume<std::uint16_t>(seg.labels));
  else
    out.volume("labels.nii.gz", seg.labels);
  out.volume("tissues.nii.gz", convert_volume<std::uint8_t>(seg.tissues));
  for (const TissueSurface& ts : seg.surfaces) write_tri_mesh(out.path(ts.name + ".stl"), ts.surface);
}

// ---- baselines --------------------------------------------------------------------------

BoneSurfaceStage bone_surface_stage(const Volume<float>& image, const PipelineParams& p) {
  StageTimer t("baseline mc+taubin+qem");
  BoneSurfaceStage b;
  b.iso_hu = p.bone_iso;
  b.surface = marching_cubes_closed(image, float(p.bone_iso));
  taubin_smooth(b.surface);
  DecimateParams dp;
  dp.target_faces = p.bone_faces;
  decimate_qem(b.surface, dp);
  return b;
}

Json BoneSurfaceStage::report() const {
  const TopologyReport topo = analyze_topology(surface);
  Json j = Json::object();
  j.set("iso_hu", iso_hu);
  j.set("faces", (unsigned long long)surface.num_faces());
  j.set("closed_manifold", topo.closed_manifold());
  j.set("components", (unsigned long long)topo.components);
  return j;
}

void BoneSurfaceStage::write(const Outputs& out) const { write_tri_mesh(out.path("bone_mc.stl"), surface); }

VoxelFcmStage voxel_fcm_stage(const Volume<float>& filtered, const InputStage& input, const PipelineParams& p) {
  StageTimer t("baseline voxel fcm");
  VoxelFcmStage f;
  cluster::FcmOptions fo;
  fo.seed = p.seed;
  f.fcm = voxel_fcm(filtered, p.segment.classify.classes, fo);
  const Volume<std::int32_t>& truth = input.truth;
  if (truth.data.empty()) return f;
  if (!input.truth_is_head) {
    f.scores = truth_scores(f.fcm.labels, truth);
    return f;
  }
  {
    // Classes named as the mesh segmentation names its regions: by the centre's HU.
    Volume<std::int32_t> tissue(filtered.grid());
    const SegmentParams& sp = p.segment;
    for (std::size_t i = 0; i < tissue.data.size(); ++i) {
      const double c = f.fcm.centers[std::size_t(f.fcm.labels.data[i] - 1)];  // labels are 1..K
      tissue.data[i] = c < sp.air_below_hu ? kTissueAir : c <= sp.bone_above_hu ? kTissueSoft : kTissueBone;
    }
    f.tissue_scores = tissue_scores(tissue, head_truth_tissues(truth));
  }
  const Volume<std::int32_t> matched = match_labels(f.fcm.labels, truth);
  for (const LabelScore& s : label_scores(matched, truth)) {
    Json row = Json::object();
    row.set("label", s.label);
    if (s.label >= 0 && s.label < kHeadLabelCount) row.set("name", head_label_name(HeadLabel(s.label)));
    row.set("precision", s.precision);
    row.set("recall", s.recall);
    row.set("f_measure", s.f_measure);
    f.scores.push_back(row);
  }
  return f;
}

Json VoxelFcmStage::report() const {
  Json j = Json::object();
  j.set("classes", int(fcm.centers.size()));
  j.set("iterations", fcm.iterations);
  Json centres = Json::array();
  for (double c : fcm.centers) centres.push_back(c);
  j.set("centres", centres);
  if (!scores.items().empty()) j.set("scores_vs_truth", scores);
  if (!tissue_scores.items().empty()) j.set("tissue_scores", tissue_scores);
  return j;
}

void VoxelFcmStage::write(const Outputs& out) const {
  StageTimer t("write voxel fcm");
  out.volume("fcm_labels.nii.gz", convert_volume<std::uint8_t>(fcm.labels));
}

}  // namespace vseg
