// Benchmark of the mesher (issue 13: src/mesh, `vseg mesh`): what the pipeline's stages
// filter_stage -> feature_stage -> sizing_stage -> initial_mesh_stage -> adapted_mesh_stage
// (src/vseg/stages.hpp) produce, measured against the goals of issue 13. The mesh is
// AdaptedMeshStage::mesh, so whatever adapted_mesh_stage runs (the adaptation loop, and the
// sliver removal once it is in) is what is measured; this program meshes nothing itself.
//
//   build/bin/bench_mesher [--quick] [--runs N] [--samples N] [--cranium PATH] [--no-speed]
//                          [--no-solids] [--solid NAME]... [--setting K:T_avg:L_min]...
//                          [--edge-smoothing] [--corner-refine] [--creases] [--depth-tolerance V] [--no-sweep]
//
//   --quick     a smoke run: one solid (sphere), one setting, 50000 samples; no head phantom,
//               no Cranium, no speed run (their goals print "not measured")
//   --runs N    timed runs of the speed goal (median; default 3)
//   --samples N surface samples per direction and mesh for the distances (default 200000)
//   --no-speed  leave out the speed run
//   --no-solids leave out the six solids (quality, covering and speed on the head and Cranium only)
//   --solid NAME / --setting K:T_avg:L_min   (repeatable) these solids / settings only, and
//               no head phantom, Cranium or speed run (for exploring the settings)
//   --no-sweep  leave out the head phantom and Cranium at K = 0.7 and 0.9 (info rows beside the
//               default K = 0.8: how much their quality moves with the sizing field)
//   --edge-smoothing  PipelineParams::edge_smoothing on (volume/edge_smoothing.hpp) for every
//               input (the speed run: vseg mesh --edge-smoothing)
//   --corner-refine   PipelineParams::corner_refine on (volume/corner_refine.hpp) likewise
//   --creases         PipelineParams::creases on (volume/creases.hpp) likewise
//   --depth-tolerance V  PipelineParams::depth_tolerance (the mesher's depth refinement, mesh/depth_refine.hpp) likewise
//
// Inputs
//   The six solids of src/volume/phantom_solids.hpp (box, cylinder, cone, hemisphere,
//   pyramid, sphere) on 128^3 voxels of 1 mm, placed by default_solid, rasterised clean
//   (partial volume, 4^3 sub-cells, no blur, no noise) as 0 outside / 1000 inside, with one
//   tissue window 0..1000 (gamma 1, Canny defaults) for the tissue-selective edges; the
//   other PipelineParams at their defaults. Four settings of (K, T_avg, L_min), chosen by
//   measuring, give roughly 5k, 12k, 25k and 50k surface faces (each row prints its count).
//   The head phantom (`phantom:head`, the pipeline's defaults) and the real Cranium CT
//   (data/Cranium.inv3 from tools/get_sample_data; skipped with a printed line when missing),
//   both with the default PipelineParams (--tissue bone,soft).
//
// Measures and goals (issue 13, "done when")
//   Covering, every input: sum of |tet volume| = volume of the box spanned by the voxel
//     centres (index 0..dims-1 on each axis), relative error <= 1e-9, and no tet with exact
//     orient3d <= 0 (src/delaunay/predicates.hpp).
//   Boundary fidelity, six solids x four settings: tets are labelled 1 when the solid's exact
//     signed distance at their centroid is < 0 (so that meshing is measured apart from
//     clustering), and the surface of label 1 (mesh/region_surface.hpp; faces on the box
//     dropped, there are none) is compared with the baseline: marching cubes of the same
//     image at 500 (marching_cubes_closed), Taubin with its defaults (as bone_surface_stage),
//     decimate_qem to the same face count. Both surfaces go through the same code:
//       mesh -> truth: |signed_distance| at area-uniform samples of the mesh (sdf_distance),
//                      and at its vertices for the maximum;
//       truth -> mesh: analytic area-uniform samples of the exact surface (each solid's faces,
//                      caps and curved parts sampled in closed form; their |sdf| is printed
//                      as a check) measured against the mesh (sample_distance).
//     mean = average of the two directions' means, Hausdorff = larger of the two maxima.
//     Under each row, for the Hausdorff's causes (info): how many of the surface's vertices lie
//     more than 0.1 / 0.5 mm off the exact surface, and the sliver removal's conformity step
//     (mesh/improve.hpp): crossing edges found, removed, split, skipped, left.
//       goal: mean <= baseline's, every row
//       goal: Hausdorff <= baseline's, every row; <= 0.5 x baseline's on box, pyramid, cone
//       goal: >= 95% of the surface's triangles have all three angles >= 30 deg
//             (the baseline has ~77%; printed beside)
//   Quality, every tet counted (tet_mesh_quality), on the 24 solid meshes, the head phantom
//   and Cranium:
//       goal: min dihedral >= 15 deg
//       goal: >= 99.5% of the tets have min dihedral >= 30 deg
//   Speed: `vseg mesh data/Cranium.inv3 --tissue bone,soft -o X.vtu` on 2 threads
//     (OMP_NUM_THREADS=2), the built binary (beside this program, else VSEG_SOURCE_DIR/build*/bin)
//     run as a subprocess, median wall time of --runs runs:
//       goal: <= 15 s
// At the end, a table of the goals: the figure measured and pass / MISS. Nothing here is
// tuned to pass; the bench only measures.
#include <omp.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "bench_common.hpp"
#include "core/mesh.hpp"
#include "core/report.hpp"
#include "delaunay/predicates.hpp"
#include "delaunay/quality.hpp"
#include "mesh/region_surface.hpp"
#include "mesh/tet_adjacency.hpp"
#include "surface/decimate.hpp"
#include "surface/marching_cubes.hpp"
#include "surface/smoothing.hpp"
#include "surface/surface_distance.hpp"
#include "volume/phantom_solids.hpp"
#include "volume/tissue_edges.hpp"
#include "vseg/stages.hpp"

using namespace vseg;
using namespace vseg::bench;

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr int kThreads = 2;

struct Setting {
  double K, T_avg, L_min;
};

std::string setting_name(const Setting& s) {
  char b[96];
  std::snprintf(b, sizeof b, "K%g_T%g_L%g", s.K, s.T_avg, s.L_min);
  return b;
}

// ---- analytic samples of a solid's exact surface ------------------------------------------

// splitmix64: a uniform double in [0, 1) from (seed, counter), independent of any library RNG.
double uniform01(std::uint64_t seed, std::uint64_t counter) {
  std::uint64_t z = seed * 0x9E3779B97F4A7C15ull + counter + 0x632BE59BD9B4E019ull;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  z ^= z >> 31;
  return double(z >> 11) * (1.0 / 9007199254740992.0);
}

// One piece of a surface in the solid's local frame: its area and a map from (u, v, w) in
// [0,1)^3 to a point on it, area-uniform.
struct Patch {
  double area;
  enum Kind { rect, disk, cyl_side, cone_side, dome, sphere, triangle } kind;
  Vec3 o, a, b, c;  // rect: o + u a + v b; triangle: o, a, b corners; disk/dome/...: o centre
  double r = 0, h = 0;
};

std::vector<Patch> solid_patches(const Solid& s) {
  std::vector<Patch> p;
  const double sx = s.size.x, sy = s.size.y, sz = s.size.z, r = sx / 2;
  auto rect = [&](Vec3 o, Vec3 a, Vec3 b) { p.push_back({norm(cross(a, b)), Patch::rect, o, a, b, {}}); };
  auto disk = [&](double z, double rr) {
    Patch q{kPi * rr * rr, Patch::disk, {0, 0, z}, {}, {}, {}};
    q.r = rr;
    p.push_back(q);
  };
  auto tri = [&](Vec3 a, Vec3 b, Vec3 c) { p.push_back({0.5 * norm(cross(b - a, c - a)), Patch::triangle, a, b, c, {}}); };
  switch (s.kind) {
    case SolidKind::box: {
      const double x = sx / 2, y = sy / 2, z = sz / 2;
      rect({-x, -y, -z}, {sx, 0, 0}, {0, sy, 0});
      rect({-x, -y, z}, {sx, 0, 0}, {0, sy, 0});
      rect({-x, -y, -z}, {sx, 0, 0}, {0, 0, sz});
      rect({-x, y, -z}, {sx, 0, 0}, {0, 0, sz});
      rect({-x, -y, -z}, {0, sy, 0}, {0, 0, sz});
      rect({x, -y, -z}, {0, sy, 0}, {0, 0, sz});
      break;
    }
    case SolidKind::cylinder: {
      disk(-sz / 2, r);
      disk(sz / 2, r);
      Patch q{2 * kPi * r * sz, Patch::cyl_side, {}, {}, {}, {}};
      q.r = r, q.h = sz;
      p.push_back(q);
      break;
    }
    case SolidKind::cone: {
      disk(-sz / 2, r);
      Patch q{kPi * r * std::sqrt(r * r + sz * sz), Patch::cone_side, {}, {}, {}, {}};
      q.r = r, q.h = sz;
      p.push_back(q);
      break;
    }
    case SolidKind::hemisphere: {  // radius R = sx / 2, sphere centre b = (0, 0, -R/2)
      disk(-r / 2, r);
      Patch q{2 * kPi * r * r, Patch::dome, {0, 0, -r / 2}, {}, {}, {}};
      q.r = r;
      p.push_back(q);
      break;
    }
    case SolidKind::pyramid: {
      const double a = sx / 2, z = sz / 2;
      const Vec3 apex{0, 0, z}, c0{-a, -a, -z}, c1{a, -a, -z}, c2{a, a, -z}, c3{-a, a, -z};
      rect(c0, {sx, 0, 0}, {0, sx, 0});
      tri(c0, c1, apex);
      tri(c1, c2, apex);
      tri(c2, c3, apex);
      tri(c3, c0, apex);
      break;
    }
    case SolidKind::sphere: {
      Patch q{4 * kPi * r * r, Patch::sphere, {0, 0, 0}, {}, {}, {}};
      q.r = r;
      p.push_back(q);
      break;
    }
  }
  return p;
}

Vec3 patch_point(const Patch& q, double u, double v, double w) {
  const double t = 2 * kPi * v;
  switch (q.kind) {
    case Patch::rect: return q.o + u * q.a + v * q.b;
    case Patch::disk: {
      const double rr = q.r * std::sqrt(u);
      return q.o + Vec3{rr * std::cos(t), rr * std::sin(t), 0};
    }
    case Patch::cyl_side: return {q.r * std::cos(t), q.r * std::sin(t), (u - 0.5) * q.h};
    case Patch::cone_side: {  // area from the apex grows as the square of the slant distance
      const double f = std::sqrt(u);
      return {f * q.r * std::cos(t), f * q.r * std::sin(t), q.h / 2 - f * q.h};
    }
    case Patch::dome:  // Archimedes: the height above the equator is uniform on the dome
    case Patch::sphere: {
      const double z = q.kind == Patch::dome ? u * q.r : (2 * u - 1) * q.r;
      const double rr = std::sqrt(std::max(0.0, q.r * q.r - z * z));
      return q.o + Vec3{rr * std::cos(t), rr * std::sin(t), z};
    }
    case Patch::triangle: {
      double a = u, b = w;
      if (a + b > 1) a = 1 - a, b = 1 - b;
      return q.o + a * (q.a - q.o) + b * (q.b - q.o);
    }
  }
  (void)w;
  return {};
}

// n area-uniform samples of the exact surface, in world mm: patch by area (inverse CDF), then
// uniform in it.
Points solid_surface_samples(const Solid& s, std::size_t n, std::uint64_t seed) {
  const std::vector<Patch> patches = solid_patches(s);
  std::vector<double> cdf;
  double total = 0;
  for (const Patch& q : patches) cdf.push_back(total += q.area);
  Points out;
  out.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const double pick = uniform01(seed, 4 * i) * total;
    const std::size_t k = std::min<std::size_t>(
        patches.size() - 1, std::size_t(std::upper_bound(cdf.begin(), cdf.end(), pick) - cdf.begin()));
    const Vec3 q = patch_point(patches[k], uniform01(seed, 4 * i + 1), uniform01(seed, 4 * i + 2),
                               uniform01(seed, 4 * i + 3));
    out.set(i, s.center + s.frame * q);
  }
  return out;
}

// ---- measures ---------------------------------------------------------------------------------

struct Fidelity {
  std::size_t faces = 0;
  double fwd_mean = 0, fwd_max = 0;  // mesh -> truth
  double bwd_mean = 0, bwd_max = 0;  // truth -> mesh
  double mean = 0, hausdorff = 0;
  double angle30 = 0;                // fraction of triangles with all angles >= 30 deg
};

// The same code for our surface and the baseline.
Fidelity fidelity(const TriMesh& m, const Solid& solid, const Points& truth, std::size_t samples) {
  Fidelity f;
  f.faces = m.num_faces();
  if (f.faces == 0) return f;
  auto sdf = [&](Vec3 p) { return signed_distance(solid, p); };
  const DistanceStats fwd = sdf_distance(m, sdf, samples, 11);
  double vmax = 0;
  for (std::uint32_t v : m.tri) vmax = std::max(vmax, std::fabs(sdf(m.points[v])));  // the faces' vertices
  const DistanceStats bwd = sample_distance(truth, m);
  f.fwd_mean = fwd.mean, f.fwd_max = std::max(fwd.max, vmax);
  f.bwd_mean = bwd.mean, f.bwd_max = bwd.max;
  f.mean = 0.5 * (f.fwd_mean + f.bwd_mean);
  f.hausdorff = std::max(f.fwd_max, f.bwd_max);
  std::size_t good = 0;
  for (double a : tri_mesh_min_angles(m)) good += a >= 30.0;
  f.angle30 = double(good) / double(f.faces);
  return f;
}

struct Covering {
  double volume = 0, box = 0, rel_error = 0;
  std::size_t inverted = 0;  // exact orient3d <= 0
  Vec3 lo{0, 0, 0}, hi{0, 0, 0};  // bounding box of the vertices, continuous index space
  bool ok() const { return rel_error <= 1e-9 && inverted == 0; }
  // "" when the vertices span exactly index 0..dims-1, else the bounding box that they span
  std::string bbox_note(const Grid& g) const {
    bool exact = true;
    for (int a = 0; a < 3; ++a)
      exact = exact && std::fabs(lo[a]) < 1e-9 && std::fabs(hi[a] - double(g.dims[std::size_t(a)] - 1)) < 1e-9;
    if (exact) return "";
    char b[200];
    std::snprintf(b, sizeof b, "; the vertices span index [%.4g, %.4g] x [%.4g, %.4g] x [%.4g, %.4g]", lo.x, hi.x, lo.y,
                  hi.y, lo.z, hi.z);
    return b;
  }
};

Covering covering(const TetMesh& m, const Grid& g) {
  Covering c;
  const Mat3 a = g.index_to_world_matrix();
  const double det = a(0, 0) * (a(1, 1) * a(2, 2) - a(1, 2) * a(2, 1)) - a(0, 1) * (a(1, 0) * a(2, 2) - a(1, 2) * a(2, 0)) +
                     a(0, 2) * (a(1, 0) * a(2, 1) - a(1, 1) * a(2, 0));
  c.box = std::fabs(det) * double(g.nx() - 1) * double(g.ny() - 1) * double(g.nz() - 1);
  const std::int64_t nt = std::int64_t(m.num_tets());
  double vol = 0;
  std::size_t bad = 0;
#pragma omp parallel for schedule(static) reduction(+ : vol, bad)
  for (std::int64_t t = 0; t < nt; ++t) {
    double p[4][3];
    for (int k = 0; k < 4; ++k) {
      const Vec3 q = m.points[m.tet[4 * std::size_t(t) + std::size_t(k)]];
      p[k][0] = q.x, p[k][1] = q.y, p[k][2] = q.z;
    }
    const Vec3 p0{p[0][0], p[0][1], p[0][2]}, p1{p[1][0], p[1][1], p[1][2]}, p2{p[2][0], p[2][1], p[2][2]},
        p3{p[3][0], p[3][1], p[3][2]};
    vol += std::fabs(tet_signed_volume(p0, p1, p2, p3));
    bad += orient3d(p[0], p[1], p[2], p[3]) <= 0 ? 1 : 0;
  }
  c.volume = vol;
  c.inverted = bad;
  c.lo = {1e300, 1e300, 1e300};
  c.hi = {-1e300, -1e300, -1e300};
  for (std::size_t v = 0; v < m.num_points(); ++v) {
    const Vec3 q = g.world_to_index(m.points[v]);
    for (int ax = 0; ax < 3; ++ax) c.lo[ax] = std::min(c.lo[ax], q[ax]), c.hi[ax] = std::max(c.hi[ax], q[ax]);
  }
  c.rel_error = std::fabs(vol - c.box) / c.box;
  return c;
}

struct Quality {
  std::size_t tets = 0;
  double min_dihedral = 0, frac30 = 0;
};

Quality quality(const TetMesh& m) {
  const TetMeshQuality q = tet_mesh_quality(m);
  Quality r;
  r.tets = q.min_dihedral.size();
  r.min_dihedral = 180;
  std::size_t good = 0;
  for (double d : q.min_dihedral) {
    r.min_dihedral = std::min(r.min_dihedral, std::isnan(d) ? 0.0 : d);
    good += d >= 30.0;
  }
  if (r.tets == 0) r.min_dihedral = 0;
  r.frac30 = r.tets ? double(good) / double(r.tets) : 0;
  return r;
}

// "input 1.2, filter 3.4, ..." from the stage log since the last clear_stage_log().
std::string stage_times() {
  std::string s;
  char b[96];
  for (const StageTime& t : stage_log()) {
    std::snprintf(b, sizeof b, "%s%s %.2f", s.empty() ? "" : ", ", t.name.c_str(), t.seconds);
    s += b;
  }
  return s;
}

std::string load_average() {
  std::string s = shell_line("cat /proc/loadavg 2>/dev/null");
  return s.empty() ? "unknown" : s;
}

// ---- the goals table ---------------------------------------------------------------------------

struct Goal {
  std::string what, measured;
  int state;  // 1 pass, 0 MISS, -1 not measured
};

void print_goals(const std::vector<Goal>& goals) {
  std::printf("\n== goals of issue 13 ==\n");
  std::size_t w = 0;
  for (const Goal& g : goals) w = std::max(w, g.what.size());
  for (const Goal& g : goals)
    std::printf("  %-*s  %-60s %s\n", int(w), g.what.c_str(), g.measured.c_str(),
                g.state > 0 ? "pass" : g.state == 0 ? "MISS" : "not measured");
}

std::string fmt(const char* f, double a, double b = 0, double c = 0, double d = 0) {
  char buf[256];
  std::snprintf(buf, sizeof buf, f, a, b, c, d);
  return buf;
}

// The built `vseg` program: beside this benchmark, else the newest build*/bin/vseg of the source tree.
std::string find_vseg() {
  std::error_code ec;
  const std::filesystem::path self = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const std::filesystem::path p = self.parent_path() / "vseg";
    if (std::filesystem::exists(p, ec)) return p.string();
  }
#ifdef VSEG_SOURCE_DIR
  std::filesystem::path best;
  std::filesystem::file_time_type newest{};
  for (const auto& e : std::filesystem::directory_iterator(VSEG_SOURCE_DIR, ec)) {
    if (!e.is_directory() || e.path().filename().string().rfind("build", 0) != 0) continue;
    const std::filesystem::path p = e.path() / "bin" / "vseg";
    if (!std::filesystem::exists(p, ec)) continue;
    const auto t = std::filesystem::last_write_time(p, ec);
    if (best.empty() || t > newest) best = p, newest = t;
  }
  if (!best.empty()) return best.string();
#endif
  return "";
}

std::string find_cranium(const std::string& given) {
  std::error_code ec;
  if (!given.empty()) return std::filesystem::exists(given, ec) ? given : "";
#ifdef VSEG_SOURCE_DIR
  const std::string p = std::string(VSEG_SOURCE_DIR) + "/data/Cranium.inv3";
  if (std::filesystem::exists(p, ec)) return p;
#endif
  return std::filesystem::exists("data/Cranium.inv3", ec) ? "data/Cranium.inv3" : "";
}

}  // namespace

int main(int argc, char** argv) {
  const bool quick = has_arg(argc, argv, "--quick");
  const bool no_speed = has_arg(argc, argv, "--no-speed");
  const bool edge_smoothing = has_arg(argc, argv, "--edge-smoothing");
  const bool corner_refine = has_arg(argc, argv, "--corner-refine");
  const bool creases = has_arg(argc, argv, "--creases");
  const bool no_sweep = has_arg(argc, argv, "--no-sweep");
  const bool no_solids = has_arg(argc, argv, "--no-solids");
  int runs = quick ? 1 : 3;
  std::size_t samples = quick ? 50000 : 200000;
  std::string cranium_arg;
  double depth_tolerance = 0;
  std::vector<SolidKind> solids;
  std::vector<Setting> settings;
  for (int i = 1; i + 1 < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--runs") runs = std::max(1, std::atoi(argv[i + 1]));
    if (a == "--samples") samples = std::size_t(std::max(1000ll, std::atoll(argv[i + 1])));
    if (a == "--cranium") cranium_arg = argv[i + 1];
    if (a == "--depth-tolerance") depth_tolerance = std::atof(argv[i + 1]);
    if (a == "--solid") {
      SolidKind k;
      if (!parse_solid_name(argv[i + 1], k)) {
        std::fprintf(stderr, "bench_mesher: unknown solid '%s'\n", argv[i + 1]);
        return 2;
      }
      solids.push_back(k);
    }
    if (a == "--setting") {
      Setting s{};
      if (std::sscanf(argv[i + 1], "%lf:%lf:%lf", &s.K, &s.T_avg, &s.L_min) != 3) {
        std::fprintf(stderr, "bench_mesher: --setting expects K:T_avg:L_min, got '%s'\n", argv[i + 1]);
        return 2;
      }
      settings.push_back(s);
    }
  }
  const bool explore = !solids.empty() || !settings.empty();
  if (no_solids) {
    solids.clear();
  } else if (solids.empty()) {
    if (quick)
      solids = {SolidKind::sphere};
    else
      solids = {SolidKind::box, SolidKind::cylinder, SolidKind::cone, SolidKind::hemisphere, SolidKind::pyramid,
                SolidKind::sphere};
  }
  if (settings.empty()) {
    // ~5k, ~12k, ~25k, ~50k surface faces on the solids (measured; each row prints its count)
    // (K = 16 concentrates the vertices at the boundary; the default K = 0.8 needs ~1M tets for
    // 20k faces). Measured on sphere / box (2026-12-23, with the sliver removal): 4.8k / 4.7k,
    // 12.7k / 12.2k, 26.3k / 28.9k, 38.3k / 58.0k. Before the sliver removal the cone, the
    // hemisphere and the pyramid gave ~30-45k faces at every setting (their apex, rim and
    // edges keep h at L_min); the rows print each count.
    settings = {{16, 27, 1}, {16, 18, 1}, {16, 12, 1}, {16, 8, 1}};
    if (quick) settings = {{16, 18, 1}};
  }
  omp_set_num_threads(kThreads);
  set_quiet(true);
  const double t_start = now_seconds();
  const Context& ctx = context();
  std::printf("bench_mesher: git %s, %s, %s, %s, %d threads\n", ctx.sha.c_str(), ctx.date.c_str(), ctx.cpu.c_str(),
              ctx.compiler.c_str(), kThreads);
#ifdef VSEG_SOURCE_DIR
  // what was built may differ from the commit: say so
  const std::string dirty = shell_line(std::string("git -C ") + VSEG_SOURCE_DIR +
                                       " status --porcelain --untracked-files=no -- src tools/vseg 2>/dev/null | wc -l");
  if (!dirty.empty() && dirty != "0")
    std::printf("NOTE: %s file(s) under src/ and tools/vseg/ differ from commit %s (built from the working tree)\n",
                dirty.c_str(), ctx.sha.c_str());
#endif
  std::printf("load average at start: %s\n", load_average().c_str());
  print_csv_header();

  std::vector<Goal> goals;
  bool cover_ok = true;
  std::size_t cover_inputs = 0;
  double cover_worst = 0;
  std::size_t cover_inverted = 0;
  std::vector<std::pair<std::string, Quality>> qualities;

  // ---- 1. the six solids ----------------------------------------------------------------------
  struct Row {
    SolidKind kind;
    Setting setting;
    Fidelity ours, base;
  };
  std::vector<Row> rows;
  if (!solids.empty()) {
    Grid g;
    g.dims = {128, 128, 128};
    g.spacing = {1, 1, 1};
    for (int a = 0; a < 3; ++a) g.origin[a] = -0.5 * double(g.dims[std::size_t(a)] - 1);
    std::printf("\n== boundary fidelity: solids on 128^3 x 1 mm, clean partial volume (0 / 1000), window 0..1000 ==\n");
    std::printf("distances in mm (1 voxel = 1 mm); %zu samples per direction and mesh; truth sampled analytically\n",
                samples);
    std::printf("%-10s %-16s %8s %8s %7s | %7s %8s %8s %8s %6s | %7s %8s %8s %6s | %6s\n", "solid", "setting", "verts",
                "tets", "mesh_s", "faces", "mean", "hausd", "->truth", "ang30", "b_faces", "b_mean", "b_hausd", "b_ang30",
                "H/b_H");
    for (SolidKind kind : solids) {
      const Solid solid = default_solid(kind, g);
      RasterOptions ro;
      ro.supersample = 4;
      ro.inside = 1000.0f;
      ro.outside = 0.0f;
      const Volume<float> image = rasterize_solid(solid, g, ro);
      const Points truth = solid_surface_samples(solid, samples, 7);
      double truth_check = 0;
      for (std::size_t i = 0; i < truth.size(); ++i)
        truth_check = std::max(truth_check, std::fabs(signed_distance(solid, truth[i])));
      // the baseline's marching cubes and Taubin, once per solid; decimated per row
      TriMesh mc = marching_cubes_closed(image, 500.0f);
      const std::size_t mc_faces = mc.num_faces();
      taubin_smooth(mc);

      PipelineParams p;
      p.edge_smoothing = edge_smoothing;
      p.corner_refine = corner_refine;
      p.creases = creases;
      p.depth_tolerance = depth_tolerance;
      TissueWindow w;
      w.name = "solid";
      w.window = {0.0, 1000.0, 1.0};
      p.windows = {w};
      clear_stage_log();
      const double t0 = now_seconds();
      const FilterStage filtered = filter_stage(image, p);
      const FeatureStage features = feature_stage(filtered.filtered, p);
      const double image_seconds = now_seconds() - t0;
      std::printf("%s: %zu edge points, %zu corners; filter + features %.2f s (%s); MC %zu faces; truth samples |sdf| <= %.1e mm\n",
                  solid_name(kind), features.edges.position.size(), features.corners.corners.size(), image_seconds,
                  stage_times().c_str(), mc_faces, truth_check);
      for (const Setting& st : settings) {
        p.K = st.K, p.T_avg = st.T_avg, p.L_min = st.L_min;
        clear_stage_log();
        const double t1 = now_seconds();
        const SizingStage sizing = sizing_stage(features.edges.edges, p);
        const InitialMeshStage initial = initial_mesh_stage(sizing, features, p);
        const AdaptedMeshStage adapted = adapted_mesh_stage(initial, sizing, features, p);
        const double mesh_seconds = now_seconds() - t1;
        const std::string stages = stage_times();
        const TetMesh& mesh = adapted.mesh;
        const std::string input = std::string(solid_name(kind)) + "_128_" + setting_name(st);
        CsvRow("bench_mesher", "mesh_stages", input, (long long)mesh.num_tets(), kThreads, p.seed).print(mesh_seconds);

        const Covering cv = covering(mesh, g);
        ++cover_inputs;
        cover_ok = cover_ok && cv.ok();
        cover_worst = std::max(cover_worst, cv.rel_error);
        cover_inverted += cv.inverted;
        qualities.push_back({input, quality(mesh)});

        // our surface: label 1 = tets whose centroid is inside the exact solid
        const std::size_t nt = mesh.num_tets();
        std::vector<std::int32_t> labels(nt);
        for (std::size_t t = 0; t < nt; ++t) {
          Vec3 c{0, 0, 0};
          for (int k = 0; k < 4; ++k) c = c + mesh.points[mesh.tet[4 * t + std::size_t(k)]];
          labels[t] = signed_distance(solid, c / 4.0) < 0 ? 1 : 0;
        }
        const TetAdjacency adj = tet_adjacency(mesh);
        RegionSurfaceOptions ro1;
        ro1.labels = {1};
        std::vector<RegionSurface> rs = region_surfaces(mesh, adj, labels, ro1);
        TriMesh ours;
        std::size_t hull = 0;
        {
          const TriMesh& s = rs[0].mesh;
          ours.points = s.points;
          for (std::size_t f = 0; f < s.num_faces(); ++f) {
            if (!s.face_label.empty() && s.face_label[f] == kHullLabel) {
              ++hull;
              continue;
            }
            for (int k = 0; k < 3; ++k) ours.tri.push_back(s.tri[3 * f + std::size_t(k)]);
          }
        }
        TriMesh base = mc;
        DecimateParams dp;
        dp.target_faces = std::max<std::size_t>(4, ours.num_faces());
        if (base.num_faces() > dp.target_faces) decimate_qem(base, dp);

        Row r{kind, st, fidelity(ours, solid, truth, samples), fidelity(base, solid, truth, samples)};
        rows.push_back(r);
        std::printf("%-10s %-16s %8zu %8zu %7.2f | %7zu %8.4f %8.4f %8.4f %5.1f%% | %7zu %8.4f %8.4f %5.1f%% | %6.2f\n",
                    solid_name(kind), setting_name(st).c_str(), mesh.num_points(), nt, mesh_seconds, r.ours.faces,
                    r.ours.mean, r.ours.hausdorff, r.ours.fwd_max, 100 * r.ours.angle30, r.base.faces, r.base.mean,
                    r.base.hausdorff, 100 * r.base.angle30, r.base.hausdorff > 0 ? r.ours.hausdorff / r.base.hausdorff : 0);
        std::printf("    stages: %s; covering rel. error %.1e, %zu inverted%s; min dihedral %.2f deg, %.2f%% >= 30 deg%s\n",
                    stages.c_str(), cv.rel_error, cv.inverted, cv.bbox_note(g).c_str(), qualities.back().second.min_dihedral,
                    100 * qualities.back().second.frac30,
                    hull ? (", " + std::to_string(hull) + " surface faces on the box dropped").c_str() : "");
        {
          // Where the Hausdorff comes from: the surface's vertices off the exact surface (a
          // handful of off-surface corners of tets straddling it), and what the sliver removal's
          // conformity step did with the mesh edges piercing the edge surfaces.
          std::vector<std::uint8_t> used(ours.num_points(), 0);
          for (std::uint32_t v : ours.tri) used[v] = 1;
          std::size_t n_used = 0, off01 = 0, off05 = 0;
          for (std::size_t v = 0; v < used.size(); ++v) {
            if (!used[v]) continue;
            ++n_used;
            const double d = std::fabs(signed_distance(solid, ours.points[v]));
            off01 += d > 0.1, off05 += d > 0.5;
          }
          const CrossingEdges& ce = adapted.slivers.crossings;
          std::printf("    surface vertices off the solid: %zu > 0.1 mm, %zu > 0.5 mm of %zu; conformity step: %zu crossing "
                      "edges, %zu removed, %zu split, %zu skipped (a ring vertex off the surface), %zu left\n",
                      off01, off05, n_used, ce.before, ce.removed, ce.split, ce.skipped, ce.after);
        }
        if (mc_faces < dp.target_faces) std::printf("    (the baseline's MC has only %zu faces: not decimated)\n", mc_faces);
        std::fflush(stdout);
      }
    }
  }

  // ---- 2. head phantom and Cranium: quality and covering with the pipeline's defaults ----------
  std::string cranium = find_cranium(cranium_arg);
  std::vector<std::string> real_inputs;
  if (quick || explore)
    std::printf("\nskipped by %s: head phantom, Cranium and the speed run\n", quick ? "--quick" : "--solid/--setting");
  if (!quick && !explore) {
    real_inputs.push_back("phantom:head");
    if (!cranium.empty())
      real_inputs.push_back(cranium);
    else
      std::printf("\nskipped: data/Cranium.inv3 not found (run tools/get_sample_data): no Cranium quality, no speed\n");
  }
  if (!real_inputs.empty()) std::printf("\n== quality: head phantom and Cranium CT (default PipelineParams, bone,soft) ==\n");
  for (const std::string& in : real_inputs) {
    PipelineParams p;
    p.edge_smoothing = edge_smoothing;
    p.corner_refine = corner_refine;
    p.creases = creases;
    p.depth_tolerance = depth_tolerance;
    clear_stage_log();
    const double t0 = now_seconds();
    const InputStage input = load_input(in, p);
    const FilterStage filtered = filter_stage(input.image, p);
    const FeatureStage features = feature_stage(filtered.filtered, p);
    const SizingStage sizing = sizing_stage(features.edges.edges, p);
    const InitialMeshStage initial = initial_mesh_stage(sizing, features, p);
    const AdaptedMeshStage adapted = adapted_mesh_stage(initial, sizing, features, p);
    const double seconds = now_seconds() - t0;
    const std::string name = in == "phantom:head" ? "head_phantom" : "cranium";
    CsvRow("bench_mesher", "pipeline_to_mesh", name, (long long)adapted.mesh.num_tets(), kThreads, p.seed).print(seconds);
    const Covering cv = covering(adapted.mesh, input.image.grid());
    ++cover_inputs;
    cover_ok = cover_ok && cv.ok();
    cover_worst = std::max(cover_worst, cv.rel_error);
    cover_inverted += cv.inverted;
    const Quality q = quality(adapted.mesh);
    qualities.push_back({name, q});
    const Grid& g = input.image.grid();
    std::printf("%s (%lld x %lld x %lld): %zu vertices, %zu tets in %.2f s (%s)\n", name.c_str(), (long long)g.nx(),
                (long long)g.ny(), (long long)g.nz(), adapted.mesh.num_points(), q.tets, seconds, stage_times().c_str());
    std::printf("    covering: tet volumes %.6g mm^3, box %.6g mm^3, rel. error %.1e, %zu inverted%s\n", cv.volume, cv.box,
                cv.rel_error, cv.inverted, cv.bbox_note(g).c_str());
    std::printf("    quality: min dihedral %.2f deg, %.3f%% of tets >= 30 deg\n", q.min_dihedral, 100 * q.frac30);
    std::fflush(stdout);
    // How much the figures move with the sizing field (info, not a goal): the same input at
    // neighbouring K (eq. 5.1's weight of the edge distance).
    for (double k : no_sweep ? std::vector<double>{} : std::vector<double>{0.7, 0.9}) {
      PipelineParams pk = p;
      pk.K = k;
      clear_stage_log();
      const SizingStage sk = sizing_stage(features.edges.edges, pk);
      const InitialMeshStage ik = initial_mesh_stage(sk, features, pk);
      const AdaptedMeshStage ak = adapted_mesh_stage(ik, sk, features, pk);
      const Quality qk = quality(ak.mesh);
      std::printf("    at K = %.2f (info): %zu vertices, min dihedral %.2f deg, %.3f%% of tets >= 30 deg\n", k,
                  ak.mesh.num_points(), qk.min_dihedral, 100 * qk.frac30);
      std::fflush(stdout);
    }
  }

  // ---- 3. speed: vseg mesh on Cranium, 2 threads, as a subprocess --------------------------------
  double speed = -1;
  if (!no_speed && !explore && !quick && !cranium.empty()) {
    const std::string vseg = find_vseg();
    std::printf("\n== speed: vseg mesh %s --tissue bone,soft -o X.vtu, OMP_NUM_THREADS=%d ==\n", cranium.c_str(),
                kThreads);
    if (vseg.empty()) {
      std::printf("skipped: no built vseg beside this program or under VSEG_SOURCE_DIR/build*/bin\n");
    } else {
      char dir_tmpl[] = "/tmp/bench_mesher_XXXXXX";
      const char* dir = mkdtemp(dir_tmpl);
      std::printf("binary %s; load average before: %s\n", vseg.c_str(), load_average().c_str());
      std::vector<double> times;
      bool failed = false;
      for (int r = 0; r < runs && dir; ++r) {
        const std::string cmd = "OMP_NUM_THREADS=" + std::to_string(kThreads) + " '" + vseg + "' mesh '" + cranium +
                                "' --tissue bone,soft" + (edge_smoothing ? " --edge-smoothing" : "") + (corner_refine ? " --corner-refine" : "") + (creases ? " --creases" : "") + (depth_tolerance > 0 ? " --depth-tolerance " + std::to_string(depth_tolerance) : std::string()) + " -o '" +
                                std::string(dir) + "/cranium.vtu' > '" +
                                std::string(dir) + "/log.txt' 2>&1";
        const double t0 = now_seconds();
        const int rc = std::system(cmd.c_str());
        const double t = now_seconds() - t0;
        if (rc != 0) {
          std::printf("run %d: vseg mesh failed (exit %d); its output:\n%s\n", r + 1, rc,
                      run_capture("cat '" + std::string(dir) + "/log.txt'").c_str());
          failed = true;
          break;
        }
        times.push_back(t);
        std::printf("run %d: %.2f s\n", r + 1, t);
        std::fflush(stdout);
      }
      if (!failed && !times.empty()) {
        speed = median_of(times);
        std::printf("median %.2f s over %zu run(s); vseg's last output:\n%s", speed, times.size(),
                    run_capture("cat '" + std::string(dir) + "/log.txt'").c_str());
        CsvRow("bench_mesher", "vseg_mesh_cranium", "cranium", (long long)times.size(), kThreads).print(speed);
      }
      if (dir) std::filesystem::remove_all(dir);
    }
  }

  // ---- goals -------------------------------------------------------------------------------------
  goals.push_back({"covering: volumes sum to the box (1e-9), no inverted tet",
                   fmt("%.0f inputs, worst rel. error %.1e, %.0f inverted", double(cover_inputs), cover_worst,
                       double(cover_inverted)),
                   cover_inputs ? int(cover_ok) : -1});
  {
    std::size_t n = rows.size(), mean_ok = 0, h_ok = 0, h2_n = 0, h2_ok = 0;
    double worst_mean = 0, worst_h = 0, worst_h2 = 0, min_ang = 1, base_ang = 0;
    for (const Row& r : rows) {
      const double rm = r.base.mean > 0 ? r.ours.mean / r.base.mean : 0;
      const double rh = r.base.hausdorff > 0 ? r.ours.hausdorff / r.base.hausdorff : 0;
      mean_ok += rm <= 1;
      h_ok += rh <= 1;
      worst_mean = std::max(worst_mean, rm);
      worst_h = std::max(worst_h, rh);
      if (r.kind == SolidKind::box || r.kind == SolidKind::pyramid || r.kind == SolidKind::cone) {
        ++h2_n;
        h2_ok += rh <= 0.5;
        worst_h2 = std::max(worst_h2, rh);
      }
      min_ang = std::min(min_ang, r.ours.angle30);
      base_ang += r.base.angle30 / double(n);
    }
    goals.push_back({"mean distance <= MC+Taubin+QEM's, every row",
                     fmt("%.0f/%.0f rows, worst ratio %.2f", double(mean_ok), double(n), worst_mean),
                     n ? int(mean_ok == n) : -1});
    goals.push_back({"Hausdorff <= MC+Taubin+QEM's, every row",
                     fmt("%.0f/%.0f rows, worst ratio %.2f", double(h_ok), double(n), worst_h), n ? int(h_ok == n) : -1});
    goals.push_back({"Hausdorff <= 0.5x MC+Taubin+QEM's on box, pyramid, cone",
                     h2_n ? fmt("%.0f/%.0f rows, worst ratio %.2f", double(h2_ok), double(h2_n), worst_h2)
                          : std::string("no such row"),
                     h2_n ? int(h2_ok == h2_n) : -1});
    goals.push_back({"surface triangles with all angles >= 30 deg >= 95%",
                     n ? fmt("worst row %.1f%% (MC+Taubin+QEM mean %.1f%%)", 100 * min_ang, 100 * base_ang)
                       : std::string("no row"),
                     n ? int(min_ang >= 0.95) : -1});
  }
  {
    double min_d = 180, min_f = 1;
    std::string at_d, at_f;
    for (const auto& [name, q] : qualities) {
      if (q.min_dihedral < min_d) min_d = q.min_dihedral, at_d = name;
      if (q.frac30 < min_f) min_f = q.frac30, at_f = name;
    }
    const bool any = !qualities.empty();
    goals.push_back({"min dihedral >= 15 deg, every tet",
                     any ? fmt("%.2f deg", min_d) + " (worst: " + at_d + ", " + std::to_string(qualities.size()) +
                               " meshes)"
                         : std::string("no mesh"),
                     any ? int(min_d >= 15) : -1});
    goals.push_back({"tets with min dihedral >= 30 deg >= 99.5%",
                     any ? fmt("%.3f%%", 100 * min_f) + " (worst: " + at_f + ")" : std::string("no mesh"),
                     any ? int(min_f >= 0.995) : -1});
  }
  goals.push_back({"vseg mesh Cranium --tissue bone,soft <= 15 s on 2 cores",
                   speed >= 0 ? fmt("median %.2f s over %.0f run(s)", speed, double(runs))
                              : std::string("not run (Cranium or vseg missing, --no-speed, or it failed)"),
                   speed >= 0 ? int(speed <= 15) : -1});
  print_goals(goals);
  std::printf("\nwall time of this benchmark %.1f s; load average at end: %s\n", now_seconds() - t_start,
              load_average().c_str());
  return 0;
}
