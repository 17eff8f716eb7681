// `vseg mesh` as a user runs it: the mesh and report.json written, parameters from the
// defaults, --config and options in that order of precedence, bad parameters refused
// with one line and no output.
#include <doctest/doctest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <string>

#include "cli_runner.hpp"
#include "core/file_util.hpp"
#include "io/json.hpp"
#include "io/mesh_io.hpp"
#include "io/volume_io.hpp"
#include "surface/mesh_topology.hpp"
#include "scratch_dir.hpp"

namespace fs = std::filesystem;
using vseg::Json;
using vseg::testing::run_vseg;

namespace {
const vseg::testing::Scratch kScratch("vseg_test_mesh_cli");  // removed at exit
const fs::path& kDir = kScratch.dir;
}

TEST_CASE("vseg mesh: a small phantom gives the mesh, report.json, and parameters by precedence") {
  fs::remove_all(kDir);
  fs::create_directories(kDir);
  std::ofstream(kDir / "cfg.json") << R"({"T_avg": 20, "iterations": 2, "alpha": 15})";
  const std::string out = (kDir / "m.vtu").string();
  const auto r = run_vseg("mesh phantom:head --size 40 --quiet --config " + (kDir / "cfg.json").string() +
                          " --iterations 1 -o " + out);
  REQUIRE_MESSAGE(r.code == 0, r.out);
  CHECK(fs::file_size(out) > 1000);
  const Json rep = Json::parse(vseg::read_file_text((kDir / "report.json").string()));
  const Json& p = rep.at("mesh_parameters");
  CHECK(p.at("T_avg").as_number() == 20);      // from the config
  CHECK(p.at("alpha").as_number() == 15);      // from the config
  CHECK(p.at("iterations").as_number() == 1);  // the option wins over the config
  CHECK(p.at("L_min").as_number() == 1.5);     // the default
  const Json& a = rep.at("adaptation");
  CHECK(a.at("iterations").size() == 1);
  CHECK(a.at("vertices").as_number() >= a.at("initial_vertices").as_number());
  double tets = 0;
  for (const Json& b : rep.at("quality").at("min_dihedral_histogram_5deg").items()) tets += b.as_number();
  CHECK(tets == rep.at("sliver_removal").at("tets").as_number());  // the mesh written: after the sliver removal
  CHECK(a.at("tets").as_number() >= rep.at("sliver_removal").at("tets").as_number() * 0.5);
  CHECK(rep.at("stage_seconds").contains("adaptation"));
}

TEST_CASE("vseg mesh: out-of-range parameters and unknown config keys are one line, exit 2, no output") {
  fs::create_directories(kDir);
  std::ofstream(kDir / "bad.json") << R"({"Lmin": 1})";
  const std::string out = (kDir / "bad.vtu").string();
  for (const std::string& args : {std::string("--alpha 95"), std::string("--iterations 1.5"), "--config " + (kDir / "bad.json").string(),
                                  std::string("--split-threshold 0"), std::string("--split-threshold 1e-6")}) {
    CAPTURE(args);
    const auto r = run_vseg("mesh phantom:head --size 24 " + args + " -o " + out);
    CHECK(r.code == 2);
    CHECK(std::count(r.out.begin(), r.out.end(), '\n') == 1);
    CHECK(r.out.rfind("vseg mesh: ", 0) == 0);
    CHECK_FALSE(fs::exists(out));
  }
}

TEST_CASE("vseg mesh: a sizing field or a vertex target beyond the memory ceiling is refused before the mesh is built") {
  fs::create_directories(kDir);
  const std::string out = (kDir / "huge.vtu").string();
  for (const std::string& args : {std::string("--L_min 0.01 --T_avg 0.05"), std::string("--max-vertices 100000000000")}) {
    CAPTURE(args);
    const auto r = run_vseg("mesh phantom:head --size 40 --quiet " + args + " -o " + out);
    CHECK(r.code == 2);
    CHECK(std::count(r.out.begin(), r.out.end(), '\n') == 1);
    CHECK_MESSAGE(r.out.find("exceed the memory ceiling") != std::string::npos, r.out);
    CHECK_FALSE(fs::exists(out));
  }
}

TEST_CASE("vseg mesh --labels: the labelled mesh, its label volume and one closed surface per label") {
  fs::create_directories(kDir);
  const std::string out = (kDir / "lab.vtu").string();
  const auto r = run_vseg("mesh phantom:head --size 48 --labels --T_avg 20 --iterations 2 --quiet -o " + out);
  REQUIRE_MESSAGE(r.code == 0, r.out);
  const Json rep = Json::parse(vseg::read_file_text((kDir / "report.json").string()));
  CHECK(rep.at("mode").as_string() == "labels");
  const std::string vtu = vseg::read_file_text(out);
  CHECK(vtu.find("Name=\"label\"") != std::string::npos);  // the labels' cell array, int32
  CHECK(vtu.find("type=\"Int32\" Name=\"label\"") != std::string::npos);
  CHECK(vtu.find("Name=\"min_dihedral\"") != std::string::npos);
  CHECK(rep.at("voxel_weighted_f_measure").as_number() > 0.85);
  const auto labels = vseg::convert_volume<std::int32_t>(vseg::read_volume((kDir / "lab_labels.nii.gz").string()));
  CHECK(labels.dims == std::array<std::int64_t, 3>{48, 48, 48});
  std::size_t surfaces = 0;
  for (const Json& row : rep.at("labels_vs_input").items()) {
    const fs::path stl = kDir / ("lab_label" + std::to_string(row.at("label").as_int()) + ".stl");
    if (!fs::exists(stl)) continue;  // a label the mesh lost has no surface
    ++surfaces;
    // STL keeps no vertex identity: the copies of a pinched vertex weld again on reading, so
    // the file is checked for watertightness (no boundary edge, consistent orientation).
    const vseg::TopologyReport t = vseg::analyze_topology(vseg::read_tri_mesh(stl.string()));
    CHECK(t.faces > 0);
    CHECK(t.boundary_edges == 0);
    CHECK(t.inconsistent_edges == 0);
  }
  CHECK(surfaces >= 3);
}

TEST_CASE("vseg mesh: the image-stage options of vseg edges (--window, --sigma, --low, --high) on a non-CT volume") {
  fs::create_directories(kDir);
  const std::string vol = (kDir / "sphere.nii.gz").string(), out = (kDir / "sphere.vtu").string();
  REQUIRE(run_vseg("phantom sphere --size 32 --quiet -o " + vol).code == 0);
  const auto r = run_vseg("mesh " + vol + " --window 0:1 --sigma 1 --low 0.05 --high 0.15 --T_avg 8 --L_min 1 " +
                          "--iterations 2 --quiet -o " + out);
  REQUIRE_MESSAGE(r.code == 0, r.out);
  const Json rep = Json::parse(vseg::read_file_text((kDir / "report.json").string()));
  const Json& w = rep.at("image_parameters").at("windows");
  REQUIRE(w.size() == 1);
  CHECK(w[0].at("window")[1].as_number() == 1);
  CHECK(w[0].at("canny_high").as_number() == 0.15);
  CHECK(rep.at("image_stages").at("edge_voxels").as_number() > 500);
  const Json& its = rep.at("adaptation").at("iterations");
  REQUIRE(its.size() >= 1);
  const Json& last = its[its.size() - 1];
  CHECK(last.at("boundary_distance_mm").as_number() < 0.5);
  CHECK(run_vseg("mesh " + vol + " --window 1:0 -o " + out).code == 2);  // hi <= lo
}

TEST_CASE("vseg mesh: the intensity parameters follow the window's units (--intensity-scale auto)") {
  // A box of intensity 0..1: SUSAN's t of 150 (HU) exceeds every contrast and finds no corner;
  // read per 1000 units of the window 0:1 it is 0.15 and finds the box's 8 corners.
  fs::create_directories(kDir);
  const std::string vol = (kDir / "box.nii.gz").string(), out = (kDir / "box.vtu").string();
  REQUIRE(run_vseg("phantom box --size 40 --quiet -o " + vol).code == 0);
  const std::string common = "mesh " + vol + " --window 0:1 --T_avg 8 --L_min 1 --iterations 1 --quiet -o " + out;
  REQUIRE(run_vseg(common).code == 0);
  Json rep = Json::parse(vseg::read_file_text((kDir / "report.json").string()));
  CHECK(rep.at("image_parameters").at("intensity_scale").as_number() == doctest::Approx(0.001));
  CHECK(rep.at("image_parameters").at("susan_t").as_number() == doctest::Approx(0.15));
  CHECK(rep.at("image_parameters").at("diffusion_kappa").as_number() == doctest::Approx(0.03));
  CHECK(rep.at("image_stages").at("corners").as_number() >= 8);
  // The mid-level's contrast floor (20 HU) read as 0.02: the edge points move onto the box's
  // faces, most by the column rule (the faces are planes).
  CHECK(rep.at("image_parameters").at("midlevel_min_contrast").as_number() == doctest::Approx(0.02));
  const Json& ml = rep.at("image_stages").at("edge_midlevel");
  CHECK(ml.at("moved").as_number() > 0.9 * rep.at("image_stages").at("edge_voxels").as_number());
  CHECK(ml.at("by_column_rule").as_number() > 0.5 * ml.at("moved").as_number());
  REQUIRE(run_vseg(common + " --intensity-scale 1").code == 0);
  rep = Json::parse(vseg::read_file_text((kDir / "report.json").string()));
  CHECK(rep.at("image_parameters").at("susan_t").as_number() == 150);
  CHECK(rep.at("image_stages").at("corners").as_number() == 0);
  CHECK(rep.at("image_stages").at("edge_midlevel").at("moved").as_number() == 0);  // every ramp below 20
  CHECK(run_vseg(common + " --intensity-scale 0").code == 2);
  CHECK(run_vseg(common + " --intensity-scale x").code == 2);
}

TEST_CASE("vseg mesh and vseg run: a volume the windows find no edge in is one line naming it, exit 2, nothing written") {
  fs::create_directories(kDir);
  const std::string flat = (kDir / "flat.nii.gz").string();
  vseg::Grid g;
  g.dims = {24, 24, 24};
  vseg::write_volume(flat, vseg::Volume<float>(g, 100.0f));
  const std::string out = (kDir / "flat.vtu").string();
  fs::remove(out);
  const auto m = run_vseg("mesh " + flat + " --quiet -o " + out);
  CHECK(m.code == 2);
  CHECK(std::count(m.out.begin(), m.out.end(), '\n') == 1);
  CHECK(m.out.find(flat + ": no image edges found") != std::string::npos);
  CHECK(!fs::exists(out));
  const fs::path dir = kDir / "flat_run";
  fs::remove_all(dir);
  const auto r = run_vseg("run " + flat + " --quiet -o " + dir.string());
  CHECK(r.code == 2);
  CHECK(r.out.find(flat + ": no image edges found") != std::string::npos);
  CHECK(!fs::exists(dir));  // no half-written output directory
}
