// The method on degenerate input (issue 16): `vseg mesh` and `vseg run` on volumes the method
// was not made for. Each either gives a valid result or exits 2 with one line that names the
// input and says why, leaving no output behind; never a crash, a hang or an empty file.
// A valid result: the mesh file reads back, its tets are all oriented alike (exact orient3d),
// conform (tet_adjacency), and their volumes add up to the image box's (the voxel centres' box,
// mapped by spacing and direction); `vseg run` also writes a label volume on the input's grid.
// The expected outcome of each case is pinned (docs/reliability.md has the table), so that a
// change of behaviour shows here.
#include <doctest/doctest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "cli_runner.hpp"
#include "core/file_util.hpp"
#include "delaunay/predicates.hpp"
#include "io/json.hpp"
#include "io/mesh_io.hpp"
#include "io/volume_io.hpp"
#include "mesh/tet_adjacency.hpp"
#include "scratch_dir.hpp"

namespace fs = std::filesystem;
using namespace vseg;
using vseg::testing::Scratch;
using vseg::testing::run_vseg_split;
using vseg::testing::shell_quote;

namespace {

// A sphere of 1000 in 0 (radius 0.3 of the grid's smallest side) on a grid of dims n.
Volume<float> sphere(std::int64_t nx, std::int64_t ny, std::int64_t nz) {
  Volume<float> v(nx, ny, nz, 0.f);
  const double r = 0.3 * double(std::min({nx, ny, nz}));
  for (std::int64_t k = 0; k < nz; ++k)
    for (std::int64_t j = 0; j < ny; ++j)
      for (std::int64_t i = 0; i < nx; ++i) {
        const double x = double(i) - 0.5 * double(nx - 1), y = double(j) - 0.5 * double(ny - 1),
                     z = double(k) - 0.5 * double(nz - 1);
        if (x * x + y * y + z * z <= r * r) v(i, j, k) = 1000.f;
      }
  return v;
}

// Writes v as raw + JSON at dir/name.raw; `edit` may change the sidecar (geometry the writer
// refuses, such as a zero spacing).
template <class T>
fs::path write_case(const fs::path& dir, const std::string& name, const Volume<T>& v,
                    void (*edit)(Json&) = nullptr) {
  const fs::path raw = dir / (name + ".raw");
  write_volume(raw.string(), v);
  if (edit) {
    const fs::path js = dir / (name + ".json");
    Json j = Json::parse(read_file_text(js.string()), js.string());
    edit(j);
    write_file_atomic(js.string(), j.dump(2));
  }
  return raw;
}

// The tet mesh at path is a valid covering of `grid`'s box (header).
void check_covering_mesh(const fs::path& path, const Grid& grid) {
  const TetMesh m = read_tet_mesh(path.string());
  REQUIRE(m.num_tets() > 0);
  int sign = 0;
  double volume = 0;
  for (std::size_t t = 0; t < m.num_tets(); ++t) {
    double p[4][3];
    for (int c = 0; c < 4; ++c) {
      const Vec3 q = m.points[m.tet[4 * t + std::size_t(c)]];
      p[c][0] = q.x, p[c][1] = q.y, p[c][2] = q.z;
    }
    const double o = orient3d(p[0], p[1], p[2], p[3]);
    REQUIRE(o != 0);
    const int s = o > 0 ? 1 : -1;
    if (sign == 0) sign = s;
    REQUIRE(s == sign);
    const Vec3 a{p[0][0], p[0][1], p[0][2]}, b{p[1][0], p[1][1], p[1][2]}, c{p[2][0], p[2][1], p[2][2]},
        d{p[3][0], p[3][1], p[3][2]};
    volume += std::fabs(dot(b - a, cross(c - a, d - a))) / 6;
  }
  CHECK_NOTHROW(tet_adjacency(m));
  Mat3 a = grid.index_to_world_matrix();
  const double box = std::fabs(determinant(a)) * double(grid.dims[0] - 1) * double(grid.dims[1] - 1) *
                     double(grid.dims[2] - 1);
  CHECK(volume == doctest::Approx(box).epsilon(1e-9));
}

struct Case {
  std::string name;
  fs::path input;
  Grid grid;          // the input's (for the checks of a valid result)
  bool labels;        // vseg mesh --labels
  int mesh_code, run_code;
  std::string why;    // in the error line of an exit 2
};

// One command on one case: the pinned outcome, then its checks.
void check_outcome(const Case& c, const std::string& command, int expected, const fs::path& out) {
  CAPTURE(c.name);
  CAPTURE(command);
  const std::string args = command + " " + shell_quote(c.input.string()) + (c.labels && command == "mesh" ? " --labels" : "") +
                           " -o " + shell_quote(out.string()) + " --quiet";
  const vseg::testing::CliRunSplit r = run_vseg_split(args);
  CAPTURE(r.err);
  MESSAGE(c.name << ", vseg " << command << ": exit " << r.code << (r.code == 2 ? ": " + r.err.substr(0, r.err.find('\n')) : ""));
  CHECK(r.code == expected);
  if (r.code != expected) return;
  if (r.code == 2) {
    // One line, naming the input file and the cause; nothing written.
    std::string line = r.err;
    while (!line.empty() && line.back() == '\n') line.pop_back();
    CHECK(line.find('\n') == std::string::npos);
    CHECK(line.find(c.input.stem().string()) != std::string::npos);
    CHECK(line.find(c.why) != std::string::npos);
    CHECK_FALSE(fs::exists(out));
    return;
  }
  if (command == "mesh") {
    check_covering_mesh(out, c.grid);
    return;
  }
  check_covering_mesh(out / "mesh.msh", c.grid);
  const AnyVolume labels = read_volume((out / "labels.nii.gz").string());
  CHECK(grid_of(labels).dims == c.grid.dims);
  CHECK(fs::exists(out / "report.json"));
}

}  // namespace

TEST_CASE("vseg mesh and vseg run on degenerate volumes: a valid covering mesh, or exit 2 with one line naming the input") {
  Scratch s("vseg_degenerate");
  std::vector<Case> cases;
  const auto add = [&](const std::string& name, const fs::path& in, const Grid& g, bool labels, int mesh_code,
                       int run_code, const std::string& why) {
    cases.push_back({name, in, g, labels, mesh_code, run_code, why});
  };
  const std::string no_edges = "no image edges";
  {
    const Volume<float> v(24, 24, 24, 100.f);
    add("constant", write_case(s.dir, "constant", v), v.grid(), false, 2, 2, no_edges);
  }
  {
    const Volume<std::uint8_t> v(24, 24, 24, 0);
    add("zero_labels", write_case(s.dir, "zero_labels", v), v.grid(), true, 2, 2, "");  // mesh: a single label; run: no edges
  }
  {
    const Volume<float> v(1, 1, 1, 1000.f);
    add("one_voxel", write_case(s.dir, "one_voxel", v), v.grid(), false, 2, 2, "grid is flat");
  }
  {
    Volume<float> v(1, 1, 64, 0.f);
    for (std::int64_t k = 32; k < 64; ++k) v(0, 0, k) = 1000.f;
    add("line", write_case(s.dir, "line", v), v.grid(), false, 2, 2, "grid is flat");
  }
  {
    Volume<float> v(48, 48, 1, 0.f);
    for (std::int64_t j = 0; j < 48; ++j)
      for (std::int64_t i = 0; i < 48; ++i)
        if ((i - 23.5) * (i - 23.5) + (j - 23.5) * (j - 23.5) < 15 * 15) v(i, j, 0) = 1000.f;
    add("slab", write_case(s.dir, "slab", v), v.grid(), false, 2, 2, "grid is flat");
  }
  {
    Volume<float> v = sphere(24, 24, 24);
    v(3, 4, 5) = std::nanf("");
    v(10, 10, 10) = INFINITY;
    add("nan_inf", write_case(s.dir, "nan_inf", v), v.grid(), false, 2, 2, "NaN or infinite");
  }
  {
    const Volume<float> v = sphere(24, 24, 24);
    add("spacing_zero", write_case(s.dir, "spacing_zero", v, [](Json& j) { j.set("spacing", Json::array({0.0, 1.0, 1.0})); }),
        v.grid(), false, 2, 2, "spacing");
    add("spacing_negative",
        write_case(s.dir, "spacing_negative", v, [](Json& j) { j.set("spacing", Json::array({1.0, -1.0, 1.0})); }),
        v.grid(), false, 2, 2, "spacing");
  }
  {
    Volume<float> v = sphere(24, 24, 24);
    v.direction = Mat3::identity();
    v.direction(0, 1) = 0.3;  // a shear: the j axis leans towards x
    add("sheared", write_case(s.dir, "sheared", v), v.grid(), false, 0, 0, "");
  }
  {
    Volume<float> v = sphere(40, 40, 8);
    v.spacing = {0.1, 0.1, 10};
    add("anisotropic", write_case(s.dir, "anisotropic", v), v.grid(), false, 2, 2, no_edges);
  }
  {
    Volume<float> v(24, 24, 24, 0.f);
    v(12, 12, 12) = 1000.f;
    add("bright_voxel", write_case(s.dir, "bright_voxel", v), v.grid(), false, 2, 2, no_edges);
  }
  {
    Volume<float> v(24, 24, 24, 0.f);
    std::mt19937_64 rng(7);
    std::normal_distribution<float> n(40.f, 300.f);
    for (float& x : v.data) x = n(rng);
    add("noise", write_case(s.dir, "noise", v), v.grid(), false, 0, 0, "");
  }
  {
    const Volume<float> v = sphere(24, 24, 24);
    add("sphere", write_case(s.dir, "sphere", v), v.grid(), false, 0, 0, "");
  }
  for (const Case& c : cases) {
    check_outcome(c, "mesh", c.mesh_code, s.dir / (c.name + "_mesh.msh"));
    check_outcome(c, "run", c.run_code, s.dir / (c.name + "_run"));
  }
}
