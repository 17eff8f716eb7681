// Smoke tests of the image-stage subcommands through the built vseg binary: each writes a
// readable output on the input grid, and bad input fails with exit code 2 and one line.
#include <doctest/doctest.h>

#include <cstdlib>
#include <filesystem>
#include <string>

#include "cli_runner.hpp"
#include "io/mesh_io.hpp"
#include "io/volume_io.hpp"
#include "phantom_raster.hpp"
#include "scratch_dir.hpp"

using namespace vseg;
namespace fs = std::filesystem;

namespace {

// Exit code of `vseg ARGS --quiet` (what it printed is not looked at).
int run(const std::string& args) { return vseg::testing::run_vseg(args + " --quiet").code; }

}  // namespace

TEST_CASE("vseg filter/edges/corners/distance/sizing/slice: outputs on the input grid") {
  const fs::path dir = vseg::testing::temp_path("vseg_test_cli_image_stages");
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string in = (dir / "box.mha").string();
  testing::Box box{{6.3, 7.2, 5.8}, {20.4, 19.1, 17.7}};
  Volume<float> v = testing::rasterize(box, 28, 27, 24, {1, 1, 1.25}, 10.f, 110.f, 4, 1.f, 5);
  write_volume(in, v);
  auto dims_of = [](const std::string& p) { return grid_of(read_volume(p)).dims; };
  const std::string d = dir.string() + "/";
  CHECK(run("filter gauss " + in + " -o " + d + "g.mha --sigma 1") == 0);
  CHECK(dims_of(d + "g.mha") == v.dims);
  CHECK(run("filter diffuse " + in + " -o " + d + "f.mha --kappa 20 --iterations 3") == 0);
  CHECK(dims_of(d + "f.mha") == v.dims);
  CHECK(run("edges " + in + " -o " + d + "e.mha --window 0:120 --sigma 1 --low 0.05 --high 0.15") == 0);
  CHECK(dims_of(d + "e.mha") == v.dims);
  const Points ep = read_points_xyz(d + "e.xyz");
  CHECK(ep.size() > 500);
  // Sub-voxel edge points lie on the box surface (world mm, origin 0).
  double err = 0;
  for (std::size_t n = 0; n < ep.size(); ++n) err += std::abs(box.sdf(ep[n]));
  CHECK(err / double(ep.size()) < 0.5);
  CHECK(run("corners " + in + " -o " + d + "c.xyz") == 0);
  CHECK(read_points_xyz(d + "c.xyz").size() == 8);
  // SUSAN's t and g by their names; a box corner's USAN is about N/8, below g = 0.25 N
  CHECK(run("corners " + in + " --output " + d + "c2.xyz --brightness-threshold 40 --geometric-threshold 0.25") == 0);
  CHECK(read_points_xyz(d + "c2.xyz").size() == 8);
  CHECK(run("corners " + in + " -o " + d + "c3.xyz --t 40") == 2);
  CHECK(!fs::exists(d + "c3.xyz"));
  // a window starting below zero: the value after --window is a value, not an option
  CHECK(run("edges " + in + " -o " + d + "e2.mha --window -50:120 --sigma 1 --low 0.05 --high 0.15") == 0);
  CHECK(read_points_xyz(d + "e2.xyz").size() > 500);
  CHECK(run("distance " + d + "e.mha -o " + d + "dist.mha") == 0);
  CHECK(dims_of(d + "dist.mha") == v.dims);
  CHECK(run("sizing " + d + "e.mha --mask -o " + d + "h.mha --T_avg 10 --L_min 1 --medial " + d + "ma.mha") == 0);
  CHECK(dims_of(d + "h.mha") == v.dims);
  CHECK(dims_of(d + "ma.mha") == v.dims);
  CHECK(run("slice " + in + " --axis y --index 12 -o " + d + "s.png --overlay " + d + "e.mha --points " + d + "c.xyz --depth 3") == 0);
  CHECK(fs::file_size(d + "s.png") > 100);
  // Errors: exit code 2, no output left behind.
  CHECK(run("filter diffuse " + in + " -o " + d + "bad.mha --dt 10") == 2);
  CHECK(!fs::exists(d + "bad.mha"));
  CHECK(run("edges " + in + " -o " + d + "bad.mha --tissue liver") == 2);
  CHECK(run("slice " + in + " --axis w -o " + d + "bad.png") == 2);
  CHECK(run("distance " + d + "missing.mha -o " + d + "bad.mha") == 2);
  fs::remove_all(dir);
}
