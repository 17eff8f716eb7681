#include "vseg/pipeline.hpp"

#include "core/file_util.hpp"
#include "core/report.hpp"

namespace vseg {

Json run_pipeline(const std::string& input, const std::string& outdir, const PipelineParams& p) {
  clear_stage_log();
  // A bad input leaves nothing behind: OUTDIR is created once the input has been read and
  // its edges found.
  check_output_dir(outdir);
  const InputStage in = load_input(input, p);
  const FilterStage filtered = filter_stage(in.image, p);
  const FeatureStage features = feature_stage(filtered.filtered, p);
  require_edges(features, input);  // a volume the windows find no edges in: nothing written
  const Outputs out(outdir, p.write_volumes);
  in.write(out);
  filtered.write(out);
  features.write(out);
  const SizingStage sizing = sizing_stage(features.edges.edges, p);
  sizing.write(out);
  const InitialMeshStage initial = initial_mesh_stage(sizing, features, p);
  initial.write(out);
  const AdaptedMeshStage adapted = adapted_mesh_stage(initial, sizing, features, p);
  adapted.write(out);
  const SegmentationStage segmentation = segmentation_stage(adapted, filtered.filtered, in, p);
  segmentation.write(out);
  const BoneSurfaceStage bone = bone_surface_stage(in.image, p);
  bone.write(out);
  const VoxelFcmStage fcm = voxel_fcm_stage(filtered.filtered, in, p);
  fcm.write(out);

  // The report, in one place: what each stage says of itself, then the stage times.
  Json report = Json::object();
  report.set("input", input);
  report.set("parameters", p.to_json());
  report.set(InputStage::key, in.report());
  report.set("image_stages", image_stages_report(features, sizing));
  report.set(InitialMeshStage::key, initial.report());
  report.set(AdaptedMeshStage::key, adapted.report());
  report.set(SegmentationStage::key, segmentation.report());
  report.set(BoneSurfaceStage::key, bone.report());
  report.set(VoxelFcmStage::key, fcm.report());
  report.set("stage_seconds", stage_seconds());
  write_file_atomic(out.path("report.json"), report.dump(2) + "\n");
  return report;
}

}  // namespace vseg
