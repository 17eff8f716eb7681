// The vseg pipeline (thesis ch. 5) as far as it is built, every stage timed:
//
//   input (file, DICOM directory or "phantom:head" / "phantom:<solid>")
//   -> anisotropic diffusion (ch. 5, step 1)
//   -> tissue-selective 3-D Canny edges + 3-D SUSAN corners (§5.1)
//   -> control space: edge distance, medial axis, lfs, sizing field (eq. 4.5, 5.1)
//   -> candidate points (corners, edge points thinned by the sizing field, bounding box)
//      and their initial Delaunay triangulation (§5.2, Fig. 5.2a)
//   -> baselines: marching cubes + Taubin + QEM bone surface; voxel FCM labels, scored
//      against the phantom's ground truth when there is one (§6)
//   -> outputs in OUTDIR and report.json (parameters, statistics, per-stage wall times).
// The adaptation loop and the mesh classifier join here as they land.
#pragma once
#include <string>

#include "io/json.hpp"

namespace vseg {

struct PipelineParams {
  // input
  int phantom_size = 0;           // 0: the phantom's default grid
  double phantom_noise = 20;      // HU
  std::uint64_t seed = 1;
  // preprocessing
  int diffusion_iterations = 5;
  double diffusion_kappa = 30;    // HU per mm
  // edges and corners
  std::string tissues = "bone,soft";
  double susan_radius_mm = 4;
  double susan_t = 150;           // HU
  // control space (eq. 4.5, 5.1)
  double K = 0.8;
  double T_avg = 50;              // mm
  double L_min = 1.5;             // mm
  // baselines
  double bone_iso = 300;          // HU
  std::size_t bone_faces = 50000;
  int fcm_classes = 4;
  bool write_volumes = true;      // intermediate volumes (filtered, edges, sizing)
};

// Runs the pipeline on `input`, writes into `outdir` (created if needed) and returns the
// report (also written as outdir/report.json).
Json run_pipeline(const std::string& input, const std::string& outdir, const PipelineParams& params);

}  // namespace vseg
