// vseg run IN -o OUTDIR [options]: the whole pipeline as far as it is built (see
// src/vseg/pipeline.hpp), with a short summary on stdout and OUTDIR/report.json.
#include <cmath>
#include <cstdio>

#include "cli.hpp"
#include "image_stage_options.hpp"
#include "mesh_param_options.hpp"
#include "core/error.hpp"
#include "vseg/pipeline.hpp"

namespace vseg {
namespace {

// The mesher's parameters vseg run takes (MeshParams' table: the same names, help and ranges
// as vseg mesh); the others stay at their defaults.
const std::vector<std::string> kRunMeshKeys = {"K", "T_avg", "L_min", "max_vertices", "depth_tolerance"};

int run_run(cli::Args& a) {
  std::string in = a.positional("IN");
  std::string out = a.take_string("--output");
  PipelineParams p;
  p.phantom_size = int(a.take_int("--size"));
  p.phantom_noise = a.take_double("--noise");
  p.truth = a.take_or("--truth", "");
  p.seed = std::uint64_t(a.take_int("--seed"));
  {
    MeshParams mp = mesher_params(p);
    cli::take_mesh_params(a, mp, kRunMeshKeys);
    p.K = mp.K;
    p.T_avg = mp.T_avg;
    p.L_min = mp.L_min;
    p.max_vertices = mp.max_vertices;
    p.depth_tolerance = mp.depth_tolerance;
  }
  p.sizing_coarse_mm = a.take_double("--sizing-coarse");
  if (!std::isfinite(p.sizing_coarse_mm)) throw Error("--sizing-coarse: must be a number");
  p.windows = cli::take_edge_options(a);  // --tissue / --window / --sigma / --low / --high
  p.edge_midlevel = !a.take_flag("--detector-positions");
  p.edge_smoothing = a.take_flag("--edge-smoothing");
  p.corner_refine = a.take_flag("--corner-refine");
  p.creases = a.take_flag("--creases");
  p.slivers_after_segmentation = !a.take_flag("--slivers-against-edges");
  p.bone_iso = a.take_double("--bone-iso");
  p.susan_band_mm = a.take_double("--susan-band");
  p.susan_mask_spacing_mm = a.take_double("--susan-mask-spacing");
  if (!(p.susan_mask_spacing_mm >= 0)) throw Error("--susan-mask-spacing: must be >= 0");
  SegmentParams& sp = p.segment;
  sp.classify.method = parse_tet_method(a.take_string("--method"));
  sp.classify.classes = int(a.take_int("--classes"));
  if (sp.classify.classes < 1 || sp.classify.classes > 64)
    throw Error("--classes: must be in 1..64, got " + std::to_string(sp.classify.classes));
  sp.classify.lambda = a.take_double("--lambda");
  if (!(sp.classify.lambda >= 0)) throw Error("--lambda: must be >= 0");
  sp.classify.similarity = parse_tet_similarity(a.take_string("--similarity"));
  sp.classify.rho = a.take_double("--cut-rho");
  sp.classify.use_std = a.take_flag("--std-feature");
  sp.mixed_unclassified = !a.take_flag("--classify-mixed");
  sp.edge_tets_unclassified = !a.take_flag("--classify-edge-tets");
  sp.texture.ring = a.take_flag("--ring-features");
  sp.texture.glcm = sp.texture.lbp = a.take_flag("--texture-features");
  sp.merge.rho = a.take_double("--rho");
  if (!(sp.merge.rho > 0)) throw Error("--rho: must be > 0");
  const long long regions = a.take_int("--regions");
  if (regions < 0) throw Error("--regions: must be >= 0");
  sp.merge.regions = std::size_t(regions);
  sp.merge.stop_ratio = a.take_double("--stop-ratio");
  sp.ct = !a.take_flag("--not-ct");
  sp.air_below_hu = a.take_double("--air-below");
  sp.bone_above_hu = a.take_double("--bone-above");
  if (sp.ct && !(sp.air_below_hu < sp.bone_above_hu))
    throw Error("--air-below (" + cli::num(sp.air_below_hu) + " HU) must be below --bone-above (" +
                cli::num(sp.bone_above_hu) + " HU)");
  sp.min_part_volume_mm3 = a.take_double("--min-part-volume");
  sp.min_region_mm3 = a.take_double("--min-region-volume");
  sp.min_part_fraction = a.take_double("--min-part-fraction");
  sp.spike_angle_deg = a.take_double("--spike-angle");
  if (!(sp.spike_angle_deg >= 0 && sp.spike_angle_deg < 360)) throw Error("--spike-angle: must be in [0, 360)");
  if (!(sp.min_part_fraction >= 0 && sp.min_part_fraction <= 1)) throw Error("--min-part-fraction: must be in 0..1");
  const long long app = a.take_int("--appendage-passes");
  if (app < 0 || app > 1000) throw Error("--appendage-passes: must be in 0..1000");
  sp.appendage_passes = int(app);
  sp.appendage_cone_sr = a.take_double("--appendage-cone");
  if (!(sp.appendage_cone_sr >= 0 && sp.appendage_cone_sr < 4 * M_PI)) throw Error("--appendage-cone: must be in [0, 4 pi)");
  sp.appendage_min_shift = a.take_double("--appendage-min-shift");
  if (!(sp.appendage_min_shift >= 0 && sp.appendage_min_shift <= 1)) throw Error("--appendage-min-shift: must be in 0..1");
  p.write_intermediates = a.take_flag("--write-intermediates");
  if (a.take_flag("--no-volumes") && p.write_intermediates)
    throw Error("--no-volumes and --write-intermediates contradict each other");
  p.gzip_level = parse_compression(a.take_string("--compression"));
  apply_intensity_scale(p, cli::take_intensity_scale(a, p.windows));  // after --rho
  a.finish();
  Json r = cli::naming_input(in, [&] { return run_pipeline(in, out, p); });
  const Json& v = r.at("volume");
  std::printf("vseg run: %s\n", v.at("description").as_string().c_str());
  std::printf("  volume        %g x %g x %g voxels, spacing %g x %g x %g mm\n", v.at("dims")[0].as_number(),
              v.at("dims")[1].as_number(), v.at("dims")[2].as_number(), v.at("spacing_mm")[0].as_number(),
              v.at("spacing_mm")[1].as_number(), v.at("spacing_mm")[2].as_number());
  const Json& im = r.at("image_stages");
  std::printf("  edges         %g edge voxels, %g corners, sizing %.2f..%.2f mm\n", im.at("edge_voxels").as_number(),
              im.at("corners").as_number(), im.at("sizing_min_mm").as_number(), im.at("sizing_max_mm").as_number());
  const Json& m = r.at("initial_mesh");
  std::printf("  initial mesh  %g vertices, %g tets, min dihedral %.2f deg\n", m.at("vertices").as_number(),
              m.at("tets").as_number(), m.at("min_dihedral_deg").as_number());
  const Json& am = r.at("adapted_mesh");
  const Json& sr = am.at("sliver_removal");
  std::printf("  adapted mesh  %g vertices, %g tets in %g iteration(s); after sliver removal %g vertices, %g tets,\n"
              "                min dihedral %.1f deg, %.2f%% of tets below 30 deg\n",
              am.at("vertices").as_number(), am.at("tets").as_number(), double(am.at("iterations").size()),
              sr.at("vertices").as_number(), sr.at("tets").as_number(), am.at("min_dihedral_deg").as_number(),
              100 * am.at("fraction_below_30_deg").as_number());
  const Json& sg = r.at("segmentation");
  std::printf("  segmentation  %s, %g classes, %g regions (%s)", sg.at("parameters").at("classification").at("method").as_string().c_str(),
              sg.at("parameters").at("classification").at("classes").as_number(),
              sg.at("merging").at("regions").as_number(), sg.at("merging").at("stop").as_string().c_str());
  if (const Json* ts = sg.find("tissue_scores")) {
    std::printf("; F vs truth:");
    for (const Json& row : ts->items())
      std::printf(" %s %.3f", row.at("tissue").as_string().c_str(), row.at("f_measure").as_number());
  }
  if (const Json* ts = sg.find("truth_scores")) {
    std::printf("; F vs --truth:");
    for (const Json& row : ts->items())
      std::printf(" %g: %.3f", row.at("label").as_number(), row.at("f_measure").as_number());
  }
  std::printf("\n");
  for (const Json& sf : sg.at("surfaces").items())
    std::printf("  %-13s %g faces, %g component(s), %s\n", (sf.at("tissue").as_string() + ".stl").c_str(),
                sf.at("faces").as_number(), sf.at("components").as_number(),
                sf.at("closed_manifold").as_bool() ? "closed 2-manifold" : "NOT closed");
  const Json& b = r.at("baseline_bone_surface");
  std::printf("  bone MC       %g faces, %s, %g component(s)\n", b.at("faces").as_number(),
              b.at("closed_manifold").as_bool() ? "closed 2-manifold" : "NOT closed", b.at("components").as_number());
  const Json& f = r.at("baseline_voxel_fcm");
  if (const Json* s = f.find("tissue_scores")) {
    std::printf("  voxel FCM     F vs truth:");
    for (const Json& row : s->items())
      std::printf(" %s %.3f", row.at("tissue").as_string().c_str(), row.at("f_measure").as_number());
    std::printf("\n");
  }
  double total = 0;
  for (const Json& step : r.at("pipeline_steps").items()) total += step.at("seconds").as_number();
  std::printf("  outputs in %s/ (report.json); stages took %.2f s in all\n", out.c_str(), total);
  return 0;
}

const PipelineParams kPipeline{};

std::vector<cli::Option> run_options() {
  std::vector<cli::Option> o = {
      cli::required("-o, --output", "DIR", "output directory (created if needed)"),
      cli::option("--size", "N", cli::num(kPipeline.phantom_size), "phantom input: N^3 voxels (0 = the phantom's default grid)"),
      cli::option("--noise", "HU", cli::num(kPipeline.phantom_noise), "phantom input: Gaussian noise sigma"),
      cli::described("--truth", "LABELS", "none",
                     "a label volume on the input's grid: precision, recall, F per label in report.json"),
      cli::option("--seed", "S", cli::num(kPipeline.seed), "phantom noise and clustering seed"),
      cli::option("--sizing-coarse", "MM", cli::num(kPipeline.sizing_coarse_mm),
                  "eq. 4.5 on coarse cells of about MM (its error bound: src/volume/sizing.hpp); 0: every voxel; "
                  "< 0: cells of L_min when the finest spacing is <= L_min / 2, else every voxel"),
      cli::flag("--detector-positions", cli::kDetectorPositionsHelp),
      cli::flag("--edge-smoothing", cli::kEdgeSmoothingHelp), cli::flag("--corner-refine", cli::kCornerRefineHelp),
      cli::flag("--creases", cli::kCreasesHelp),
      cli::flag("--slivers-against-edges",
                "remove the slivers before the classification, keeping the image edge surfaces (default: after it, "
                "keeping the interfaces between the tissues found; no operation mixes two tissues)"),
      cli::option("--susan-band", "MM", cli::num(kPipeline.susan_band_mm),
                  "SUSAN corners evaluated within MM of the edge voxels (corners lie where edges meet); -1: every voxel"),
      cli::option("--susan-mask-spacing", "MM", cli::num(kPipeline.susan_mask_spacing_mm),
                  "SUSAN mask offsets on a lattice of about MM (0: every voxel of the mask)"),
      cli::option("--bone-iso", "HU", cli::num(kPipeline.bone_iso), "iso-value of the marching-cubes bone baseline"),
      cli::option("--method", "NAME", tet_method_name(kPipeline.segment.classify.method),
                  "tet classification, §5.3: maxflow (α-expansion on the tet graph), gmm or fcm"),
      cli::option("--classes", "K", cli::num(kPipeline.segment.classify.classes),
                  "classes of the tet classification (and of the voxel FCM baseline)"),
      cli::option("--lambda", "W", cli::num(kPipeline.segment.classify.lambda),
                  "maxflow: smoothness per voxel face between similar tets"),
      cli::option("--similarity", "NAME", tet_similarity_name(kPipeline.segment.classify.similarity),
                  "maxflow: similarity of adjacent tets, s_mu (eq. 5.3), manhattan or cosine"),
      cli::option("--cut-rho", "I", cli::num(kPipeline.segment.classify.rho),
                  "maxflow: similarity scale in intensity units; 0: the voxels' noise level"),
      cli::flag("--std-feature", "classify on (mean, standard deviation) of the tets instead of the mean"),
      cli::flag("--classify-mixed", "tets straddling a boundary keep their class (default: the merging assigns them)"),
      cli::flag("--classify-edge-tets", "tets mostly of edge voxels keep their class unless their spread makes them mixed (default: the merging assigns them)"),
      cli::flag("--ring-features", "add the mean and standard deviation of each tet's face 1-ring to its features"),
      cli::flag("--texture-features", "add GLCM contrast and homogeneity and a 3-D LBP histogram to the features"),
      cli::option("--rho", "I", cli::num(kPipeline.segment.merge.rho), "merging: rho of S_mu, eq. 5.3"),
      cli::option("--regions", "R", cli::num(kPipeline.segment.merge.regions),
                  "merging: stop at R regions; 0: the similarity-ratio criterion"),
      cli::option("--stop-ratio", "X", cli::num(kPipeline.segment.merge.stop_ratio),
                  "merging: stop when C(t-1) / C(t) exceeds X (eq. 5.2)"),
      cli::flag("--not-ct", "intensities are not Hounsfield units: keep regions, name no tissues"),
      cli::option("--air-below", "HU", cli::num(kPipeline.segment.air_below_hu), "CT: regions darker are air"),
      cli::option("--bone-above", "HU", cli::num(kPipeline.segment.bone_above_hu), "CT: regions brighter are bone"),
      cli::option("--min-part-volume", "MM3", cli::num(kPipeline.segment.min_part_volume_mm3),
                  "surfaces: parts enclosing less are removed"),
      cli::option("--min-region-volume", "MM3", cli::num(kPipeline.segment.min_region_mm3),
                  "merging: regions of less volume join the neighbour of closest mean (0: off; < 0: --min-part-volume)"),
      cli::option("--spike-angle", "DEG", cli::num(kPipeline.segment.spike_angle_deg),
                  "surfaces: vertices whose faces' angles sum to less are flattened (Fig. 5.6); 0: off"),
      cli::option("--appendage-passes", "N", cli::num(kPipeline.segment.appendage_passes),
                  "tets standing out of their tissue by one face, or filling a thin cone at a vertex, go to the "
                  "tissue around them, in up to N passes before the label volumes and surfaces (0: off)"),
      cli::option("--appendage-cone", "SR", cli::num(kPipeline.segment.appendage_cone_sr),
                  "the thin cone: a tissue's tets at a vertex filling less than SR steradians (a cube corner: "
                  "1.57; 0: the face rule only)"),
      cli::option("--appendage-min-shift", "X", cli::num(kPipeline.segment.appendage_min_shift),
                  "an appendage tet changes tissue only if its mean lies at least X of the way from its region's "
                  "mean to the new one's (0: always)"),
      cli::option("--min-part-fraction", "X", cli::num(kPipeline.segment.min_part_fraction),
                  "surfaces: parts enclosing less than X times the largest part are removed (1: the largest only)"),
      cli::flag("--write-intermediates",
                "also write input, truth_labels, filtered, edges, sizing (.nii.gz), edges.xyz and corners.xyz"),
      cli::flag("--no-volumes", "no intermediate volumes (the default; kept for scripts)"),
      cli::option("--compression", "LEVEL", "fast", "the .nii.gz outputs: fast (zlib 1), best (zlib 9) or none (stored)"),
  };
  // The mesher's options after --seed, in the table's order.
  std::vector<cli::Option> mesher = cli::mesh_param_options(mesher_params(kPipeline), kRunMeshKeys);
  o.insert(o.begin() + 5, mesher.begin(), mesher.end());
  for (cli::Option& e : cli::edge_options()) o.push_back(e);
  o.push_back(cli::intensity_scale_option());
  return o;
}

cli::Registrar reg_run{{
    .name = "run",
    .stage = cli::Stage::pipeline,
    .rank = 1,
    .usage = "IN",
    .summary = "the whole pipeline on a volume or the built-in CT head phantom; outputs and report.json",
    .options = run_options(),
    .run = run_run,
    .details = {"IN: a volume file, a DICOM directory or phantom:head (the built-in CT head phantom)."},
}};

}  // namespace
}  // namespace vseg
