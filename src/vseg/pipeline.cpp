#include "vseg/pipeline.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <unordered_map>

#include "core/error.hpp"
#include "core/file_util.hpp"
#include "core/report.hpp"
#include "delaunay/quality.hpp"
#include "delaunay/triangulation.hpp"
#include "io/mesh_io.hpp"
#include "io/volume_io.hpp"
#include "surface/decimate.hpp"
#include "surface/marching_cubes.hpp"
#include "surface/mesh_topology.hpp"
#include "surface/smoothing.hpp"
#include "volume/diffusion.hpp"
#include "volume/label_metrics.hpp"
#include "volume/phantom_head.hpp"
#include "volume/phantom_solids.hpp"
#include "volume/sizing.hpp"
#include "volume/susan3d.hpp"
#include "volume/tissue_edges.hpp"
#include "vseg/voxel_fcm.hpp"

namespace vseg {
namespace {

struct Input {
  Volume<float> image;
  Volume<std::int32_t> truth;  // empty unless a phantom
  std::string description;
};

Input load_input(const std::string& input, const PipelineParams& p) {
  Input in;
  if (input == "phantom:head") {
    HeadPhantomParams hp;
    if (p.phantom_size > 0) hp.dims = {p.phantom_size, p.phantom_size, p.phantom_size};
    hp.noise_sigma_hu = p.phantom_noise;
    hp.seed = p.seed;
    HeadPhantom h = make_head_phantom(hp);
    in.image = std::move(h.hu);
    in.truth = convert_volume<std::int32_t>(h.labels);
    in.description = "built-in CT head phantom";
    return in;
  }
  if (input.rfind("phantom:", 0) == 0)
    throw Error(input + ": unknown phantom (the pipeline runs on phantom:head or a volume file)");
  in.image = convert_volume<float>(read_volume(input));
  in.description = input;
  return in;
}

// Candidate points of the initial triangulation: SUSAN corners, then sub-voxel edge points
// kept only when no kept point lies within h(P) of them (a greedy filter over a hash grid
// of cell L_min), and the eight corners of the volume's bounding box.
Points candidate_points(const Volume<float>& h, const Points& corners, const Points& edge_points, double L_min,
                        std::size_t* from_edges) {
  Points out;
  const double cell = std::max(L_min, 1e-3);
  std::unordered_map<std::uint64_t, std::vector<std::uint32_t>> grid;
  auto key = [&](std::int64_t i, std::int64_t j, std::int64_t k) {
    return (std::uint64_t(i + (1 << 20)) << 42) | (std::uint64_t(j + (1 << 20)) << 21) | std::uint64_t(k + (1 << 20));
  };
  auto cell_of = [&](Vec3 p, std::int64_t c[3]) {
    for (int a = 0; a < 3; ++a) c[a] = std::int64_t(std::floor(p[a] / cell));
  };
  auto sizing_at = [&](Vec3 p) {
    Vec3 q = h.world_to_index(p);
    std::int64_t i = std::clamp<std::int64_t>(std::llround(q.x), 0, h.nx() - 1);
    std::int64_t j = std::clamp<std::int64_t>(std::llround(q.y), 0, h.ny() - 1);
    std::int64_t k = std::clamp<std::int64_t>(std::llround(q.z), 0, h.nz() - 1);
    return double(h(i, j, k));
  };
  auto try_add = [&](Vec3 p, double r) {
    std::int64_t c[3];
    cell_of(p, c);
    std::int64_t reach = std::int64_t(std::ceil(r / cell));
    for (std::int64_t dk = -reach; dk <= reach; ++dk)
      for (std::int64_t dj = -reach; dj <= reach; ++dj)
        for (std::int64_t di = -reach; di <= reach; ++di) {
          auto it = grid.find(key(c[0] + di, c[1] + dj, c[2] + dk));
          if (it == grid.end()) continue;
          for (std::uint32_t q : it->second)
            if (norm2(out[q] - p) < r * r) return false;
        }
    grid[key(c[0], c[1], c[2])].push_back(std::uint32_t(out.size()));
    out.push_back(p);
    return true;
  };
  for (std::size_t i = 0; i < corners.size(); ++i) try_add(corners[i], L_min);
  std::size_t before = out.size();
  for (std::size_t i = 0; i < edge_points.size(); ++i) try_add(edge_points[i], std::max(L_min, sizing_at(edge_points[i])));
  *from_edges = out.size() - before;
  for (int c = 0; c < 8; ++c)
    out.push_back(h.index_to_world({double((c & 1) * (h.nx() - 1)), double(((c >> 1) & 1) * (h.ny() - 1)),
                                    double(((c >> 2) & 1) * (h.nz() - 1))}));
  return out;
}

Json stage_times() {
  Json t = Json::object();
  for (const StageTime& s : stage_log()) t.set(s.name, s.seconds);
  return t;
}

}  // namespace

Json run_pipeline(const std::string& input, const std::string& outdir, const PipelineParams& p) {
  namespace fs = std::filesystem;
  std::error_code ec;
  fs::create_directories(outdir, ec);
  if (ec) fail(outdir, "cannot create output directory (" + ec.message() + ")");
  auto out = [&](const std::string& name) { return (fs::path(outdir) / name).string(); };
  clear_stage_log();
  Json report = Json::object();
  report.set("input", input);
  Json params = Json::object();
  params.set("K", p.K);
  params.set("T_avg_mm", p.T_avg);
  params.set("L_min_mm", p.L_min);
  params.set("diffusion_iterations", p.diffusion_iterations);
  params.set("diffusion_kappa", p.diffusion_kappa);
  params.set("tissues", p.tissues);
  params.set("susan_radius_mm", p.susan_radius_mm);
  params.set("susan_t", p.susan_t);
  params.set("bone_iso_hu", p.bone_iso);
  params.set("bone_faces", (unsigned long long)p.bone_faces);
  params.set("fcm_classes", p.fcm_classes);
  params.set("seed", (unsigned long long)p.seed);
  report.set("parameters", params);

  Input in;
  {
    StageTimer t("input");
    in = load_input(input, p);
  }
  const Grid& g = in.image.grid();
  Json jin = Json::object();
  jin.set("description", in.description);
  jin.set("dims", Json::array({g.dims[0], g.dims[1], g.dims[2]}));
  jin.set("spacing_mm", Json::array({g.spacing.x, g.spacing.y, g.spacing.z}));
  report.set("volume", jin);
  if (p.write_volumes) {
    StageTimer t("write input");
    write_volume(out("input.nii.gz"), in.image);
    if (!in.truth.data.empty()) write_volume(out("truth_labels.nii.gz"), convert_volume<std::uint8_t>(in.truth));
  }

  Volume<float> filtered;
  {
    StageTimer t("anisotropic diffusion");
    DiffusionParams dp;
    dp.iterations = p.diffusion_iterations;
    dp.kappa = p.diffusion_kappa;
    filtered = anisotropic_diffusion(in.image, dp);
  }
  CannyResult edges;
  {
    StageTimer t("tissue edges");
    edges = tissue_edges(filtered, tissue_presets(p.tissues));
  }
  SusanResult corners;
  {
    StageTimer t("susan corners");
    SusanParams sp;
    sp.radius_mm = p.susan_radius_mm;
    sp.t = p.susan_t;
    corners = susan_3d(filtered, sp);
  }
  ControlSpace cs;
  {
    StageTimer t("sizing field");
    SizingParams sp;
    sp.K = p.K;
    sp.T_avg = p.T_avg;
    sp.L_min = p.L_min;
    cs = control_space(edges.edges, sp);
  }
  Json jimg = Json::object();
  jimg.set("edge_voxels", (unsigned long long)edges.voxel.size());
  jimg.set("corners", (unsigned long long)corners.corners.size());
  double hmin = 1e300, hmax = 0, hsum = 0;
  for (float v : cs.h.data) hmin = std::min(hmin, double(v)), hmax = std::max(hmax, double(v)), hsum += v;
  jimg.set("sizing_min_mm", hmin);
  jimg.set("sizing_max_mm", hmax);
  jimg.set("sizing_mean_mm", hsum / double(cs.h.data.size()));
  report.set("image_stages", jimg);
  if (p.write_volumes) {
    StageTimer t("write image stages");
    write_volume(out("filtered.nii.gz"), filtered);
    write_volume(out("edges.nii.gz"), edges.edges);
    write_points_xyz(out("edges.xyz"), edges.position);
    write_points_xyz(out("corners.xyz"), corners.corners);
    write_volume(out("sizing.nii.gz"), cs.h);
  }

  // Initial Delaunay triangulation of the candidate points (Fig. 5.2a).
  std::size_t from_edges = 0;
  Points cand;
  {
    StageTimer t("candidate points");
    cand = candidate_points(cs.h, corners.corners, edges.position, p.L_min, &from_edges);
  }
  TetMesh tm;
  {
    StageTimer t("initial delaunay");
    Triangulation tri;
    tri.set_threads(0, true);  // every OpenMP thread; canonical: the same mesh for any count
    tri.insert_points(cand);
    tm = tri.to_tet_mesh();
  }
  TetMeshQuality q = tet_mesh_quality(tm);
  {
    StageTimer t("write initial mesh");
    write_tet_mesh(out("initial_mesh.vtu"), tm);
  }
  Json jm = Json::object();
  jm.set("candidate_points", (unsigned long long)cand.size());
  jm.set("from_edges", (unsigned long long)from_edges);
  jm.set("from_corners", (unsigned long long)corners.corners.size());
  jm.set("vertices", (unsigned long long)tm.num_points());
  jm.set("tets", (unsigned long long)tm.num_tets());
  QualitySummary qd = summarize(q.min_dihedral), qr = summarize(q.radius_ratio);
  jm.set("min_dihedral_deg", qd.min);
  jm.set("median_min_dihedral_deg", qd.p50);
  jm.set("mean_radius_ratio", qr.mean);
  report.set("initial_mesh", jm);

  // Baseline: marching cubes + Taubin + QEM of the bone (thesis §6.1's MC+Taubin).
  TriMesh bone;
  {
    StageTimer t("baseline mc+taubin+qem");
    bone = marching_cubes_closed(in.image, float(p.bone_iso));
    taubin_smooth(bone);
    DecimateParams dp;
    dp.target_faces = p.bone_faces;
    decimate_qem(bone, dp);
  }
  write_tri_mesh(out("bone_mc.stl"), bone);
  TopologyReport topo = analyze_topology(bone);
  Json jb = Json::object();
  jb.set("iso_hu", p.bone_iso);
  jb.set("faces", (unsigned long long)bone.num_faces());
  jb.set("closed_manifold", topo.closed_manifold());
  jb.set("components", (unsigned long long)topo.components);
  report.set("baseline_bone_surface", jb);

  // Baseline: voxel FCM, scored against the ground truth when the input is a phantom.
  VoxelFcmResult fcm;
  {
    StageTimer t("baseline voxel fcm");
    cluster::FcmOptions fo;
    fo.seed = p.seed;
    fcm = voxel_fcm(filtered, p.fcm_classes, fo);
  }
  write_volume(out("fcm_labels.nii.gz"), convert_volume<std::uint8_t>(fcm.labels));
  Json jf = Json::object();
  jf.set("classes", p.fcm_classes);
  jf.set("iterations", fcm.iterations);
  Json centres = Json::array();
  for (double c : fcm.centers) centres.push_back(c);
  jf.set("centres", centres);
  if (!in.truth.data.empty()) {
    // Each FCM class is named by the truth label it overlaps most; the F-measure is then
    // per truth label (labels FCM never reaches score 0).
    Volume<std::int32_t> matched = match_labels(fcm.labels, in.truth);
    Json scores = Json::array();
    for (const LabelScore& s : label_scores(matched, in.truth)) {
      Json row = Json::object();
      row.set("label", s.label);
      if (s.label >= 0 && s.label < kHeadLabelCount) row.set("name", head_label_name(HeadLabel(s.label)));
      row.set("precision", s.precision);
      row.set("recall", s.recall);
      row.set("f_measure", s.f_measure);
      scores.push_back(row);
    }
    jf.set("scores_vs_truth", scores);
  }
  report.set("baseline_voxel_fcm", jf);
  report.set("stage_seconds", stage_times());
  write_file_atomic(out("report.json"), report.dump(2) + "\n");
  return report;
}

}  // namespace vseg
