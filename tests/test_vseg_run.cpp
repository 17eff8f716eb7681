// `vseg run` as a user runs it, on a small head phantom: report.json's fields agree with the
// files written beside it, every output file reads back, the voxel FCM baseline reaches an
// F-measure floor against the phantom's truth, and bad input leaves nothing behind.
#include <doctest/doctest.h>

#include <algorithm>
#include <filesystem>
#include <limits>
#include <set>
#include <string>
#include <variant>

#include "cli_runner.hpp"
#include "core/file_util.hpp"
#include "io/json.hpp"
#include "io/mesh_io.hpp"
#include "io/volume_io.hpp"
#include "volume/volume.hpp"
#include "vseg/stages.hpp"
#include "scratch_dir.hpp"

namespace fs = std::filesystem;
using namespace vseg;
using vseg::testing::run_vseg;

namespace {

const vseg::testing::Scratch kScratch("vseg_test_run");  // removed at exit
const fs::path& kDir = kScratch.dir;

Json read_report(const fs::path& dir) {
  const std::vector<std::uint8_t> b = read_file_bytes((dir / "report.json").string());
  return Json::parse(std::string(b.begin(), b.end()), "report.json");
}

std::size_t count(const Json& j, const char* key) { return std::size_t(j.at(key).as_int(0)); }

// One run shared by the test cases of this file (the phantom at 64^3: ~3 s).
const Json& phantom_run() {
  static const Json report = [] {
    fs::remove_all(kDir);
    const auto r = run_vseg("run phantom:head --size 64 --write-intermediates -o " + (kDir / "full").string() + " --quiet");
    REQUIRE_MESSAGE(r.code == 0, r.out);
    return read_report(kDir / "full");
  }();
  return report;
}

}  // namespace

TEST_CASE("vseg run: report.json has every stage, its parameters and its times") {
  const Json& r = phantom_run();
  CHECK(r.at("input").as_string() == "phantom:head");
  const Json& p = r.at("parameters");
  CHECK(p.at("K").as_number() == 0.8);
  CHECK(p.at("T_avg_mm").as_number() == 50);
  CHECK(p.at("L_min_mm").as_number() == 1.5);
  CHECK(p.at("segmentation").at("classification").at("classes").as_number() == 6);
  CHECK(p.at("segmentation").at("classification").at("method").as_string() == "maxflow");
  const Json& v = r.at("volume");
  CHECK(v.at("dims")[0].as_number() == 64);
  CHECK(v.at("dims")[2].as_number() == 64);
  CHECK(v.at("spacing_mm")[0].as_number() > 0);
  const Json& im = r.at("image_stages");
  CHECK(count(im, "edge_voxels") > 1000);
  CHECK(count(im, "corners") > 0);
  CHECK(im.at("sizing_min_mm").as_number() >= 1.5);  // clamped to L_min (eq. 5.1)
  CHECK(im.at("sizing_min_mm").as_number() <= im.at("sizing_mean_mm").as_number());
  CHECK(im.at("sizing_mean_mm").as_number() <= im.at("sizing_max_mm").as_number());
  const Json& m = r.at("initial_mesh");
  CHECK(count(m, "candidate_points") == count(m, "from_corners") + count(m, "from_edges") + count(m, "from_box"));
  CHECK(count(m, "from_box") > 8);  // the box corners and lattice points on and in the box
  CHECK(count(m, "from_corners") <= count(im, "corners"));
  CHECK(count(m, "vertices") == count(m, "candidate_points"));  // distinct points, all inserted
  CHECK(count(m, "tets") > count(m, "vertices"));
  const Json& am = r.at("adapted_mesh");
  CHECK(count(am, "initial_vertices") == count(m, "vertices"));  // the same candidates
  CHECK(count(am, "vertices") > count(am, "initial_vertices"));  // the loop added vertices
  CHECK(am.at("iterations").size() >= 1);
  CHECK(am.at("mesh_parameters").at("L_min").as_number() == 1.5);
  CHECK(am.at("fraction_below_30_deg").as_number() >= am.at("fraction_below_10_deg").as_number());
  CHECK(am.at("fraction_below_30_deg").as_number() <= 1.0);
  const Json& b = r.at("baseline_bone_surface");
  CHECK(b.at("closed_manifold").as_bool());
  CHECK(count(b, "faces") > 1000);
  const std::set<std::string> stages = [&] {
    std::set<std::string> s;
    for (const auto& [name, sec] : r.at("stage_seconds").members()) {
      CHECK(sec.as_number() >= 0);
      s.insert(name);
    }
    return s;
  }();
  for (const char* s : {"input", "anisotropic diffusion", "tissue edges", "susan corners", "sizing field",
                        "candidate points", "initial delaunay", "adaptation", "baseline mc+taubin+qem",
                        "baseline voxel fcm"}) {
    CAPTURE(s);
    CHECK(stages.count(s) == 1);
  }
}

TEST_CASE("vseg run: every output file reads back and agrees with the report") {
  const Json& r = phantom_run();
  const fs::path d = kDir / "full";
  for (const char* f : {"input.nii.gz", "truth_labels.nii.gz", "filtered.nii.gz", "edges.nii.gz", "sizing.nii.gz",
                        "fcm_labels.nii.gz"}) {
    CAPTURE(f);
    const Grid g = grid_of(read_volume((d / f).string()));
    CHECK(g.dims == std::array<std::int64_t, 3>{64, 64, 64});
  }
  const std::size_t edge_voxels = count(r.at("image_stages"), "edge_voxels");
  const auto edges = convert_volume<std::uint8_t>(read_volume((d / "edges.nii.gz").string()));
  CHECK(std::size_t(std::count(edges.data.begin(), edges.data.end(), std::uint8_t(1))) == edge_voxels);
  CHECK(read_points_xyz((d / "edges.xyz").string()).size() == edge_voxels);
  CHECK(read_points_xyz((d / "corners.xyz").string()).size() == count(r.at("image_stages"), "corners"));
  const auto h = convert_volume<float>(read_volume((d / "sizing.nii.gz").string()));
  const auto [lo, hi] = std::minmax_element(h.data.begin(), h.data.end());
  CHECK(double(*lo) == r.at("image_stages").at("sizing_min_mm").as_number());
  CHECK(double(*hi) == r.at("image_stages").at("sizing_max_mm").as_number());
  // .vtu is written for ParaView, not read by vseg: its piece header names the counts.
  const std::vector<std::uint8_t> vtu = read_file_bytes((d / "initial_mesh.vtu").string());
  const std::string piece = "<Piece NumberOfPoints=\"" + std::to_string(count(r.at("initial_mesh"), "vertices")) +
                            "\" NumberOfCells=\"" + std::to_string(count(r.at("initial_mesh"), "tets")) + "\"";
  CHECK(std::string(vtu.begin(), vtu.end()).find(piece) != std::string::npos);
  const std::vector<std::uint8_t> avtu = read_file_bytes((d / "adapted_mesh.vtu").string());
  // the file holds the mesh after the sliver removal
  const Json& final_mesh = r.at("adapted_mesh").at("sliver_removal");
  const std::string apiece = "<Piece NumberOfPoints=\"" + std::to_string(count(final_mesh, "vertices")) +
                             "\" NumberOfCells=\"" + std::to_string(count(final_mesh, "tets")) + "\"";
  CHECK(std::string(avtu.begin(), avtu.end()).find(apiece) != std::string::npos);
  CHECK(std::string(avtu.begin(), avtu.end()).find("Name=\"min_dihedral\"") != std::string::npos);
  const TriMesh bone = read_tri_mesh((d / "bone_mc.stl").string());
  CHECK(bone.num_faces() == count(r.at("baseline_bone_surface"), "faces"));
  const auto labels = convert_volume<std::int32_t>(read_volume((d / "fcm_labels.nii.gz").string()));
  const auto [l0, l1] = std::minmax_element(labels.data.begin(), labels.data.end());
  CHECK(*l0 == 1);
  CHECK(*l1 == 6);
}

TEST_CASE("vseg run: the mesh segmentation writes labels, tissues, surfaces and scores that agree") {
  const Json& r = phantom_run();
  const fs::path d = kDir / "full";
  const Json& s = r.at("segmentation");
  const std::size_t regions = count(s.at("merging"), "regions");
  CHECK(regions >= 3);
  // labels.nii.gz: 1..R on the input grid, every voxel covered; tissues.nii.gz: 0..2.
  const auto labels = convert_volume<std::int32_t>(read_volume((d / "labels.nii.gz").string()));
  const auto input = grid_of(read_volume((d / "input.nii.gz").string()));
  CHECK(labels.grid().same_geometry(input));
  const auto [l0, l1] = std::minmax_element(labels.data.begin(), labels.data.end());
  CHECK(*l0 >= 1);
  CHECK(std::size_t(*l1) <= regions);
  const auto tissues = convert_volume<std::int32_t>(read_volume((d / "tissues.nii.gz").string()));
  const auto [t0, t1] = std::minmax_element(tissues.data.begin(), tissues.data.end());
  CHECK(*t0 == 0);
  CHECK(*t1 == 2);
  // The region of a voxel decides its tissue: one tissue per label.
  std::vector<int> tissue_of(regions + 1, -1);
  bool consistent = true;
  for (std::size_t i = 0; i < labels.data.size(); ++i) {
    int& t = tissue_of[std::size_t(labels.data[i])];
    if (t < 0) t = tissues.data[i];
    consistent = consistent && t == tissues.data[i];
  }
  CHECK(consistent);
  // Scores against the phantom's truth: floors for the small 64^3 phantom (2.9 mm voxels).
  double soft = 0, bone = 0;
  for (const Json& row : s.at("tissue_scores").items()) {
    if (row.at("tissue").as_string() == "soft") soft = row.at("f_measure").as_number();
    if (row.at("tissue").as_string() == "bone") bone = row.at("f_measure").as_number();
  }
  CHECK(soft > 0.85);
  CHECK(bone > 0.5);
  // Surfaces: closed 2-manifolds, the report's face counts.
  for (const Json& sf : s.at("surfaces").items()) {
    const std::string name = sf.at("tissue").as_string();
    CAPTURE(name);
    CHECK(sf.at("closed_manifold").as_bool());
    const TriMesh m = read_tri_mesh((d / (name + ".stl")).string());
    CHECK(m.num_faces() == count(sf, "faces"));
  }
  // Histograms: every voxel once by its tet's mean, every tet once by its voxel count.
  const Json& hist = s.at("histograms");
  double voxels = 0, tets = 0;
  for (const Json& v : hist.at("tet_mean").at("voxels").items()) voxels += v.as_number();
  for (const Json& v : hist.at("tets_by_voxel_count_log2").items()) tets += v.as_number();
  CHECK(voxels == 64.0 * 64 * 64);
  // The classification ran on the mesh the adaptation left; its slivers were removed after it,
  // keeping the tissue interfaces (remove_slivers_keeping_segmentation).
  CHECK(r.at("adapted_mesh").at("sliver_removal_surfaces").as_string() == "tissue interfaces");
  CHECK(tets == double(count(r.at("adapted_mesh").at("sliver_removal"), "initial_tets")));
  CHECK(s.find("relabel_after_sliver_removal") != nullptr);
  const TetMesh mesh = read_tet_mesh((d / "mesh.msh").string());
  CHECK(mesh.num_tets() == count(r.at("adapted_mesh").at("sliver_removal"), "tets"));
  REQUIRE(mesh.region.size() == mesh.num_tets());
  CHECK(std::size_t(*std::max_element(mesh.region.begin(), mesh.region.end())) <= regions);
}

TEST_CASE("vseg run: the voxel FCM baseline separates air, bone and brain (F-measure floors)") {
  const Json& f = phantom_run().at("baseline_voxel_fcm");
  const Json& centres = f.at("centres");
  REQUIRE(centres.items().size() == 6);
  for (std::size_t c = 1; c < 6; ++c) CHECK(centres[c].as_number() > centres[c - 1].as_number());
  double air = 0, cortical = 0, white = 0;
  for (const Json& row : f.at("scores_vs_truth").items()) {
    const std::string name = row.contains("name") ? row.at("name").as_string() : "";
    if (name == "air") air = row.at("f_measure").as_number();
    if (name == "cortical") cortical = row.at("f_measure").as_number();
    if (name == "white") white = row.at("f_measure").as_number();
  }
  CHECK(air > 0.95);
  CHECK(cortical > 0.5);
  CHECK(white > 0.6);
}

TEST_CASE("vseg run: --no-volumes writes the outputs a user needs and no intermediate volume") {
  const fs::path d = kDir / "lean";
  const auto r = run_vseg("run phantom:head --size 40 --no-volumes -o " + d.string() + " --quiet");
  REQUIRE_MESSAGE(r.code == 0, r.out);
  std::set<std::string> files;
  for (const auto& e : fs::directory_iterator(d)) files.insert(e.path().filename().string());
  CHECK(files == std::set<std::string>{"adapted_mesh.vtu", "bone_mc.stl", "fcm_labels.nii.gz", "initial_mesh.vtu",
                                       "report.json", "mesh.vtu", "mesh.msh", "labels.nii.gz", "tissues.nii.gz",
                                       "soft.stl", "bone.stl"});
}

TEST_CASE("vseg run: by default no intermediate volume; --compression none and best write the same voxels") {
  const std::set<std::string> expect = {"adapted_mesh.vtu", "bone_mc.stl", "fcm_labels.nii.gz", "initial_mesh.vtu",
                                        "report.json", "mesh.vtu", "mesh.msh", "labels.nii.gz", "tissues.nii.gz",
                                        "soft.stl", "bone.stl"};
  std::vector<std::uintmax_t> sizes;
  std::vector<std::vector<std::uint8_t>> tissues;
  for (const char* c : {"none", "best"}) {
    CAPTURE(c);
    const fs::path d = kDir / (std::string("compression_") + c);
    const auto r = run_vseg("run phantom:head --size 40 --compression " + std::string(c) + " -o " + d.string() + " --quiet");
    REQUIRE_MESSAGE(r.code == 0, r.out);
    std::set<std::string> files;
    for (const auto& e : fs::directory_iterator(d)) files.insert(e.path().filename().string());
    CHECK(files == expect);
    sizes.push_back(fs::file_size(d / "tissues.nii.gz"));
    const auto t = convert_volume<std::uint8_t>(read_volume((d / "tissues.nii.gz").string()));
    tissues.emplace_back(t.data.begin(), t.data.end());
  }
  CHECK(tissues[0] == tissues[1]);
  CHECK(sizes[0] > 40 * 40 * 40);  // stored
  CHECK(sizes[1] < sizes[0] / 4);  // deflated
  const auto bad = run_vseg("run phantom:head --size 40 --compression fastest -o " + (kDir / "bad").string());
  CHECK(bad.code == 2);
  CHECK(bad.out.find("--compression") != std::string::npos);
  CHECK_FALSE(fs::exists(kDir / "bad"));
  CHECK(run_vseg("run phantom:head --no-volumes --write-intermediates -o " + (kDir / "bad").string()).code == 2);
}

TEST_CASE("vseg run: --max-vertices grows the mesh to the count, judged on the mesh written") {
  const fs::path d = kDir / "grown";
  const auto r = run_vseg("run phantom:head --size 40 --no-volumes --max-vertices 2000 -o " + d.string() + " --quiet");
  REQUIRE_MESSAGE(r.code == 0, r.out);
  const Json rep = Json::parse(vseg::read_file_text((d / "report.json").string()));
  CHECK(rep.at("parameters").at("max_vertices").as_number() == 2000);
  CHECK(rep.at("adapted_mesh").at("mesh_parameters").at("max_vertices").as_number() == 2000);
  const double n = rep.at("adapted_mesh").at("sliver_removal").at("vertices").as_number();
  CHECK(n >= 1800);
  CHECK(n <= 2200);
  CHECK(run_vseg("run phantom:head --max-vertices -1 -o " + (kDir / "neg").string()).code == 2);
}

TEST_CASE("vseg run: bad input is one line, exit 2, and no output directory") {
  const fs::path d = kDir / "bad";
  const auto missing = run_vseg("run " + (kDir / "missing.nii").string() + " -o " + d.string());
  CHECK(missing.code == 2);
  CHECK(std::count(missing.out.begin(), missing.out.end(), '\n') == 1);
  CHECK(missing.out.rfind("vseg run: ", 0) == 0);
  CHECK(missing.out.find("missing.nii") != std::string::npos);
  CHECK_FALSE(fs::exists(d));
  const auto phantom = run_vseg("run phantom:nothing -o " + d.string());
  CHECK(phantom.code == 2);
  CHECK(phantom.out.find("unknown phantom") != std::string::npos);
  CHECK_FALSE(fs::exists(d));
  const auto no_out = run_vseg("run phantom:head");
  CHECK(no_out.code == 2);
  CHECK(std::count(no_out.out.begin(), no_out.out.end(), '\n') == 1);
  // The mesher's options are checked by MeshParams' table, as vseg mesh checks them, before
  // any stage runs (an L_min of 0 used to run the image stages and then hang on the
  // candidate points' lattices).
  for (const char* bad : {"--L_min 0", "--K -1", "--T_avg nan", "--max-vertices 1.5", "--depth-tolerance -1",
                          "--air-below 1000 --bone-above -1000"}) {
    const auto r = run_vseg(std::string("run phantom:head ") + bad + " -o " + d.string());
    CHECK(r.code == 2);
    CHECK(std::count(r.out.begin(), r.out.end(), '\n') == 1);
    const std::string option = std::string(bad).substr(0, std::string(bad).find(' '));
    CHECK_MESSAGE(r.out.rfind("vseg run: " + option, 0) == 0, r.out);  // the line names the option
    CHECK_FALSE(fs::exists(d));
  }
}

TEST_CASE("vseg run: --truth scores a file input against a label volume; a truth of another grid is refused") {
  phantom_run();  // writes full/input.nii.gz and full/truth_labels.nii.gz
  const fs::path full = kDir / "full", d = kDir / "truth";
  const auto r = run_vseg("run " + (full / "input.nii.gz").string() + " --truth " + (full / "truth_labels.nii.gz").string() +
                          " --no-volumes -o " + d.string() + " --quiet");
  REQUIRE_MESSAGE(r.code == 0, r.out);
  const Json rep = read_report(d);
  double air = 0;
  std::size_t rows = 0;
  for (const Json& row : rep.at("segmentation").at("truth_scores").items()) {
    ++rows;
    if (row.at("label").as_number() == 0) air = row.at("f_measure").as_number();
  }
  CHECK(rows >= 3);   // the phantom's labels present
  CHECK(air > 0.95);  // our air matched to its label 0
  CHECK(rep.at("baseline_voxel_fcm").at("scores_vs_truth").size() >= 3);
  // A truth of another size: one line naming it, exit 2, nothing written.
  const fs::path small = kDir / "small_truth.nii.gz";
  REQUIRE(run_vseg("phantom sphere --size 16 -o " + small.string()).code == 0);
  const fs::path d2 = kDir / "truth_bad";
  const auto bad = run_vseg("run " + (full / "input.nii.gz").string() + " --truth " + small.string() + " -o " + d2.string());
  CHECK(bad.code == 2);
  CHECK(bad.out.find("small_truth.nii.gz") != std::string::npos);
  CHECK(std::count(bad.out.begin(), bad.out.end(), '\n') == 1);
  CHECK_FALSE(fs::exists(d2));
}

TEST_CASE("vseg run and vseg mesh: a NaN voxel is refused by name, before any output") {
  Grid g;
  g.dims = {12, 10, 8};
  Volume<float> v(g);
  for (std::size_t i = 0; i < v.data.size(); ++i) v.data[i] = float(i % 7) * 100.f;
  v.data[g.index(3, 4, 5)] = std::numeric_limits<float>::quiet_NaN();
  fs::create_directories(kDir);
  const fs::path in = kDir / "nan_voxel.nii";
  write_volume(in.string(), v);
  for (const std::string& cmd : {"run " + in.string() + " -o " + (kDir / "nan_run").string(),
                                "mesh " + in.string() + " -o " + (kDir / "nan_mesh.vtu").string()}) {
    CAPTURE(cmd);
    const auto r = run_vseg(cmd);
    CHECK(r.code == 2);
    CHECK(r.out.find("nan_voxel.nii") != std::string::npos);
    CHECK(r.out.find("(3, 4, 5)") != std::string::npos);
    CHECK(std::count(r.out.begin(), r.out.end(), '\n') == 1);
  }
  CHECK_FALSE(fs::exists(kDir / "nan_run"));
  CHECK_FALSE(fs::exists(kDir / "nan_mesh.vtu"));
}

TEST_CASE("sizing stage: the automatic coarse cell is L_min on voxels of at most L_min / 2, every voxel otherwise") {
  for (double spacing : {0.5, 0.75, 1.0}) {
    CAPTURE(spacing);
    Grid g;
    g.dims = {24, 24, 24};
    g.spacing = {spacing, spacing, spacing};
    Volume<std::uint8_t> edges(g);
    for (std::int64_t k = 0; k < 24; ++k)
      for (std::int64_t j = 0; j < 24; ++j) edges.data[g.index(11, j, k)] = 1;  // a plane of edge voxels
    PipelineParams p;  // sizing_coarse_mm < 0: automatic; L_min 1.5 mm
    REQUIRE(p.sizing_coarse_mm < 0);
    const SizingStage s = sizing_stage(edges, p);
    CHECK(s.coarse_cell_mm == (spacing <= 0.75 ? p.L_min : 0.0));
    CHECK(s.report().at("sizing_coarse_cell_mm").as_number() == s.coarse_cell_mm);
    p.sizing_coarse_mm = 0;  // every voxel, whatever the spacing
    CHECK(sizing_stage(edges, p).coarse_cell_mm == 0);
  }
}

TEST_CASE("intensity scale: 1 for the CT presets, the first window's width / 1000 otherwise; applied to kappa, t, rho") {
  CHECK(auto_intensity_scale({}) == 1);
  CHECK(auto_intensity_scale(tissue_presets("bone,soft")) == 1);
  CHECK(auto_intensity_scale(tissue_presets("soft")) == 1);
  TissueWindow w;
  w.name = "window 0:1";
  w.window = {0, 1, 1};
  CHECK(auto_intensity_scale({w}) == doctest::Approx(0.001));
  w.window = {-50, 250, 1};
  CHECK(auto_intensity_scale({w, tissue_preset("bone")}) == doctest::Approx(0.3));
  TissueWindow renamed = tissue_preset("soft");  // a window named like a preset but not one
  renamed.window.hi = 1800;
  CHECK(auto_intensity_scale({renamed}) == doctest::Approx(2.0));
  PipelineParams p;
  const PipelineParams d;
  apply_intensity_scale(p, 0.5);
  apply_intensity_scale(p, 0.01);
  CHECK(p.intensity_scale == doctest::Approx(0.005));
  CHECK(p.diffusion_kappa == doctest::Approx(d.diffusion_kappa * 0.005));
  CHECK(p.susan_t == doctest::Approx(d.susan_t * 0.005));
  CHECK(p.midlevel_min_contrast == doctest::Approx(d.midlevel_min_contrast * 0.005));
  CHECK(p.segment.merge.rho == doctest::Approx(d.segment.merge.rho * 0.005));
  CHECK(p.K == d.K);  // lengths are not intensities
  CHECK_THROWS(apply_intensity_scale(p, 0));
  CHECK_THROWS(apply_intensity_scale(p, std::numeric_limits<double>::infinity()));
}
