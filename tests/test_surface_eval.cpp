// Tests of the MeshLab-comparison pipeline: MC + smoothing + QEM decimation of the phantom
// solids stay closed 2-manifolds at the face budget, and `vseg eval sdf` measures the distance
// to the exact solid surface in mm and voxels, in both directions.
#include <doctest/doctest.h>

#include "cli_runner.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <unistd.h>

#include "io/mesh_io.hpp"
#include "io/volume_io.hpp"
#include "surface/decimate.hpp"
#include "surface/marching_cubes.hpp"
#include "surface/mesh_topology.hpp"
#include "surface/smoothing.hpp"
#include "volume/phantom_solids.hpp"

using namespace vseg;
namespace fs = std::filesystem;

namespace {

using Run = vseg::testing::CliRun;
Run run(const std::string& args) { return vseg::testing::run_vseg(args); }

fs::path tmpdir() {
  fs::path d = fs::temp_directory_path() / ("vseg_surface_eval_" + std::to_string(::getpid()));
  fs::create_directories(d);
  return d;
}

// The whitespace-separated numbers after `key` on its line.
std::vector<double> row(const std::string& out, const std::string& key) {
  std::size_t p = out.find(key);
  REQUIRE_MESSAGE(p != std::string::npos, out);
  std::size_t e = out.find('\n', p);
  std::string line = out.substr(p + key.size(), e - p - key.size());
  std::vector<double> v;
  const char* s = line.c_str();
  char* end = nullptr;
  for (double x = std::strtod(s, &end); end != s; x = std::strtod(s, &end)) v.push_back(x), s = end;
  return v;
}

Grid cube_grid(std::int64_t n, double spacing) {
  Grid g;
  g.dims = {n, n, n};
  g.spacing = {spacing, spacing, spacing};
  g.origin = {-3.0, 1.5, 2.0};
  return g;
}

}  // namespace

TEST_CASE("decimate_qem: smoothed MC meshes of the six solids stay closed 2-manifolds within 1% of the budget") {
  const Grid g = cube_grid(40, 1.0);
  for (int k = 0; k < 6; ++k) {
    const SolidKind kind = SolidKind(k);
    CAPTURE(solid_name(kind));
    Volume<float> v = rasterize_solid(default_solid(kind, g), g);
    TriMesh mc = marching_cubes_closed(v, 0.5f);
    REQUIRE(analyze_topology(mc).closed_manifold());
    for (int arm = 0; arm < 3; ++arm) {
      TriMesh m = mc;
      if (arm == 1) taubin_smooth(m);
      if (arm == 2) hc_smooth(m);
      for (std::size_t target : {std::size_t(1500), std::size_t(400)}) {
        CAPTURE(arm);
        CAPTURE(target);
        DecimateParams p;
        p.target_faces = target;
        decimate_qem(m, p);  // successive budgets on the same mesh: 1500 then 400
        TopologyReport t = analyze_topology(m);
        CHECK(t.closed_manifold());
        CHECK(t.components == 1);
        CHECK(t.euler == 2);  // genus 0 kept
        CHECK(double(m.num_faces()) <= double(target) * 1.01);
        CHECK(double(m.num_faces()) >= double(target) * 0.99);
      }
    }
  }
}

TEST_CASE("vseg eval sdf: MC of a sphere is sub-voxel from the exact sphere, in mm and voxels, both directions") {
  fs::path d = tmpdir();
  const double h = 0.5;  // mm: voxel units must be mm / 0.5
  const Grid g = cube_grid(32, h);
  const Solid sphere = default_solid(SolidKind::sphere, g);
  write_volume((d / "s.nii").string(), rasterize_solid(sphere, g));
  TriMesh mc = marching_cubes_closed(rasterize_solid(sphere, g), 0.5f);
  write_tri_mesh((d / "mc.off").string(), mc);
  // A sphere shrunk by exactly 1 voxel: every sample is at 1 voxel (0.5 mm) from the surface.
  TriMesh shrunk = mc;
  for (std::size_t i = 0; i < shrunk.num_points(); ++i) {
    Vec3 p = shrunk.points[i] - sphere.center;
    double r = norm(p);
    shrunk.points.set(i, sphere.center + p * ((0.5 * sphere.size.x - h) / r));
  }
  write_tri_mesh((d / "shrunk.off").string(), shrunk);
  Run r = run("eval sdf " + (d / "mc.off").string() + " " + (d / "shrunk.off").string() + " --solid sphere --grid " +
              (d / "s.nii").string() + " --samples 20000 --both");
  REQUIRE_MESSAGE(r.code == 0, r.out);
  // first block: the MC mesh
  std::string first = r.out.substr(0, r.out.find("shrunk.off"));
  std::vector<double> f = row(first, "mesh->solid"), b = row(first, "solid->mesh");
  REQUIRE(f.size() == 7);
  REQUIRE(b.size() == 7);
  CHECK(f[0] >= 19000);
  CHECK(f[1] > 0);
  CHECK(f[1] < 0.1 * h);                                // MC of a 4x supersampled sphere: mean < 0.1 voxel
  CHECK(f[4] == doctest::Approx(f[1] / h).epsilon(1e-4));  // voxel column = mm / spacing
  CHECK(f[6] == doctest::Approx(f[3] / h).epsilon(1e-4));
  CHECK(b[1] < 0.1 * h);
  CHECK(b[3] < 0.5 * h);
  std::vector<double> hd = row(first, "hausdorff");
  CHECK(hd[0] == doctest::Approx(std::max(f[3], b[3])));
  // second block: the shrunk sphere, exactly one voxel away in both directions
  std::string second = r.out.substr(r.out.find("shrunk.off"));
  f = row(second, "mesh->solid");
  b = row(second, "solid->mesh");
  CHECK(f[4] == doctest::Approx(1.0).epsilon(0.01));
  CHECK(f[6] == doctest::Approx(1.0).epsilon(0.03));
  CHECK(b[4] == doctest::Approx(1.0).epsilon(0.03));  // chord error of the shrunk MC mesh
  CHECK(b[4] >= 0.999);

  Run bad = run("eval sdf " + (d / "mc.off").string() + " --solid torus --grid " + (d / "s.nii").string());
  CHECK(bad.code == 2);
  CHECK(bad.out.find("torus") != std::string::npos);
  fs::remove_all(d);
}

TEST_CASE("vseg surface mc on a generated sphere: a closed 2-manifold, decimated to the requested face count") {
  fs::path d = tmpdir();
  const std::string D = d.string() + "/";
  REQUIRE(run("phantom sphere -o " + D + "s.nii --size 40 --quiet").code == 0);
  const Grid g = grid_of(read_volume(D + "s.nii"));
  const double r = 0.5 * default_solid(SolidKind::sphere, g).size.x;  // mm; voxels are 1 mm
  const double area = 4 * 3.14159265358979 * r * r;

  Run mc = run("surface mc " + D + "s.nii --iso 0.5 -o " + D + "mc.off --quiet");
  REQUIRE_MESSAGE(mc.code == 0, mc.out);
  const TriMesh m = read_tri_mesh(D + "mc.off");
  const TopologyReport t = analyze_topology(m);
  CHECK(t.closed_manifold());
  CHECK(t.components == 1);
  CHECK(t.euler == 2);
  // marching cubes cuts about 3 triangles per mm^2 of surface at 1 mm voxels
  CHECK(double(m.num_faces()) > 2 * area);
  CHECK(double(m.num_faces()) < 4.5 * area);
  CHECK(signed_volume(m) == doctest::Approx(4.0 / 3.0 * 3.14159265358979 * r * r * r).epsilon(0.02));
  CHECK(mc.out.find("closed 2-manifold") != std::string::npos);

  // smoothed and decimated in the same command
  Run dec = run("surface mc " + D + "s.nii --iso 0.5 --smooth taubin --iterations 5 --faces 2000 -o " + D +
                "mc2000.ply --quiet");
  REQUIRE_MESSAGE(dec.code == 0, dec.out);
  const TriMesh m2 = read_tri_mesh(D + "mc2000.ply");
  CHECK(analyze_topology(m2).closed_manifold());
  CHECK(double(m2.num_faces()) <= 2000 * 1.01);
  CHECK(double(m2.num_faces()) >= 2000 * 0.99);

  // vseg decimate alone, on the marching-cubes mesh
  Run alone = run("decimate " + D + "mc.off --faces 500 --output " + D + "d500.off --quiet");
  REQUIRE_MESSAGE(alone.code == 0, alone.out);
  const TriMesh m3 = read_tri_mesh(D + "d500.off");
  const TopologyReport t3 = analyze_topology(m3);
  CHECK(t3.closed_manifold());
  CHECK(t3.euler == 2);
  CHECK(double(m3.num_faces()) <= 500 * 1.01);
  CHECK(double(m3.num_faces()) >= 500 * 0.99);
  CHECK(signed_volume(m3) == doctest::Approx(signed_volume(m)).epsilon(0.05));
  // without --faces: exit 2, nothing written
  CHECK(run("decimate " + D + "mc.off -o " + D + "none.off").code == 2);
  CHECK_FALSE(fs::exists(D + "none.off"));
  fs::remove_all(d);
}
