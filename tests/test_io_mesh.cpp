// Tests of the mesh I/O family (src/io/mesh_io.cpp and the *_io.cpp format files):
// exact round trips, closedness after STL welding, external readers (TetGen, VTK via
// python3) accepting what we write, and one bad-input case per reader class.
#include <doctest/doctest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "core/error.hpp"
#include "core/file_util.hpp"
#include "core/mesh.hpp"
#include "io/mesh_io.hpp"
#include "skip.hpp"

using namespace vseg;
namespace fs = std::filesystem;

namespace {

// A per-process scratch directory, removed when the program exits (also when only some
// test cases ran).
struct ScratchDir {
  fs::path path = fs::temp_directory_path() / ("vseg_test_io_mesh_" + std::to_string(::getpid()));
  ScratchDir() { fs::create_directories(path); }
  ~ScratchDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
};
fs::path test_dir() {
  static ScratchDir d;
  return d.path;
}
std::string tmp(const std::string& name) { return (test_dir() / name).string(); }

// Sign of the tet's volume: det(p1 - p0, p2 - p0, p3 - p0).
double orient(const Points& p, const std::uint32_t* t) {
  Vec3 a = p[t[0]], b = p[t[1]], c = p[t[2]], d = p[t[3]];
  double ux = b.x - a.x, uy = b.y - a.y, uz = b.z - a.z;
  double vx = c.x - a.x, vy = c.y - a.y, vz = c.z - a.z;
  double wx = d.x - a.x, wy = d.y - a.y, wz = d.z - a.z;
  return ux * (vy * wz - vz * wy) - uy * (vx * wz - vz * wx) + uz * (vx * wy - vy * wx);
}

// Kuhn subdivision of an n^3 grid of jittered points into 6 n^3 positive tets; region =
// octant label in {-1, 0, 3, 7}, two cell scalar fields. Coordinates use all 53 bits.
TetMesh grid_tets(int n, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> jit(-0.2, 0.2), val(-1e3, 1e3);
  TetMesh m;
  auto id = [n](int i, int j, int k) { return std::uint32_t(i + (n + 1) * (j + (n + 1) * k)); };
  for (int k = 0; k <= n; ++k)
    for (int j = 0; j <= n; ++j)
      for (int i = 0; i <= n; ++i)
        m.points.push_back({0.7 * i + jit(rng) + 0.1, 1.3 * j + jit(rng) - 5.0 / 3.0, 0.9 * k + jit(rng) + M_PI});
  const int perm[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
  const int labels[4] = {-1, 0, 3, 7};
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i)
        for (const auto& pa : perm) {
          int c[3] = {i, j, k};
          std::uint32_t t[4];
          t[0] = id(c[0], c[1], c[2]);
          for (int s = 0; s < 3; ++s) {
            ++c[pa[s]];
            t[s + 1] = id(c[0], c[1], c[2]);
          }
          if (orient(m.points, t) < 0) std::swap(t[0], t[1]);
          m.tet.insert(m.tet.end(), t, t + 4);
          m.region.push_back(labels[(i * 2 / n) + 2 * (k * 2 / n)]);
        }
  ScalarField a{"mean intensity", {}}, b{"variance", {}};
  for (std::size_t t = 0; t < m.num_tets(); ++t) a.values.push_back(val(rng)), b.values.push_back(val(rng) * 1e-7);
  m.cell_scalars = {a, b};
  return m;
}

// Regular icosahedron (radius ~ 2.1, off-centre), outward counter-clockwise faces.
TriMesh icosahedron() {
  const double g = (1 + std::sqrt(5.0)) / 2;
  const double v[12][3] = {{-1, g, 0}, {1, g, 0}, {-1, -g, 0}, {1, -g, 0}, {0, -1, g}, {0, 1, g},
                           {0, -1, -g}, {0, 1, -g}, {g, 0, -1}, {g, 0, 1}, {-g, 0, -1}, {-g, 0, 1}};
  const std::uint32_t f[20][3] = {{0, 11, 5}, {0, 5, 1}, {0, 1, 7}, {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
                                  {11, 10, 2}, {10, 7, 6}, {7, 1, 8}, {3, 9, 4}, {3, 4, 2}, {3, 2, 6}, {3, 6, 8},
                                  {3, 8, 9}, {4, 9, 5}, {2, 4, 11}, {6, 2, 10}, {8, 6, 7}, {9, 8, 1}};
  TriMesh m;
  for (auto& p : v) m.points.push_back({1.1 * p[0] + 0.1, 1.1 * p[1] - 1.0 / 3.0, 1.1 * p[2] + 1e-3});
  for (auto& t : f) m.tri.insert(m.tri.end(), t, t + 3);
  for (int t = 0; t < 20; ++t) m.face_label.push_back(t % 3 == 0 ? -2 : t % 3 == 1 ? 0 : 5);
  return m;
}

// Unit-ish cube, 8 points, 12 outward triangles.
TriMesh cube() {
  TriMesh m;
  for (int k = 0; k < 2; ++k)
    for (int j = 0; j < 2; ++j)
      for (int i = 0; i < 2; ++i) m.points.push_back({i * 0.3 - 0.05, j * 0.7 + 0.2, k * 1.1 - 0.6});
  // faces of the cube, corners counter-clockwise from outside
  const std::uint32_t q[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (auto& f : q) m.tri.insert(m.tri.end(), {f[0], f[1], f[2], f[0], f[2], f[3]});
  return m;
}

// Each undirected edge in exactly two faces, used once in each direction: every directed
// edge (a, b) occurs once and so does (b, a).
bool is_closed_oriented(const TriMesh& m) {
  std::vector<std::uint64_t> e;
  e.reserve(m.tri.size());
  for (std::size_t t = 0; t < m.num_faces(); ++t)
    for (int j = 0; j < 3; ++j) e.push_back(std::uint64_t(m.tri[3 * t + j]) << 32 | m.tri[3 * t + (j + 1) % 3]);
  std::sort(e.begin(), e.end());
  if (e.empty() || std::adjacent_find(e.begin(), e.end()) != e.end()) return false;
  for (std::uint64_t d : e)
    if (!std::binary_search(e.begin(), e.end(), (d << 32) | (d >> 32))) return false;
  return true;
}

bool same_bits(const Points& a, const Points& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t v = 0; v < a.size(); ++v)
    if (std::bit_cast<std::uint64_t>(a.x[v]) != std::bit_cast<std::uint64_t>(b.x[v]) ||
        std::bit_cast<std::uint64_t>(a.y[v]) != std::bit_cast<std::uint64_t>(b.y[v]) ||
        std::bit_cast<std::uint64_t>(a.z[v]) != std::bit_cast<std::uint64_t>(b.z[v]))
      return false;
  return true;
}

Points float_rounded(const Points& p);

// Same number of points and faces, and every corner of face f at the same place (bit-exact,
// or float-rounded for binary STL): indexing may differ.
bool same_corners(const TriMesh& r, const TriMesh& m, bool as_float) {
  if (r.num_points() != m.num_points() || r.num_faces() != m.num_faces()) return false;
  Points mp = as_float ? float_rounded(m.points) : m.points;
  for (std::size_t i = 0; i < m.tri.size(); ++i) {
    Vec3 a = r.points[r.tri[i]], b = mp[m.tri[i]];
    if (std::bit_cast<std::uint64_t>(a.x) != std::bit_cast<std::uint64_t>(b.x) ||
        std::bit_cast<std::uint64_t>(a.y) != std::bit_cast<std::uint64_t>(b.y) ||
        std::bit_cast<std::uint64_t>(a.z) != std::bit_cast<std::uint64_t>(b.z))
      return false;
  }
  return true;
}

Points float_rounded(const Points& p) {
  Points r = p;
  for (std::size_t v = 0; v < p.size(); ++v) r.set(v, {double(float(p.x[v])), double(float(p.y[v])), double(float(p.z[v]))});
  return r;
}

// The message of the vseg::Error thrown by f ("" if none).
template <class F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

// Runs a shell command; returns its exit status and stdout+stderr.
int run(const std::string& cmd, std::string& out) {
  std::string full = cmd + " 2>&1";
  FILE* p = ::popen(full.c_str(), "r");
  if (!p) return -1;
  char buf[4096];
  out.clear();
  std::size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) out.append(buf, n);
  int st = ::pclose(p);
  return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

void write_text(const std::string& path, const std::string& s) {
  fs::remove(path);  // overwriting by truncation can force a flush to disk on ext4
  std::ofstream f(path, std::ios::binary);
  f << s;
}

}  // namespace

// ---------------------------------------------------------------------------------------
// round trips
// ---------------------------------------------------------------------------------------

TEST_CASE("mesh_io: tet mesh round trip through .msh 4.1, .msh 2.2 and .mesh is bit-exact with labels") {
  TetMesh m = grid_tets(3, 11);
  CAPTURE(m.num_tets());
  for (int ver : {41, 22}) {
    for (const char* name : {"grid.msh", "grid.mesh"}) {
      if (ver == 22 && std::string(name) == "grid.mesh") continue;
      CAPTURE(name);
      CAPTURE(ver);
      MeshWriteOptions o;
      o.msh_version = ver;
      write_tet_mesh(tmp(name), m, o);
      TetMesh r = read_tet_mesh(tmp(name));
      CHECK(same_bits(r.points, m.points));
      CHECK(r.tet == m.tet);
      CHECK(r.region == m.region);  // includes labels 0 and -1 (not valid physical tags)
    }
  }
  // without labels: no physical groups, reads back without labels
  TetMesh u = m;
  u.region.clear();
  write_tet_mesh(tmp("nolabel.msh"), u);
  TetMesh r = read_tet_mesh(tmp("nolabel.msh"));
  CHECK(r.tet == u.tet);
  CHECK(r.region.empty());
}

TEST_CASE("mesh_io: .msh 4.1 physical tags equal positive region labels") {
  TetMesh m = grid_tets(2, 3);
  for (auto& r : m.region) r = r < 1 ? 2 : r;  // labels {2, 3, 7}
  write_tet_mesh(tmp("phys.msh"), m);
  std::string s = read_file_text(tmp("phys.msh"));
  CHECK(contains(s, "3 2 \"region_2\""));
  CHECK(contains(s, "3 7 \"region_7\""));
  CHECK(contains(s, "$Entities\n0 0 0 3\n"));
  // a physical group named by the user (not "region_<L>") gives label = physical tag
  std::string renamed = s;
  auto at = renamed.find("\"region_7\"");
  renamed.replace(at, 10, "\"white matter\"");
  write_text(tmp("phys2.msh"), renamed);
  TetMesh r = read_tet_mesh(tmp("phys2.msh"));
  CHECK(r.region == m.region);
}

TEST_CASE("mesh_io: triangle mesh round trips for every readable format") {
  TriMesh m = icosahedron();
  struct Case {
    const char* name;
    bool binary, labels, exact;
  };
  const Case cases[] = {{"ico.msh", false, true, true},       {"ico.mesh", false, true, true},
                        {"ico_b.ply", true, true, true},      {"ico_a.ply", false, true, true},
                        {"ico.obj", false, false, true},      {"ico.off", false, false, true},
                        {"ico_a.stl", false, false, true},    {"ico_b.stl", true, false, false}};
  for (const Case& c : cases) {
    std::string name = c.name;
    CAPTURE(name);
    MeshWriteOptions o;
    o.binary = c.binary;
    write_tri_mesh(tmp(c.name), m, o);
    TriMesh r = read_tri_mesh(tmp(c.name));
    if (!name.ends_with(".stl")) {
      CHECK(r.tri == m.tri);
      CHECK(same_bits(r.points, c.exact ? m.points : float_rounded(m.points)));
    } else {
      // STL stores corners, not indices: the welded points are numbered by first use
      CHECK(same_corners(r, m, !c.exact));
    }
    if (c.labels) CHECK(r.face_label == m.face_label);
    else CHECK(r.face_label.empty());
    CHECK(is_closed_oriented(r));
  }
  // .msh 2.2 is written too; our reader reads it back
  MeshWriteOptions o22;
  o22.msh_version = 22;
  write_tri_mesh(tmp("ico22.msh"), m, o22);
  TriMesh r = read_tri_mesh(tmp("ico22.msh"));
  CHECK(r.tri == m.tri);
  CHECK(r.face_label == m.face_label);
}

TEST_CASE("stl: closed cube and icosahedron stay closed after welding, binary and ASCII") {
  for (const TriMesh& m : {cube(), icosahedron()}) {
    REQUIRE(is_closed_oriented(m));
    for (bool bin : {true, false}) {
      CAPTURE(bin);
      MeshWriteOptions o;
      o.binary = bin;
      write_tri_mesh(tmp("closed.stl"), m, o);
      TriMesh r = read_tri_mesh(tmp("closed.stl"));
      CHECK(same_corners(r, m, bin));
      CHECK(is_closed_oriented(r));
    }
  }
}

TEST_CASE("stl: binary file whose header starts with 'solid' is read as binary") {
  TriMesh m = cube();
  write_tri_mesh(tmp("b.stl"), m);
  auto bytes = read_file_bytes(tmp("b.stl"));
  REQUIRE(bytes.size() == 84 + 50 * 12);
  const char* head = "solid cube exported by a CAD program";
  std::copy(head, head + std::strlen(head), bytes.begin());
  write_text(tmp("solid_binary.stl"), std::string(bytes.begin(), bytes.end()));
  TriMesh r = read_tri_mesh(tmp("solid_binary.stl"));
  CHECK(same_corners(r, m, true));
  CHECK(is_closed_oriented(r));
}

TEST_CASE("stl: -0.0 and +0.0 corners weld; several ASCII solids (any case) form one mesh") {
  std::string s =
      "solid a\nfacet normal 0 0 1\n outer loop\n vertex 0 0 0\n vertex 1 0 0\n vertex 0 1 0\n endloop\nendfacet\n"
      "endsolid a\nSOLID b\nFACET NORMAL 0 0 1\n outer loop\n vertex -0.0 0 0\n vertex 0 -1 0\n vertex 1 0 0\n endloop\n"
      "endfacet\nendsolid b\n";
  write_text(tmp("two.stl"), s);
  TriMesh r = read_tri_mesh(tmp("two.stl"));
  CHECK(r.num_faces() == 2);
  CHECK(r.num_points() == 4);
  CHECK(r.tri == std::vector<std::uint32_t>{0, 1, 2, 0, 3, 1});
}

TEST_CASE("ply: reads float32 big-endian binary with uint indices, extra properties and a quad") {
  // 4 vertices (float x y z + uchar red), one quad (uint count? uchar count, uint indices) + one int property
  std::string h =
      "ply\nformat binary_big_endian 1.0\ncomment test\nelement vertex 4\nproperty float x\nproperty float y\n"
      "property float z\nproperty uchar red\nelement face 1\nproperty int flags\nproperty list uchar uint vertex_indices\n"
      "end_header\n";
  std::string b = h;
  auto put_be = [&](const void* p, int n) {
    const unsigned char* c = static_cast<const unsigned char*>(p);
    for (int i = n - 1; i >= 0; --i) b.push_back(char(c[i]));
  };
  const float xyz[4][3] = {{0.1f, 0.2f, 0.3f}, {1.1f, 0.2f, 0.3f}, {1.1f, 1.2f, 0.3f}, {0.1f, 1.2f, -0.3f}};
  for (auto& v : xyz) {
    for (float c : v) put_be(&c, 4);
    b.push_back(char(200));
  }
  std::int32_t flags = -5;
  put_be(&flags, 4);
  b.push_back(4);
  for (std::uint32_t i : {0u, 1u, 2u, 3u}) put_be(&i, 4);
  write_text(tmp("be.ply"), b);
  TriMesh r = read_tri_mesh(tmp("be.ply"));
  REQUIRE(r.num_points() == 4);
  CHECK(r.points.x[1] == double(1.1f));
  CHECK(r.points.z[3] == double(-0.3f));
  CHECK(r.tri == std::vector<std::uint32_t>{0, 1, 2, 0, 2, 3});
}

TEST_CASE("obj: v/vt/vn corners, negative indices and polygons") {
  std::string s =
      "# comment\nmtllib x.mtl\no thing\nv 0 0 0\nv 1 0 0\nv 1 1 0 1.0\nv 0 1 0\nvt 0 0\nvn 0 0 1\n"
      "g grp\nusemtl m\nf 1/1/1 2/1/1 3/1/1 4/1/1\nf -4//1 -2//1 -1//1\nf 1/1 \\\n 2/1 4/1\n";
  write_text(tmp("forms.obj"), s);
  TriMesh r = read_tri_mesh(tmp("forms.obj"));
  CHECK(r.num_points() == 4);
  CHECK(r.tri == std::vector<std::uint32_t>{0, 1, 2, 0, 2, 3, 0, 2, 3, 0, 1, 3});
}

TEST_CASE("off: comments, counts on the keyword line, COFF colours and polygon faces") {
  std::string s = "COFF 5 2 0 # header\n# a comment line\n0 0 0 255 0 0 255\n1 0 0 0 255 0 255\n1 1 0 1 1 1 1\n"
                  "0 1 0 0 0 0 0\n0.5 0.5 1 0 0 0 0\n4 0 1 2 3 255 0 0\n3 0 1 4\n";
  write_text(tmp("c.off"), s);
  TriMesh r = read_tri_mesh(tmp("c.off"));
  CHECK(r.num_points() == 5);
  CHECK(r.points.z[4] == 1.0);
  CHECK(r.tri == std::vector<std::uint32_t>{0, 1, 2, 0, 2, 3, 0, 1, 4});
}

TEST_CASE("xyz: round trip is bit-exact; comments and blank lines skipped") {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1e6, 1e6);
  Points p;
  for (int i = 0; i < 500; ++i) p.push_back({u(rng), u(rng) * 1e-9, std::ldexp(u(rng), -1000)});
  p.push_back({-0.0, 5e-324, 1.7976931348623157e308});
  write_points_xyz(tmp("p.xyz"), p);
  Points r = read_points_xyz(tmp("p.xyz"));
  CHECK(same_bits(r, p));
  write_text(tmp("c.xyz"), "# header\n\n1 2 3\n  4\t5 6 0.5 # with a 4th column\n\n");
  Points c = read_points_xyz(tmp("c.xyz"));
  REQUIRE(c.size() == 2);
  CHECK(c[1].x == 4.0);
  CHECK(c[1].z == 6.0);
}

// ---------------------------------------------------------------------------------------
// external readers
// ---------------------------------------------------------------------------------------

TEST_CASE("tetgen: .node/.ele written by vseg are read by tetgen -r with all tets and regions" *
          doctest::skip(vseg::testing::skip_unless(fs::exists("/usr/bin/tetgen"), "/usr/bin/tetgen (Debian tetgen)"))) {
  TetMesh m = grid_tets(3, 5);
  write_tet_mesh(tmp("tg.ele"), m);
  CHECK(fs::exists(tmp("tg.node")));
  CHECK(fs::exists(tmp("tg.ele")));
  std::string out;
  // -r: reconstruct from .node/.ele; -A: keep region attributes; -F -N: no face / node output
  int rc = run("cd " + test_dir().string() + " && /usr/bin/tetgen -rAFN tg", out);
  CAPTURE(out);
  REQUIRE(rc == 0);
  CHECK(contains(out, "Mesh points: " + std::to_string(m.num_points())));
  CHECK(contains(out, "Mesh tetrahedra: " + std::to_string(m.num_tets())));
  CHECK_FALSE(contains(out, "nverted"));
  // TetGen writes the mesh back in its own convention: the same corners in the same order
  // (so our orientation is TetGen's) and the same region attribute per tet
  std::string ele = read_file_text(tmp("tg.1.ele"));
  std::istringstream in(ele);
  std::size_t nt, k, na;
  in >> nt >> k >> na;
  REQUIRE(nt == m.num_tets());
  REQUIRE(na == 1);
  std::size_t same_tets = 0, same_regions = 0;
  for (std::size_t t = 0; t < nt; ++t) {
    long long id, c[4];
    double attr;
    in >> id >> c[0] >> c[1] >> c[2] >> c[3] >> attr;
    bool same = true;
    for (int j = 0; j < 4; ++j) same &= c[j] == (long long)m.tet[4 * t + j] + 1;
    same_tets += same;
    same_regions += attr == double(m.region[t]);
  }
  CHECK(same_tets == nt);
  CHECK(same_regions == nt);
}

namespace {

// Loads a VTK file with python3's vtk module, dumping what it read; returns false (and
// skips) when python3 or vtk is missing.
const char* kVtkDump = R"PY(
import sys, vtk
def dump(fn, out):
  r = vtk.vtkXMLUnstructuredGridReader() if fn.endswith('.vtu') else vtk.vtkUnstructuredGridReader()
  r.SetFileName(fn)
  r.Update()
  g = r.GetOutput()
  with open(out, 'w') as f:
      f.write('%d %d\n' % (g.GetNumberOfPoints(), g.GetNumberOfCells()))
      for i in range(g.GetNumberOfPoints()):
          p = g.GetPoint(i)
          f.write('%r %r %r\n' % p)
      for c in range(g.GetNumberOfCells()):
          ids = g.GetCell(c).GetPointIds()
          f.write('%d %s\n' % (g.GetCellType(c), ' '.join(str(ids.GetId(j)) for j in range(ids.GetNumberOfIds()))))
      cd = g.GetCellData()
      f.write('%d\n' % cd.GetNumberOfArrays())
      for a in range(cd.GetNumberOfArrays()):
          arr = cd.GetArray(a)
          f.write('%s\n%s\n' % (arr.GetName(), arr.GetDataTypeAsString()))
          f.write(' '.join(repr(arr.GetTuple1(i)) for i in range(arr.GetNumberOfTuples())) + '\n')
for i in range(1, len(sys.argv)):
  dump(sys.argv[i], sys.argv[i] + '.dump')
)PY";

bool have_python_vtk() {
  static int ok = -1;
  if (ok < 0) {
    std::string out;
    ok = fs::exists("/usr/bin/python3") && run("/usr/bin/python3 -c 'import vtk'", out) == 0;
  }
  return ok == 1;
}

// Loads every file with VTK in one python3 process (one `import vtk`), writing FILE.dump.
void run_vtk_dump(const std::vector<std::string>& paths) {
  std::string script = tmp("dump.py");
  write_text(script, kVtkDump);
  std::string cmd = "/usr/bin/python3 " + script, out;
  for (const auto& p : paths) cmd += " " + p;
  int rc = run(cmd, out);
  CAPTURE(out);
  REQUIRE(rc == 0);
  CHECK_FALSE(contains(out, "ERROR"));  // VTK reports reader errors on stderr
}

// Checks that VTK read `path` back as mesh m (points bit-exact, cells, cell arrays).
template <class Mesh>
void check_vtk_dump(const std::string& path, const Mesh& m, const std::vector<std::uint32_t>& conn, int k, int type,
                    const std::vector<std::string>& names) {
  CAPTURE(path);
  std::ifstream in(path + ".dump");
  REQUIRE(in.good());
  std::size_t nv = 0, nc = 0;
  in >> nv >> nc;
  REQUIRE(nv == m.points.size());
  REQUIRE(nc == conn.size() / k);
  Points p;
  for (std::size_t v = 0; v < nv; ++v) {
    std::string a, b, c;
    in >> a >> b >> c;
    p.push_back({std::stod(a), std::stod(b), std::stod(c)});
  }
  CHECK(same_bits(p, m.points));
  bool cells_ok = true;
  for (std::size_t c = 0; c < nc; ++c) {
    int t;
    in >> t;
    cells_ok &= t == type;
    for (int j = 0; j < k; ++j) {
      std::uint32_t id;
      in >> id;
      cells_ok &= id == conn[k * c + j];
    }
  }
  CHECK(cells_ok);
  std::size_t na = 0;
  in >> na;
  REQUIRE(na == names.size());
  for (std::size_t a = 0; a < na; ++a) {
    std::string name, dtype;
    in >> std::ws;
    std::getline(in, name);
    std::getline(in, dtype);
    CHECK(name == names[a]);
    std::vector<double> vals(nc);
    for (auto& v : vals) {
      std::string s;
      in >> s;
      v = std::stod(s);
    }
    if constexpr (std::is_same_v<Mesh, TetMesh>) {
      if (a == 0) {
        CHECK(dtype == "int");
        bool same = true;
        for (std::size_t c = 0; c < nc; ++c) same &= vals[c] == double(m.region[c]);
        CHECK(same);
      } else {
        CHECK(dtype == "double");
        bool same = true;
        for (std::size_t c = 0; c < nc; ++c) same &= vals[c] == m.cell_scalars[a - 1].values[c];
        CHECK(same);
      }
    } else {
      CHECK(dtype == "int");
      bool same = true;
      for (std::size_t c = 0; c < nc; ++c) same &= vals[c] == double(m.face_label[c]);
      CHECK(same);
    }
  }
}

}  // namespace

TEST_CASE("vtk: VTK's own readers load our .vtu (raw, zlib, ascii) and .vtk (binary, ascii) exactly" *
          doctest::skip(vseg::testing::skip_unless(have_python_vtk(), "/usr/bin/python3 with vtk (Debian python3-vtk9)"))) {
  // 8^3 grid: 729 points (17 KB of Float64) and 3072 tets; the zlib case gets a 12^3 grid
  // so that its arrays span several 64 KiB blocks.
  TetMesh small = grid_tets(8, 21), big = grid_tets(12, 22);
  const std::vector<std::string> tet_names = {"region", "mean intensity", "variance"};
  struct Case {
    std::string name;
    bool binary, compress, use_big;
  };
  const Case tet_cases[] = {{"t_raw.vtu", true, false, false}, {"t_zlib.vtu", true, true, true},
                            {"t_ascii.vtu", false, false, false}, {"t_bin.vtk", true, false, false},
                            {"t_ascii.vtk", false, false, false}};
  const Case tri_cases[] = {{"s_raw.vtu", true, false, false}, {"s_zlib.vtu", true, true, false},
                            {"s_bin.vtk", true, false, false}, {"s_ascii.vtk", false, false, false}};
  TriMesh ico = icosahedron();
  std::vector<std::string> paths;
  for (const Case& c : tet_cases) {
    MeshWriteOptions o;
    o.binary = c.binary;
    o.compress = c.compress;
    write_tet_mesh(tmp(c.name), c.use_big ? big : small, o);
    paths.push_back(tmp(c.name));
  }
  for (const Case& c : tri_cases) {
    MeshWriteOptions o;
    o.binary = c.binary;
    o.compress = c.compress;
    write_tri_mesh(tmp(c.name), ico, o);
    paths.push_back(tmp(c.name));
  }
  run_vtk_dump(paths);
  for (const Case& c : tet_cases) {
    const TetMesh& m = c.use_big ? big : small;
    check_vtk_dump(tmp(c.name), m, m.tet, 4, 10, tet_names);
  }
  for (const Case& c : tri_cases) check_vtk_dump(tmp(c.name), ico, ico.tri, 3, 5, {"face_label"});
}

// /usr/bin/gmsh, or the binary named by VSEG_GMSH
static std::string gmsh_path() {
  const char* env = std::getenv("VSEG_GMSH");
  return env && *env ? env : "/usr/bin/gmsh";
}

TEST_CASE("gmsh: Gmsh reads our .msh 4.1 / 2.2 and .mesh and writes back the same mesh and physical groups" *
          doctest::skip(vseg::testing::skip_unless(fs::exists(gmsh_path()), "gmsh (Debian gmsh, or VSEG_GMSH)"))) {
  const std::string gmsh = gmsh_path();
  TetMesh m = grid_tets(3, 8);
  std::map<std::int32_t, std::size_t> hist;
  for (auto r : m.region) ++hist[r];
  for (int ver : {41, 22}) {
    CAPTURE(ver);
    MeshWriteOptions o;
    o.msh_version = ver;
    write_tet_mesh(tmp("g.msh"), m, o);
    std::string out;
    int rc = run(gmsh + " " + tmp("g.msh") + " -0 -save -format msh41 -o " + tmp("g_back.msh"), out);
    CAPTURE(out);
    REQUIRE(rc == 0);
    CHECK_FALSE(contains(out, "Error"));
    TetMesh r = read_tet_mesh(tmp("g_back.msh"));
    CHECK(r.num_points() == m.num_points());
    CHECK(r.num_tets() == m.num_tets());
    std::map<std::int32_t, std::size_t> h;
    for (auto x : r.region) ++h[x];
    CHECK(h == hist);  // physical tags and names survived Gmsh
  }
  write_tet_mesh(tmp("g.mesh"), m);
  std::string out;
  int rc = run(gmsh + " " + tmp("g.mesh") + " -0 -save -format msh41 -o " + tmp("gm_back.msh"), out);
  CAPTURE(out);
  REQUIRE(rc == 0);
  TetMesh r = read_tet_mesh(tmp("gm_back.msh"));
  CHECK(r.num_tets() == m.num_tets());
  CHECK(r.num_points() == m.num_points());  // Gmsh prints 16 digits: not bit-exact
}

TEST_CASE("off/stl: the Stanford bunny (data/bunny00.off) reads closed and survives a binary STL round trip" *
          doctest::skip(vseg::testing::skip_unless(!vseg::testing::sample_data("bunny00.off").empty(),
                                                   "data/bunny00.off (tools/get_sample_data)"))) {
  const std::string path = vseg::testing::sample_data("bunny00.off");
  TriMesh b = read_tri_mesh(path);
  CHECK(b.num_points() == 37706);
  CHECK(b.num_faces() == 75408);
  CHECK(is_closed_oriented(b));
  write_tri_mesh(tmp("bunny.stl"), b);
  TriMesh s = read_tri_mesh(tmp("bunny.stl"));
  CHECK(same_corners(s, b, true));
  CHECK(is_closed_oriented(s));
}

// ---------------------------------------------------------------------------------------
// bad input
// ---------------------------------------------------------------------------------------

TEST_CASE("mesh_io: bad input names the file and the problem") {
  auto bad = [](const std::string& name, const std::string& content) {
    write_text(tmp(name), content);
    return error_of([&] {
      if (name.ends_with(".xyz")) read_points_xyz(tmp(name));
      else if (name.ends_with(".tet.mesh") || name.ends_with(".tet.msh")) read_tet_mesh(tmp(name));
      else read_tri_mesh(tmp(name));
    });
  };
  std::string e;
  // STL
  e = bad("trunc.stl", std::string(60, 'x'));
  CHECK(contains(e, tmp("trunc.stl")));
  CHECK(contains(e, "truncated"));
  {
    write_tri_mesh(tmp("full.stl"), cube());
    std::string b = read_file_text(tmp("full.stl"));
    e = bad("cut.stl", b.substr(0, b.size() - 7));
    CHECK(contains(e, "truncated"));
    CHECK(contains(e, "declares 12 facets"));
    std::string nanb = b;
    float nanv = std::nanf("");
    std::memcpy(&nanb[84 + 50 * 3 + 12 + 4], &nanv, 4);
    e = bad("nan.stl", nanb);
    CHECK(contains(e, "facet 4: non-finite"));
  }
  e = bad("poly.stl", "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nvertex 1 1 0\n");
  CHECK(contains(e, "facet 1"));
  CHECK(contains(e, "more than 3 vertices"));
  e = bad("noend.stl", "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\n");
  CHECK(contains(e, "without 'endsolid'"));
  e = bad("word.stl", "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 zero 0\n");
  CHECK(contains(e, "line 4: expected a number for vertex y, found 'zero'"));
  e = bad("long.stl", std::string(80, 'x') + std::string("\1\0\0\0", 4) + std::string(60, 'y'));
  CHECK(contains(e, "not an STL file: 144 bytes, but a binary STL declaring 1 facets has 134"));
  // PLY
  e = bad("magic.ply", "plx\nformat ascii 1.0\nend_header\n");
  CHECK(contains(e, tmp("magic.ply") + ": not a PLY file"));
  e = bad("range.ply",
          "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
          "element face 2\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n3 0 1 3\n");
  CHECK(contains(e, "face 2: vertex index 3 out of range (3 vertices)"));
  e = bad("tr.ply",
          "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty double x\nproperty double y\n"
          "property double z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n" + std::string(50, '\0'));
  CHECK(contains(e, "truncated file (3 'vertex' records declared, 50 bytes of data follow)"));
  e = bad("tr2.ply",
          "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty double x\nproperty double y\n"
          "property double z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n" +
          std::string(72, '\0') + std::string("\3\0\0\0\0", 5));
  CHECK(contains(e, "truncated file (data ends inside face 1)"));
  e = bad("fmt.ply", "ply\nformat binary_middle_endian 1.0\nend_header\n");
  CHECK(contains(e, "unsupported variant"));
  e = bad("inf.ply",
          "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\n"
          "element face 0\nproperty list uchar int vertex_indices\nend_header\n0 inf 0\n");
  CHECK(contains(e, "vertex 1: non-finite"));
  // OBJ
  e = bad("r.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 2 4\n");
  CHECK(contains(e, tmp("r.obj") + ": line 5: face 2: vertex index 4 out of range (3 vertices defined so far)"));
  e = bad("zero.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n");
  CHECK(contains(e, "vertex index 0 out of range"));
  e = bad("nan.obj", "v 0 0 0\nv nan 0 0\n");
  CHECK(contains(e, "line 2: non-finite"));
  e = bad("short.obj", "v 0 0\n");
  CHECK(contains(e, "line 1: vertex with fewer than 3 coordinates"));
  e = bad("empty.obj", "# nothing\n\n");
  CHECK(contains(e, "no vertices or faces"));
  // OFF
  e = bad("n.off", "OFF\n3 1 0\n0 0 0\n1 inf 0\n0 1 0\n3 0 1 2\n");
  CHECK(contains(e, "vertex 2 (line 4): non-finite coordinate"));
  e = bad("m.off", "PFF\n3 1 0\n");
  CHECK(contains(e, "not an OFF file"));
  e = bad("t.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n");
  CHECK(contains(e, "truncated file"));
  e = bad("i.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 9\n");
  CHECK(contains(e, "face 1: vertex index 9 out of range (3 vertices)"));
  e = bad("b.off", "OFF BINARY\n");
  CHECK(contains(e, "unsupported variant: binary OFF"));
  // MEDIT
  e = bad("m.mesh", "MeshVersion 2\n");
  CHECK(contains(e, "not a MEDIT .mesh file"));
  e = bad("d.tet.mesh", "MeshVersionFormatted 2\nDimension 2\n");
  CHECK(contains(e, "unsupported variant: Dimension 2"));
  e = bad("i.tet.mesh", "MeshVersionFormatted 2\nDimension 3\nVertices\n4\n0 0 0 0\n1 0 0 0\n0 1 0 0\n0 0 1 0\n"
                        "Tetrahedra\n2\n1 2 3 4 1\n1 2 3 5 1\nEnd\n");
  CHECK(contains(e, "tetrahedron 2: vertex index 5 out of range (4 vertices, indices start at 1)"));
  e = bad("t.tet.mesh", "MeshVersionFormatted 2\nDimension 3\nVertices\n4\n0 0 0 0\n1 0 0 0\n");
  CHECK(contains(e, "truncated file (expected vertex x)"));
  e = bad("n.tet.mesh", "MeshVersionFormatted 2\nDimension 3\nVertices\n1\n0 nan 0 0\n");
  CHECK(contains(e, "line 5: non-finite value for vertex y"));
  e = bad("k.tet.mesh", "MeshVersionFormatted 2\nDimension 3\nFoo\n1\n");
  CHECK(contains(e, "unsupported keyword 'Foo'"));
  // Gmsh
  e = bad("m.tet.msh", "$Foo\n$EndFoo\n");
  CHECK(contains(e, "not a Gmsh .msh file"));
  e = bad("v.tet.msh", "$MeshFormat\n3.0 0 8\n$EndMeshFormat\n");
  CHECK(contains(e, "unsupported .msh version 3.0"));
  e = bad("bin.tet.msh", "$MeshFormat\n4.1 1 8\n");
  CHECK(contains(e, "unsupported variant: binary .msh"));
  {
    write_tet_mesh(tmp("ok.msh"), grid_tets(1, 1));
    std::string s = read_file_text(tmp("ok.msh"));
    e = bad("cut.tet.msh", s.substr(0, s.find("$EndElements") - 10));
    CHECK(contains(e, "truncated file"));
    std::string s2 = s;
    auto p = s2.find("\n1 1 2 ", s2.find("$Elements"));  // first tet
    REQUIRE(p != std::string::npos);
    s2.replace(p, 7, "\n1 1 99 ");
    e = bad("node.tet.msh", s2);
    CHECK(contains(e, "tet element 1: node tag 99 is not defined in $Nodes"));
  }
  e = bad("n.tet.msh", "$MeshFormat\n4.1 0 8\n$EndMeshFormat\n$Nodes\n1 1 1 1\n3 1 0 1\n1\n0 0 -inf\n$EndNodes\n");
  CHECK(contains(e, "line 8: non-finite value for node z"));
  // XYZ
  e = bad("few.xyz", "1 2 3\n# c\n\n4 5\n");
  CHECK(contains(e, tmp("few.xyz") + ": line 4: expected 3 numbers (x y z), found 2"));
  e = bad("word.xyz", "1 2 3\n1 two 3\n");
  CHECK(contains(e, "line 2: expected a number, found 'two'"));
  e = bad("nan.xyz", "1 2 nan\n");
  CHECK(contains(e, "line 1: non-finite"));
  // missing file, unknown extension
  e = error_of([] { read_tri_mesh(tmp("missing.stl")); });
  CHECK(contains(e, "cannot open"));
  e = error_of([] { read_tri_mesh(tmp("x.abc")); });
  CHECK(contains(e, "unsupported triangle mesh input format '.abc'"));
  e = error_of([] { write_tet_mesh(tmp("x.stl"), grid_tets(1, 1)); });
  CHECK(contains(e, "unsupported tet mesh output format '.stl'"));
}

TEST_CASE("mesh_io: truncated and corrupted files give vseg::Error or a valid mesh, never a crash") {
  // Every reader, on every prefix length of a valid file (sampled) and on random byte
  // corruptions, must either throw vseg::Error or return a mesh whose indices are in range.
  TriMesh ico = icosahedron();
  TetMesh grid = grid_tets(1, 9);
  struct Src {
    std::string name;
    bool tet, binary;
    int msh_version;
  };
  const Src srcs[] = {{"f_b.stl", false, true, 41}, {"f_a.stl", false, false, 41}, {"f_b.ply", false, true, 41},
                      {"f_a.ply", false, false, 41}, {"f.obj", false, false, 41},  {"f.off", false, false, 41},
                      {"f.mesh", false, false, 41},  {"f41.msh", true, false, 41}, {"f22.msh", true, false, 22},
                      {"ft.mesh", true, false, 41}};
  std::mt19937 rng(1234);
  std::size_t errors = 0, ok = 0, bad_index = 0, other = 0;
  for (const Src& s : srcs) {
    MeshWriteOptions o;
    o.binary = s.binary;
    o.msh_version = s.msh_version;
    if (s.tet) write_tet_mesh(tmp(s.name), grid, o);
    else write_tri_mesh(tmp(s.name), ico, o);
    std::string full = read_file_text(tmp(s.name));
    std::vector<std::string> variants;
    for (int i = 0; i < 60; ++i) variants.push_back(full.substr(0, full.size() * i / 60));
    for (int i = 0; i < 60; ++i) {
      std::string c = full;
      for (int k = 0; k < 3; ++k) c[rng() % c.size()] = char(rng() % 256);
      variants.push_back(c);
    }
    std::string path = tmp("fuzz_" + s.name);
    for (const std::string& v : variants) {
      write_text(path, v);
      try {
        if (s.tet) {
          TetMesh m = read_tet_mesh(path);
          for (auto q : m.tet) bad_index += q >= m.num_points();
        } else {
          TriMesh m = read_tri_mesh(path);
          for (auto q : m.tri) bad_index += q >= m.num_points();
        }
        ++ok;
      } catch (const Error&) {
        ++errors;
      } catch (...) {
        ++other;
      }
    }
  }
  CAPTURE(ok);
  CHECK(errors > 0);
  CHECK(other == 0);
  CHECK(bad_index == 0);
}

TEST_CASE("mesh_io: invalid meshes are refused before anything is written") {
  TetMesh m = grid_tets(1, 2);
  m.tet[5] = 100;
  std::string e = error_of([&] { write_tet_mesh(tmp("badidx.vtu"), m); });
  CHECK(contains(e, "tet 1 references point 100 but the mesh has 8 points"));
  CHECK_FALSE(fs::exists(tmp("badidx.vtu")));
  TetMesh r = grid_tets(1, 2);
  r.region.pop_back();
  e = error_of([&] { write_tet_mesh(tmp("badreg.msh"), r); });
  CHECK(contains(e, "region has 5 entries for 6 tets"));
  TriMesh t = cube();
  t.points.x[3] = std::nan("");
  e = error_of([&] { write_tri_mesh(tmp("badpt.stl"), t); });
  CHECK(contains(e, "point 3 has a non-finite coordinate"));
  CHECK_FALSE(fs::exists(tmp("badpt.stl")));
  for (auto& entry : fs::directory_iterator(test_dir()))
    CHECK(entry.path().filename().string().find(".tmp.") == std::string::npos);
}

