#include "vseg/pipeline.hpp"

#include <sys/resource.h>

#include "core/error.hpp"
#include "core/file_util.hpp"
#include "core/report.hpp"

namespace vseg {

namespace {

// The pipeline's top-level steps: wall seconds of each (the stage log of report.json nests
// stages and may repeat a name, these do neither) and the process's peak resident set after
// it (MiB), so that the step that raised the peak shows.
class StepLog {
 public:
  StepLog() : last_(wall_seconds()), last_cpu_(cpu_seconds()) {}
  void mark(const std::string& step) {
    const double now = wall_seconds(), cpu = cpu_seconds();
    rusage u{};
    getrusage(RUSAGE_SELF, &u);
    Json row = Json::object();
    row.set("step", step);
    row.set("seconds", now - last_);
    row.set("cpu_seconds", cpu - last_cpu_);  // user + system, all threads (a shared machine's load shows in wall time only)
    row.set("peak_rss_mib", double(u.ru_maxrss) / 1024.0);
    rows_.push_back(row);
    last_ = now;
    last_cpu_ = cpu;
  }
  const Json& rows() const { return rows_; }

 private:
  static double cpu_seconds() {
    rusage u{};
    getrusage(RUSAGE_SELF, &u);
    return double(u.ru_utime.tv_sec + u.ru_stime.tv_sec) + 1e-6 * double(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
  }
  double last_, last_cpu_;
  Json rows_ = Json::array();
};

}  // namespace

static Json run_with_outputs(const std::string& input, const Outputs& out, const PipelineParams& p, StepLog& steps,
                      InputStage& in, FilterStage& filtered, FeatureStage& features);

Json run_pipeline(const std::string& input, const std::string& outdir, const PipelineParams& p) {
  clear_stage_log();
  // Parameters the mesher would refuse are refused before any stage runs (an L_min of 0 made
  // the candidate points' lattices unbounded: mesh/candidates.cpp).
  mesher_params(p).validate("parameters");
  if (p.segment.ct && !(p.segment.air_below_hu < p.segment.bone_above_hu))
    throw Error("parameters: air_below_hu must be below bone_above_hu (the CT tissues' boundaries)");
  // A bad input leaves nothing behind: OUTDIR is created once the input has been read and
  // its edges found.
  check_output_dir(outdir);
  StepLog steps;
  InputStage in = load_input(input, p);
  steps.mark("input");
  FilterStage filtered = filter_stage(in.image, p);
  steps.mark("diffusion");
  FeatureStage features = feature_stage(filtered.filtered, p);
  steps.mark("edges and corners");
  require_edges(features, input);  // a volume the windows find no edges in: nothing written
  const Outputs out(outdir, p.write_intermediates, p.gzip_level);
  try {
    return run_with_outputs(input, out, p, steps, in, filtered, features);
  } catch (...) {
    out.discard();  // a failed run leaves no output behind
    throw;
  }
}

// run_pipeline once OUTDIR is open: every stage from the baselines on, and the report.
static Json run_with_outputs(const std::string& input, const Outputs& out, const PipelineParams& p, StepLog& steps,
                      InputStage& in, FilterStage& filtered, FeatureStage& features) {
  in.write(out);
  filtered.write(out);
  features.write(out);
  steps.mark("write image stages");
  // The baselines first, so that the volumes only they need are released before the mesher:
  // the input after the bone surface, the voxel FCM's labels once written (issue 19, memory).
  const BoneSurfaceStage bone = bone_surface_stage(in.image, p);
  bone.write(out);
  VoxelVector<float>().swap(in.image.data);  // the grid stays for the report
  steps.mark("baseline bone surface");
  VoxelFcmStage fcm = voxel_fcm_stage(filtered.filtered, in, p);
  steps.mark("baseline voxel fcm");
  fcm.write(out);
  VoxelVector<std::int32_t>().swap(fcm.fcm.labels.data);
  steps.mark("write voxel fcm");
  SizingStage sizing = sizing_stage(features.edges.edges, p);
  steps.mark("sizing field");
  sizing.write(out);
  steps.mark("write sizing");
  const InitialMeshStage initial = initial_mesh_stage(sizing, features, p);
  initial.write(out);
  steps.mark("initial mesh");
  // With slivers_after_segmentation the sliver removal waits for the classification (it then
  // keeps the tissue interfaces, not the image edges), and the adapted mesh is written after it.
  const bool later = p.slivers_after_segmentation;
  AdaptedMeshStage adapted = adapted_mesh_stage(initial, sizing, features, p, !later);
  if (!later) adapted.write(out);
  steps.mark("adapted mesh");
  // The edges and the sizing field have done their work: reported now, released before the
  // segmentation rasterises the mesh (~5 bytes a voxel and the edge points).
  // The edge mask (1 byte a voxel) stays: tets mostly of edge voxels are left to the merging
  // (SegmentParams::edge_tets_unclassified).
  const Json image_report = image_stages_report(features, sizing);
  Volume<std::uint8_t> edge_mask = std::move(features.edges.edges);
  features = FeatureStage();
  sizing = SizingStage();
  SegmentationStage segmentation = segmentation_stage(adapted, filtered.filtered, in, p, &edge_mask);
  steps.mark("mesh segmentation");
  // The filtered image and the edge mask have done their work (5 bytes a voxel).
  VoxelVector<float>().swap(filtered.filtered.data);
  VoxelVector<std::uint8_t>().swap(edge_mask.data);
  if (later) {
    remove_slivers_keeping_segmentation(adapted, segmentation, in.image.grid(), in, p);
    steps.mark("sliver removal");
    adapted.write(out);
    steps.mark("write adapted mesh");
  }
  segmentation.write(out);
  steps.mark("write segmentation");

  // The report, in one place: what each stage says of itself, then the stage times.
  Json report = Json::object();
  report.set("input", input);
  report.set("parameters", p.to_json());
  report.set(InputStage::key, in.report());
  report.set("image_stages", image_report);
  report.set(InitialMeshStage::key, initial.report());
  report.set(AdaptedMeshStage::key, adapted.report());
  report.set(SegmentationStage::key, segmentation.report());
  report.set(BoneSurfaceStage::key, bone.report());
  report.set(VoxelFcmStage::key, fcm.report());
  report.set("stage_seconds", stage_seconds());
  report.set("pipeline_steps", steps.rows());
  const std::string report_path = out.path("report.json");
  Json outputs = Json::array();
  for (const std::string& name : out.written()) outputs.push_back(Json(name));
  report.set("outputs", outputs);  // what this run wrote (a later run into OUTDIR removes them first)
  write_file_atomic(report_path, report.dump(2) + "\n");
  return report;
}

}  // namespace vseg
