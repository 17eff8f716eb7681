// vseg mesh IN -o OUT.vtu|.msh|.mesh [options]: the image stages of `vseg run` (filter,
// tissue edges, SUSAN corners, sizing field), then the mesher's adaptation loop
// (mesh/adapt.hpp, thesis §5.2) and the sliver removal (mesh/improve.hpp). Writes the tet
// mesh (cell array min_dihedral and the other quality fields) and report.json beside it:
// the mesher's parameters, per-iteration statistics, per-stage times, the dihedral
// histogram.
//
// Mesher parameters: defaults < --config FILE (a JSON object of MeshParams keys) < options.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <string>

#include "cli.hpp"
#include "image_stage_options.hpp"
#include "mesh_param_options.hpp"
#include "core/error.hpp"
#include "core/file_util.hpp"
#include "core/report.hpp"
#include "delaunay/quality.hpp"
#include "io/mesh_io.hpp"
#include "io/volume_io.hpp"
#include "mesh/adapt.hpp"
#include "mesh/improve.hpp"
#include "mesh/mesher.hpp"
#include "mesh/labelled.hpp"
#include "volume/label_metrics.hpp"
#include "mesh/params.hpp"
#include "vseg/stages.hpp"

namespace vseg {
namespace {

// "dir/head.vtu" -> "dir/head" (the stem of the outputs written beside the mesh).
std::string stem_of(const std::string& out) {
  const std::string ext = file_extension(out);
  return out.substr(0, out.size() - ext.size());
}

// report.json's "quality": the min dihedral's extremes, the fractions of tets below 5..30
// degrees, and its histogram in 5-degree bins.
Json quality_report(const std::vector<double>& min_dihedral) {
  const QualitySummary qd = summarize(min_dihedral, {5, 10, 15, 20, 30});
  Json quality = Json::object();
  quality.set("min_dihedral_deg", qd.min);
  quality.set("median_min_dihedral_deg", qd.p50);
  Json below = Json::object();
  for (std::size_t i = 0; i < qd.thresholds.size(); ++i)
    below.set("below_" + std::to_string(int(qd.thresholds[i])) + "_deg",
              qd.count ? double(qd.below[i]) / double(qd.count) : 0.0);
  quality.set("fraction_of_tets_with_min_dihedral", below);
  Json histogram = Json::array();
  std::vector<unsigned long long> bins(18, 0);  // 5-degree bins of the min dihedral, 0..90
  for (double d : min_dihedral) ++bins[std::min<std::size_t>(17, std::size_t(std::max(0.0, d) / 5))];
  for (unsigned long long b : bins) histogram.push_back(b);
  quality.set("min_dihedral_histogram_5deg", histogram);
  return quality;
}

// Ends the report with the stage times and writes it as report.json beside the mesh.
std::string write_report_beside(const std::string& out, Json& report) {
  report.set("stage_seconds", stage_seconds());
  const std::string path = (std::filesystem::path(out).parent_path() / "report.json").string();
  write_file_atomic(path, report.dump(2) + "\n");
  return path;
}

// The summary lines of the growth to --max-vertices and of the --alpha_min guard.
void print_adaptation_notes(const AdaptResult& r, const MeshParams& mp) {
  if (r.growth.target > 0)
    std::printf("  growth      target %llu vertices: the adaptation reached %zu (sizing field x %.4g, %zu trial(s), %s)\n",
                (unsigned long long)r.growth.target, r.tri.num_inserted(), r.growth.scale, r.growth.trials.size(),
                r.stop.c_str());
  if (mp.alpha_min > 0) {
    std::size_t rejected = 0;
    for (const AdaptIteration& it : r.iterations) rejected += it.split_rejected_alpha_min + it.refine_rejected_alpha_min;
    std::printf("  alpha_min   %zu new point(s) dropped (a new tet below %g deg)\n", rejected, mp.alpha_min);
  }
}

// --labels: the input is a label image (phantom:head: its ground truth), meshed by
// mesh_labels; writes the labelled mesh, <stem>_labels.nii.gz and <stem>_label<N>.stl.
int run_labelled(const std::string& in, const std::string& out, const PipelineParams& pp, const MeshParams& mp,
                 int threads) {
  Volume<std::int32_t> labels;
  std::string description = in;
  {
    StageTimer t("input");
    if (in.rfind("phantom:", 0) == 0) {
      InputStage s = load_input(in, pp);
      labels = std::move(s.truth);
      description = s.description + " (its labels)";
    } else {
      labels = convert_volume<std::int32_t>(read_volume(in));
      require_solid_grid(labels.grid(), in);
    }
  }
  const LabelledMesh m = mesh_labels(labels, mp, threads);
  TetMesh mesh = m.mesh;
  const TetMeshQuality q = tet_mesh_quality(mesh);
  add_quality_fields(mesh, q);
  const std::string stem = stem_of(out);
  {
    StageTimer t("write mesh, labels and surfaces");
    MeshWriteOptions wo;
    wo.region_name = "label";  // VTU/VTK cell array; MSH physical groups and MEDIT references carry the same tags
    write_tet_mesh(out, mesh, wo);
    write_volume(stem + "_labels.nii.gz", m.rasterised);
    for (const RegionSurface& s : m.surfaces) write_tri_mesh(stem + "_label" + std::to_string(s.label) + ".stl", s.mesh);
  }
  Json report = Json::object();
  report.set("input", in);
  report.set("mode", "labels");
  report.set("mesh_parameters", mp.to_json());
  report.set("adaptation", m.adapt.report());
  report.set("sliver_removal", m.slivers.report());
  report.set("mesher_rounds", m.mesher_rounds);
  report.set("tets_labelled_by_nearest_voxel", (unsigned long long)m.tets_from_nearest);
  Json scores = Json::array();
  double weighted = 0, total = 0;
  for (const LabelScore& s : label_scores(m.rasterised, labels)) {
    Json row = Json::object();
    row.set("label", s.label);
    row.set("precision", s.precision);
    row.set("recall", s.recall);
    row.set("f_measure", s.f_measure);
    scores.push_back(row);
    weighted += s.f_measure * double(s.in_b);
    total += double(s.in_b);
  }
  report.set("labels_vs_input", scores);
  report.set("voxel_weighted_f_measure", total > 0 ? weighted / total : 0.0);
  const Json quality = quality_report(q.min_dihedral);
  report.set("quality", quality);
  write_report_beside(out, report);
  std::printf("vseg mesh --labels: %s\n", description.c_str());
  std::printf("  adapted     %zu vertices, %zu tets, %zu region surface(s)\n", mesh.num_points(), mesh.num_tets(),
              m.surfaces.size());
  print_adaptation_notes(m.adapt, mp);
  std::printf("  labels      voxel-weighted F-measure %.4f against the input\n", total > 0 ? weighted / total : 0.0);
  std::printf("  quality     min dihedral %.2f deg, median %.2f deg\n", quality.at("min_dihedral_deg").as_number(),
              quality.at("median_min_dihedral_deg").as_number());
  return 0;
}

int mesh_image(const std::string& in, const std::string& out, const PipelineParams& pp, const MeshParams& mp, int threads);

int run_mesh(cli::Args& a) {
  const std::string in = a.positional("IN");
  const std::string out = a.take_string("--output");
  if (!is_tet_mesh_path(out)) fail(out, "not a tet mesh output (.vtu .vtk .msh .mesh .node .ele)");
  const std::filesystem::path parent = std::filesystem::path(out).parent_path();
  if (!parent.empty() && !std::filesystem::is_directory(parent)) fail(out, "output directory does not exist");
  PipelineParams pp;
  pp.phantom_size = int(a.take_int("--size"));
  pp.phantom_noise = a.take_double("--noise");
  pp.windows = cli::take_edge_options(a);  // --tissue / --window / --sigma / --low / --high
  pp.edge_midlevel = !a.take_flag("--detector-positions");
  pp.edge_smoothing = a.take_flag("--edge-smoothing");
  pp.corner_refine = a.take_flag("--corner-refine");
  pp.creases = a.take_flag("--creases");
  apply_intensity_scale(pp, cli::take_intensity_scale(a, pp.windows));
  const int threads = int(a.take_int("--threads", 0));
  const bool labelled = a.take_flag("--labels");
  MeshParams mp;
  if (auto cfg = a.take("--config")) mp = MeshParams::from_json(Json::parse(read_file_text(*cfg), *cfg), *cfg);
  cli::take_mesh_params(a, mp);
  a.finish();
  pp.K = mp.K;
  pp.T_avg = mp.T_avg;
  pp.L_min = mp.L_min;
  clear_stage_log();
  return cli::naming_input(in, [&] { return labelled ? run_labelled(in, out, pp, mp, threads) : mesh_image(in, out, pp, mp, threads); });
}

// vseg mesh on an image (not --labels): image stages, mesher, outputs.
int mesh_image(const std::string& in, const std::string& out, const PipelineParams& pp, const MeshParams& mp, int threads) {
  const InputStage input = load_input(in, pp);
  const FilterStage filtered = filter_stage(input.image, pp);
  const FeatureStage features = feature_stage(filtered.filtered, pp);
  require_edges(features, in);
  const SizingStage sizing = sizing_stage(features.edges.edges, pp);
  MesherResult m = run_mesher(nullptr, input.image.grid(), sizing.cs.h, features.edges, features.corners.corners, mp,
                              threads);
  const AdaptResult& r = m.adapt;
  const ImproveResult& slivers = m.slivers;
  TetMesh& mesh = m.mesh;
  const TetMeshQuality q = tet_mesh_quality(mesh);
  add_quality_fields(mesh, q);
  {
    StageTimer t("write mesh");
    write_tet_mesh(out, mesh);
  }

  Json report = Json::object();
  report.set("input", in);
  report.set("image_parameters", pp.to_json());
  report.set(InputStage::key, input.report());
  report.set("mesh_parameters", mp.to_json());
  report.set("image_stages", image_stages_report(features, sizing));
  report.set("adaptation", r.report());
  report.set("sliver_removal", slivers.report());
  report.set("mesher_rounds", m.rounds);
  const Json quality = quality_report(q.min_dihedral);
  report.set("quality", quality);
  const std::string report_path = write_report_beside(out, report);

  std::printf("vseg mesh: %s\n", input.description.c_str());
  std::printf("  initial     %zu vertices\n", r.initial_vertices);
  std::printf("  adapted     %zu vertices, %zu tets in %zu iteration(s) (%s)\n", mesh.num_points(), mesh.num_tets(),
              r.iterations.size(), r.stop.c_str());
  print_adaptation_notes(r, mp);
  std::printf("  quality     min dihedral %.2f deg, median %.2f deg\n", quality.at("min_dihedral_deg").as_number(),
              quality.at("median_min_dihedral_deg").as_number());
  std::printf("  wrote       %s and %s\n", out.c_str(), report_path.c_str());
  return 0;
}

std::vector<cli::Option> mesh_options() {
  const PipelineParams pp{};
  const MeshParams mp{};
  std::vector<cli::Option> o = {
      cli::required("-o, --output", "FILE", "the tet mesh: .vtu .vtk .msh .mesh, or .node/.ele (TetGen)"),
      cli::option("--size", "N", cli::num(pp.phantom_size), "phantom input: N^3 voxels (0 = the phantom's default grid)"),
      cli::option("--noise", "HU", cli::num(pp.phantom_noise), "phantom input: Gaussian noise sigma"),
      cli::described("--threads", "N", "all threads", "OpenMP threads (the mesh is the same for any count)"),
      cli::flag("--labels", "IN is a label image (phantom:head: its labels): mesh the label interfaces, label the "
                            "tets by majority (Fig. 6.6); also writes <stem>_labels.nii.gz and <stem>_label<N>.stl"),
      cli::described("--config", "FILE", "none", "JSON object of mesher parameters (the keys of report.json's mesh_parameters)"),
  };
  for (cli::Option& e : cli::edge_options()) o.push_back(e);
  o.push_back(cli::flag("--detector-positions", cli::kDetectorPositionsHelp));
  o.push_back(cli::flag("--edge-smoothing", cli::kEdgeSmoothingHelp));
  o.push_back(cli::flag("--corner-refine", cli::kCornerRefineHelp));
  o.push_back(cli::flag("--creases", cli::kCreasesHelp));
  o.push_back(cli::intensity_scale_option());
  for (cli::Option& e : cli::mesh_param_options(mp)) o.push_back(e);
  return o;
}

cli::Registrar reg_mesh{{
    .name = "mesh",
    .stage = cli::Stage::pipeline,
    .rank = 2,
    .usage = "IN",
    .summary = "the mesher: a tet mesh of the image box adapted to its edges and corners (§5.2); report.json beside it",
    .options = mesh_options(),
    .run = run_mesh,
    .details = {"IN: a volume file, a DICOM directory or phantom:head. Mesher parameters: defaults, then --config,",
                "then the options below."},
}};

}  // namespace
}  // namespace vseg
