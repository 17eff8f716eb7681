// Parts 6.1 (surface accuracy) and 6.2 (mesh quality) of the experiment, from the same runs.
//
// Inputs: the six solids of volume/phantom_solids.hpp (--quick: box, cone, sphere) and the
// Stanford bunny, scaled so that its voxel is 1 mm too, voxelised (`vseg phantom
// NAME|mesh:bunny_mm.off --size N`, partial volume, intensity = inside fraction 0..1),
// N = 128 (--quick: 64).
// VSeg: `vseg run IN --not-ct --window 0:1 --classes 2 --regions 2 --max-vertices V`, the
// whole method (image stages, mesher, classification, merging, surface filters); its surface
// is that of the brightest region. --regions 2: the merging runs to the number of segments a
// solid in air has (the thesis's "required number of segments", §5.3); with the ratio stop
// it left 3-52 regions, the brightest one at times a sliver of the solid or empty (pyramid
// at ~5k faces: mean error 0.60 voxel with 21 regions, 0.21 with 2). V is chosen per face
// budget from the runs before it: faces ~ V^beta, beta fitted in log-log through the last
// two runs (0.75 before there are two), clamped to [0.4, 1.2]; the face counts obtained are
// reported, not the budgets.
// Baselines: marching cubes of the same volume at 0.5 (closed), then Taubin (10 steps,
// lambda 0.5, mu -0.53) or HC (one pass, alpha 0, beta 0.5), then QEM decimation to VSeg's
// face count of the same budget: the methods are compared at equal face counts.
// Error: Metro's direction, surface -> original: at area-uniform samples of the surface (and
// at its vertices for the maximum), the exact |signed distance| of the solid, or the
// distance to the source mesh of the bunny; in voxels (the solids' voxel is 1 mm).
// Quality: every tet of VSeg's final mesh (mesh.msh): min dihedral, and its centroid's distance
// to the original surface.
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <unordered_map>

#include "core/error.hpp"
#include "delaunay/quality.hpp"
#include "experiment.hpp"
#include "io/mesh_io.hpp"
#include "io/volume_io.hpp"
#include "mesh/region_surface.hpp"
#include "mesh/tet_adjacency.hpp"
#include "surface/decimate.hpp"
#include "surface/marching_cubes.hpp"
#include "surface/smoothing.hpp"
#include "surface/surface_distance.hpp"
#include "volume/phantom_solids.hpp"

namespace vseg::experiment {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// 0: the whole method; 1, 2: the baselines; 3: VSeg's mesh with each tet labelled by the exact
// inside test at its centroid (the solid's SDF, the bunny's voxelised labels): the mesher apart
// from the classification, as bench_mesher measures it.
constexpr int kM = 4;
const char* kMethods[kM] = {"VSeg", "MC+Taubin", "MC+HC", "VSeg mesh, exact labels"};
// A sliver, for the claims table: a tet whose min dihedral is below this (deg).
constexpr double kSliverDeg = 10.0;

struct Err {
  std::size_t faces = 0;
  double mean = kNaN, rms = kNaN, max = kNaN, angle30 = kNaN;
  std::vector<double> samples, vertex;  // voxels
};

Err measure(const TriMesh& m, const std::function<double(Vec3)>& dist, double voxel, std::size_t n, std::uint64_t seed,
            int threads) {
  Err e;
  e.faces = m.num_faces();
  if (e.faces == 0) return e;
  const Points s = sample_surface(m, n, seed);
  e.samples.resize(s.size());
  e.vertex.resize(m.num_points());
  const std::int64_t ns = std::int64_t(s.size()), nv = std::int64_t(m.num_points());
#pragma omp parallel for schedule(static) num_threads(threads)
  for (std::int64_t i = 0; i < ns; ++i) e.samples[std::size_t(i)] = dist(s[std::size_t(i)]) / voxel;
#pragma omp parallel for schedule(static) num_threads(threads)
  for (std::int64_t v = 0; v < nv; ++v) e.vertex[std::size_t(v)] = dist(m.points[std::size_t(v)]) / voxel;
  double sum = 0, sum2 = 0, mx = 0;
  for (double d : e.samples) sum += d, sum2 += d * d, mx = std::max(mx, d);
  for (double d : e.vertex) mx = std::max(mx, d);
  e.mean = sum / double(e.samples.size());
  e.rms = std::sqrt(sum2 / double(e.samples.size()));
  e.max = mx;
  std::size_t good = 0;
  for (double a : tri_mesh_min_angles(m)) good += a >= 30.0;
  e.angle30 = double(good) / double(e.faces);
  return e;
}

struct Input {
  std::string name;
  bool solid = true;
  SolidKind kind = SolidKind::box;
  std::string spec;  // the `vseg phantom` NAME
};

struct Row {  // one budget of one input
  std::string input;
  std::size_t budget = 0, max_vertices = 0, regions = 0;
  Err err[kM];
  double vseg_wall = 0;
  std::vector<double> angles[kM];  // triangle angles (deg), mid budget only
  // quality of VSeg's tet mesh
  std::size_t tets = 0;
  double min_dihedral = kNaN, frac30 = kNaN;
  std::size_t slivers = 0, slivers_near = 0;  // tets below 10 deg; of them, centroid within 1 voxel of the surface
  TriMesh surf[kM];  // kept for the renders of the chosen budgets only
};

// Boundary faces of the tets whose centroid has x >= cut_x, each oriented away from its
// tet, with the tet's min dihedral as the face's scalar.
TriMesh cut_mesh(const TetMesh& m, const std::vector<double>& min_dihedral, double cut_x, std::vector<double>& scalars) {
  struct FaceUse {
    std::uint32_t count = 0;
    std::uint32_t a, b, c;
    double q;
  };
  if (m.num_points() >= (std::size_t(1) << 21)) throw Error("cut_mesh: more than 2^21 vertices");
  std::unordered_map<std::uint64_t, FaceUse> faces;
  const std::size_t T = m.num_tets();
  static const int opp[4][3] = {{1, 2, 3}, {0, 2, 3}, {0, 1, 3}, {0, 1, 2}};
  for (std::size_t t = 0; t < T; ++t) {
    const std::uint32_t* v = &m.tet[4 * t];
    const Vec3 g = 0.25 * (m.points[v[0]] + m.points[v[1]] + m.points[v[2]] + m.points[v[3]]);
    if (g.x < cut_x) continue;
    for (int k = 0; k < 4; ++k) {
      std::uint32_t a = v[opp[k][0]], b = v[opp[k][1]], c = v[opp[k][2]];
      const Vec3 n = cross(m.points[b] - m.points[a], m.points[c] - m.points[a]);
      if (dot(n, m.points[v[k]] - m.points[a]) > 0) std::swap(b, c);
      std::uint32_t s[3] = {a, b, c};
      std::sort(s, s + 3);
      const std::uint64_t key = std::uint64_t(s[0]) | (std::uint64_t(s[1]) << 21) | (std::uint64_t(s[2]) << 42);
      FaceUse& f = faces[key];
      if (f.count++ == 0) f.a = a, f.b = b, f.c = c, f.q = min_dihedral[t];
    }
  }
  std::vector<std::pair<std::uint64_t, FaceUse>> kept;
  for (const auto& kv : faces)
    if (kv.second.count == 1) kept.push_back(kv);
  std::sort(kept.begin(), kept.end(), [](const auto& x, const auto& y) { return x.first < y.first; });
  TriMesh out;
  out.points = m.points;
  scalars.clear();
  for (const auto& kv : kept) {
    out.tri.insert(out.tri.end(), {kv.second.a, kv.second.b, kv.second.c});
    scalars.push_back(kv.second.q);
  }
  return out;
}

std::string region_surface_of(const Json& report, std::size_t* regions) {
  const Json& sg = report.at("segmentation");
  *regions = std::size_t(sg.at("merging").at("regions").as_number());
  int best = -1;
  std::string name;
  for (const Json& s : sg.at("surfaces").items()) {
    const std::string t = s.at("tissue").as_string();
    if (t.rfind("region_", 0) != 0) continue;
    const int k = std::stoi(t.substr(7));
    if (k > best) best = k, name = t;
  }
  return name;
}

}  // namespace

Section run_surface_part(Context& c) {
  Section sec;
  report::Document& d = sec.doc;
  const int N = c.quick ? 64 : 128;
  const std::vector<std::size_t> budgets =
      c.quick ? std::vector<std::size_t>{2000, 5000, 10000} : std::vector<std::size_t>{2000, 5000, 10000, 20000, 35000, 50000};
  const std::size_t samples = c.quick ? 50000 : 200000;
  const std::size_t hist_a = c.quick ? 2000 : 5000, hist_b = c.quick ? 10000 : 20000;  // Fig. 6.1 budgets
  const std::size_t mid = c.quick ? 5000 : 10000;                                       // Figs. 6.3-6.5
  std::vector<Input> inputs;
  const std::vector<SolidKind> kinds =
      c.quick ? std::vector<SolidKind>{SolidKind::box, SolidKind::cone, SolidKind::sphere}
              : std::vector<SolidKind>{SolidKind::box, SolidKind::cylinder, SolidKind::cone, SolidKind::hemisphere,
                                       SolidKind::pyramid, SolidKind::sphere};
  for (SolidKind k : kinds) inputs.push_back({solid_name(k), true, k, solid_name(k)});
  const std::string work = c.path("work/surface");
  make_dirs(work);
  // The bunny scaled to millimetres so that its longest side is 0.8 N mm: voxelised into N
  // voxels along that side (vseg phantom mesh: fills 80% of the grid), the voxel is 1 mm and
  // the image stages' defaults (in mm) mean the same as on the solids.
  const std::string bunny_src = c.source + "/data/bunny00.off";
  const std::string bunny = work + "/bunny_mm.off";
  if (file_exists(bunny_src)) {
    TriMesh b = read_tri_mesh(bunny_src);
    Vec3 lo{1e300, 1e300, 1e300}, hi{-1e300, -1e300, -1e300};
    for (std::size_t v = 0; v < b.num_points(); ++v)
      for (int a = 0; a < 3; ++a) lo[a] = std::min(lo[a], b.points[v][a]), hi[a] = std::max(hi[a], b.points[v][a]);
    const double ext = std::max({hi.x - lo.x, hi.y - lo.y, hi.z - lo.z});
    const double s = 0.8 * double(N) / ext;
    const Vec3 centre = 0.5 * (lo + hi);
    for (std::size_t v = 0; v < b.num_points(); ++v) b.points.set(v, s * (b.points[v] - centre));
    write_tri_mesh(bunny, b);
    inputs.push_back({"bunny", false, SolidKind::box, "mesh:" + bunny});
  } else {
    c.notes.push_back("6.1: the bunny was skipped: " + bunny_src + " is missing (tools/get_sample_data fetches it)");
  }
  if (c.quick) c.notes.push_back("6.1 --quick: three of the six solids (box, cone, sphere) and the bunny");
  // One task per input (its budgets run one after the other: each budget's max_vertices is
  // fitted from the runs before it); the inputs run side by side on the job pool.
  struct InputResult {
    std::vector<Row> rows;
    // quality at the mid budget: (distance of the tet centroid to the surface in voxels, min dihedral)
    std::vector<std::pair<double, double>> near;
    std::vector<double> mid_dihedral;
    bool has_mid = false;
    TriMesh cut;  // box and bunny only
    std::vector<double> cut_scalars;
  };
  std::vector<InputResult> results(inputs.size());
  auto run_input = [&](std::size_t ii) {
    const Input& in = inputs[ii];
    InputResult& res = results[ii];
    const std::string vol = work + "/" + in.name + ".nii.gz";
    c.vseg_run("surface", "surface/phantom_" + in.name,
               {"phantom", in.spec, "--size", std::to_string(N), "-o", vol, "--seed", std::to_string(c.seed), "-q"});
    const AnyVolume av = read_volume(vol);
    const Grid g = grid_of(av);
    const Volume<float> image = convert_volume<float>(av);
    const double voxel = g.spacing.x;
    Solid solid;
    TriMesh source;
    std::unique_ptr<TriangleBvh> bvh;
    std::function<double(Vec3)> dist;
    std::function<bool(Vec3)> inside;
    Volume<std::int32_t> inside_labels;
    if (in.solid) {
      solid = default_solid(in.kind, g);
      dist = [&solid](Vec3 p) { return std::fabs(signed_distance(solid, p)); };
      inside = [&solid](Vec3 p) { return signed_distance(solid, p) < 0; };
    } else {
      source = read_tri_mesh(bunny);
      bvh = std::make_unique<TriangleBvh>(source);
      dist = [&bvh](Vec3 p) { return std::sqrt(bvh->distance2(p)); };
      inside_labels = convert_volume<std::int32_t>(read_volume(work + "/" + in.name + "_labels.nii.gz"));
      inside = [&inside_labels, &g](Vec3 p) {  // the voxelised mask at the nearest voxel centre
        const Vec3 ijk = g.world_to_index(p);
        const std::int64_t i = std::clamp<std::int64_t>(std::llround(ijk.x), 0, g.nx() - 1);
        const std::int64_t j = std::clamp<std::int64_t>(std::llround(ijk.y), 0, g.ny() - 1);
        const std::int64_t k = std::clamp<std::int64_t>(std::llround(ijk.z), 0, g.nz() - 1);
        return inside_labels.data[g.index(i, j, k)] != 0;
      };
    }
    TriMesh mc = marching_cubes_closed(image, 0.5f);
    TriMesh taubin = mc, hc = mc;
    taubin_smooth(taubin);
    hc_smooth(hc);
    std::vector<std::pair<double, double>> fits;  // (log V, log F) of the runs so far
    for (std::size_t b : budgets) {
      Row r;
      r.input = in.name, r.budget = b;
      double V;
      if (fits.empty()) {
        V = double(b);
      } else {
        double beta = 0.75;
        if (fits.size() >= 2) {
          const auto& p = fits[fits.size() - 2];
          const auto& q = fits.back();
          if (std::fabs(q.first - p.first) > 1e-6) beta = (q.second - p.second) / (q.first - p.first);
        }
        beta = std::clamp(beta, 0.4, 1.2);
        V = std::exp(fits.back().first + (std::log(double(b)) - fits.back().second) / beta);
      }
      V = std::clamp(V, 200.0, std::min(4.0 * double(b) + 2000, 250000.0));
      r.max_vertices = std::size_t(std::lround(V));
      const std::string dir = work + "/" + in.name + "_" + std::to_string(b);
      r.vseg_wall = c.vseg_run("surface", "surface/run_" + in.name + "_" + std::to_string(b),
                               {"run", vol, "-o", dir, "--not-ct", "--window", "0:1", "--classes", "2", "--regions", "2", "--no-volumes",
                                "--max-vertices", std::to_string(r.max_vertices), "--seed", std::to_string(c.seed), "-q"},
                               dir + "/report.json");
      const Json rep = read_json(dir + "/report.json");
      const std::string region = region_surface_of(rep, &r.regions);
      TriMesh ours = region.empty() ? TriMesh{} : read_tri_mesh(dir + "/" + region + ".stl");
      const std::size_t F = ours.num_faces();
      if (F > 0) fits.push_back({std::log(V), std::log(double(F))});
      TriMesh t = taubin, h = hc;
      DecimateParams dp;
      dp.target_faces = F > 0 ? F : b;
      decimate_qem(t, dp);
      decimate_qem(h, dp);
      // VSeg's final tet mesh: its quality, and its surface under the exact labels
      const TetMesh tm = read_tet_mesh(dir + "/mesh.msh");
      const TetMeshQuality q = tet_mesh_quality(tm);
      r.tets = tm.num_tets();
      std::vector<std::int32_t> exact(r.tets);
      std::vector<double> centroid_d(r.tets);
      {
        const std::int64_t T = std::int64_t(r.tets);
#pragma omp parallel for schedule(static) num_threads(c.threads)
        for (std::int64_t ti = 0; ti < T; ++ti) {
          const std::uint32_t* v = &tm.tet[4 * std::size_t(ti)];
          const Vec3 gc = 0.25 * (tm.points[v[0]] + tm.points[v[1]] + tm.points[v[2]] + tm.points[v[3]]);
          centroid_d[std::size_t(ti)] = dist(gc) / voxel;
          exact[std::size_t(ti)] = inside(gc) ? 1 : 0;
        }
      }
      TriMesh oracle;
      {
        RegionSurfaceOptions ro;
        ro.labels = {1};
        const std::vector<RegionSurface> rs = region_surfaces(tm, tet_adjacency(tm), exact, ro);
        if (!rs.empty()) {
          const TriMesh& sm = rs[0].mesh;
          oracle.points = sm.points;
          for (std::size_t f = 0; f < sm.num_faces(); ++f)
            if (sm.face_label.empty() || sm.face_label[f] != kHullLabel)
              for (int k = 0; k < 3; ++k) oracle.tri.push_back(sm.tri[3 * f + std::size_t(k)]);
        }
      }
      const TriMesh* ms[kM] = {&ours, &t, &h, &oracle};
      for (int k = 0; k < kM; ++k) {
        r.err[k] = measure(*ms[k], dist, voxel, samples, c.seed + 17, c.threads);
        if (b == mid) r.angles[k] = tri_mesh_angles(*ms[k]);
      }
      if (b == mid || b == hist_a || b == hist_b) {
        for (int k = 0; k < kM; ++k) r.surf[k] = *ms[k];
      } else {
        for (int k = 0; k < kM; ++k) r.err[k].samples.clear(), r.err[k].vertex.clear();
      }
      double mn = 180;
      std::size_t good = 0;
      for (double a : q.min_dihedral) mn = std::min(mn, a), good += a >= 30.0;
      r.min_dihedral = mn, r.frac30 = r.tets ? double(good) / double(r.tets) : kNaN;
      for (std::size_t ti = 0; ti < r.tets; ++ti)
        if (q.min_dihedral[ti] < kSliverDeg) ++r.slivers, r.slivers_near += centroid_d[ti] < 1.0;
      if (b == mid) {
        for (std::size_t ti = 0; ti < r.tets; ++ti) res.near.push_back({centroid_d[ti], q.min_dihedral[ti]});
        res.mid_dihedral = q.min_dihedral;
        res.has_mid = true;
        if (!in.solid || in.name == "box") {
          double lo = 1e300, hi = -1e300;
          for (std::size_t v = 0; v < tm.num_points(); ++v) lo = std::min(lo, tm.points[v].x), hi = std::max(hi, tm.points[v].x);
          res.cut = cut_mesh(tm, q.min_dihedral, 0.5 * (lo + hi), res.cut_scalars);
        }
      }
      res.rows.push_back(std::move(r));
    }
  };
  {
    std::vector<std::function<void()>> tasks;
    std::vector<double> cost;
    for (std::size_t ii = 0; ii < inputs.size(); ++ii) {
      tasks.push_back([&run_input, ii] { run_input(ii); });
      // rough CPU seconds (the solids' chains ~140 s at 128^3, the bunny's a little less): the
      // longest tasks of the whole run, started first
      cost.push_back(double(N) * double(N) * double(N) / (inputs[ii].solid ? 15000.0 : 16000.0));
    }
    c.map(tasks, cost);
  }
  // merged in input order: the same tables and figures whatever the order the tasks ended in
  std::vector<Row> rows;
  std::vector<std::pair<double, double>> near;
  std::map<std::string, std::vector<double>> mid_dihedrals;
  TriMesh cut;
  std::vector<double> cut_scalars;
  std::string cut_name;
  for (std::size_t ii = 0; ii < inputs.size(); ++ii) {
    InputResult& res = results[ii];
    for (Row& r : res.rows) rows.push_back(std::move(r));
    near.insert(near.end(), res.near.begin(), res.near.end());
    if (res.has_mid) mid_dihedrals[inputs[ii].name] = std::move(res.mid_dihedral);
    // the bunny's cut if there is one, else the box's
    if (res.cut.num_faces() > 0 && (cut_name.empty() || !inputs[ii].solid))
      cut = std::move(res.cut), cut_scalars = std::move(res.cut_scalars), cut_name = inputs[ii].name;
  }

  // ---- tables -----------------------------------------------------------------------------
  report::Table acc{{"input", "budget", "method", "faces", "mean (vox)", "RMS (vox)", "max (vox)", "triangles >= 30 deg",
                     "VSeg max_vertices", "VSeg regions", "VSeg run s"},
                    {}};
  for (const Row& r : rows)
    for (int k = 0; k < kM; ++k)
      acc.rows.push_back({r.input, std::to_string(r.budget), kMethods[k], std::to_string(r.err[k].faces), num(r.err[k].mean, 4),
                          num(r.err[k].rms, 4), num(r.err[k].max, 3), pct(r.err[k].angle30),
                          k == 0 ? std::to_string(r.max_vertices) : "", k == 0 ? std::to_string(r.regions) : "",
                          k == 0 ? num(r.vseg_wall, 1) : ""});
  write_table(c, "surface_accuracy", acc);

  // ---- Fig. 6.1: error histograms of the bunny at two budgets ---------------------------------
  d.heading(2, "6.1 Surface accuracy");
  d.paragraph(std::to_string(kinds.size()) + " solids and the Stanford bunny (scaled to a 1 mm voxel) rasterised at " + std::to_string(N) + "^3 with partial volume (`vseg phantom`). "
              "**VSeg** is the whole method (`vseg run --not-ct --window 0:1 --classes 2 --regions 2 --max-vertices V`), its surface that of "
              "the brightest region; **MC+Taubin** and **MC+HC** are marching cubes at 0.5, smoothed, then QEM-decimated to VSeg's "
              "face count of the same budget, so every comparison is at equal face count. **VSeg mesh, exact labels** is "
              "VSeg's final tet mesh with every tet labelled by the exact inside test at its centroid: the mesher apart from "
              "the classification (its face count is its own). Errors are Metro's direction "
              "(surface -> original): the exact distance to the solid, or to the bunny's source mesh, at " +
              std::to_string(samples) + " area-uniform samples per surface (and at the vertices for the maximum), in voxels.");
  const Row* ha = nullptr;
  const Row* hb = nullptr;
  for (const Row& r : rows) {
    if (r.input != "bunny") continue;
    if (r.budget == hist_a) ha = &r;
    if (r.budget == hist_b) hb = &r;
  }
  std::vector<std::string> fig61;
  for (const Row* r : {ha, hb}) {
    if (!r) continue;
    std::vector<double> all;
    for (int k = 0; k < kM; ++k) all.insert(all.end(), r->err[k].samples.begin(), r->err[k].samples.end());
    const double hi = std::max(1e-6, percentile(all, 0.995));
    report::Plot p;
    p.title = "bunny, ~" + std::to_string(r->budget) + " faces (VSeg " + std::to_string(r->err[0].faces) + ")";
    p.x.label = "distance to the original surface (voxels)";
    p.y.label = "fraction of samples (log)";
    p.y.log = true, p.y.lo = 1e-4, p.y.hi = 1;  // log: the baselines' one tall bin and VSeg's long tail both show
    p.x.lo = 0, p.x.hi = hi;
    for (int k = 0; k < kM; ++k)
      p.histograms.push_back({kMethods[k], 0, hi, histogram_fractions(r->err[k].samples, 0, hi, 40), ""});
    const std::string name = "fig6_1_bunny_hist_" + std::to_string(r->budget);
    write_svg(c, name, report::plot_svg(p));
    fig61.push_back(name + ".svg");
  }
  if (!fig61.empty())
    d.figure_row(fig61, "Fig. 6.1: histograms of the surface error of the bunny at two budgets (last bin: everything beyond "
                        "the 99.5th percentile).", 520);

  // ---- Fig. 6.2: mean and max error against face count ---------------------------------------
  auto method_series = [&](const std::vector<std::string>& names, bool use_max) {
    report::Plot p;
    p.x.label = "faces";
    p.x.log = true;
    p.y.label = use_max ? "maximum error (voxels)" : "mean error (voxels)";
    for (int k = 0; k < kM; ++k) {
      report::Series s;
      s.label = kMethods[k];
      for (std::size_t b : budgets) {
        double f = 0, e = 0;
        int n = 0;
        for (const Row& r : rows)
          if (r.budget == b && std::find(names.begin(), names.end(), r.input) != names.end() && r.err[k].faces > 0)
            f += double(r.err[k].faces), e += use_max ? r.err[k].max : r.err[k].mean, ++n;
        if (n == 0) continue;
        s.x.push_back(f / n), s.y.push_back(e / n);
      }
      p.series.push_back(s);
    }
    return p;
  };
  std::vector<std::string> solids;
  for (const Input& in : inputs)
    if (in.solid) solids.push_back(in.name);
  std::vector<std::string> fig62;
  for (int which = 0; which < 2; ++which)
    for (int use_max = 0; use_max < 2; ++use_max) {
      if (which == 1 && std::find_if(inputs.begin(), inputs.end(), [](const Input& i) { return !i.solid; }) == inputs.end()) continue;
      report::Plot p = method_series(which == 0 ? solids : std::vector<std::string>{"bunny"}, use_max != 0);
      p.title = std::string(which == 0 ? "solids (average)" : "bunny") + (use_max ? ": maximum error" : ": mean error");
      p.width = 520, p.height = 360;
      const std::string name = std::string("fig6_2_") + (which == 0 ? "solids" : "bunny") + (use_max ? "_max" : "_mean");
      write_svg(c, name, report::plot_svg(p));
      fig62.push_back(name + ".svg");
    }
  d.figure_row(fig62, "Fig. 6.2: mean and maximum surface error against face count, per method (solids: the average over "
                      "the solids at each budget; x is the average face count).", 420);

  // per-input summary table: mean error of each method per budget
  report::Table summ{{"input"}, {}};
  for (std::size_t b : budgets) summ.header.push_back("~" + std::to_string(b) + " faces: VSeg / exact labels / Taubin / HC");
  for (const Input& in : inputs) {
    std::vector<std::string> cells{in.name};
    for (std::size_t b : budgets) {
      std::string cell = "-";
      for (const Row& r : rows)
        if (r.input == in.name && r.budget == b)
          cell = num(r.err[0].mean, 3) + " / " + num(r.err[3].mean, 3) + " / " + num(r.err[1].mean, 3) + " / " +
                 num(r.err[2].mean, 3) + " (" + std::to_string(r.err[0].faces) + " f)";
      cells.push_back(cell);
    }
    summ.rows.push_back(cells);
  }
  d.table(summ, "Mean error per input and budget (VSeg's face count in brackets; the baselines have the same). Every "
                "figure of every method: ", "surface_accuracy.csv");

  // ---- Fig. 6.3: surfaces coloured by error -----------------------------------------------------
  auto render_errors = [&](const std::string& input, const std::string& name) -> std::string {
    for (const Row& r : rows) {
      if (r.input != input || r.budget != mid || r.surf[0].num_faces() == 0) continue;
      std::vector<double> all;
      const int order[kM] = {0, 3, 1, 2};
      for (int k = 0; k < kM; ++k) all.insert(all.end(), r.err[k].vertex.begin(), r.err[k].vertex.end());
      std::vector<RenderItem> items(kM);
      for (int i = 0; i < kM; ++i)
        items[std::size_t(i)].mesh = &r.surf[order[i]], items[std::size_t(i)].vertex_scalars = r.err[order[i]].vertex;
      RenderOptions o;
      o.width = 340, o.height = 340;
      o.view = view_preset("iso");
      if (input == "bunny") o.view.dir = {0, 0, -1}, o.view.up = {0, 1, 0};  // its side, ears up (the model's y is up)
      o.scalar_lo = 0, o.scalar_hi = std::max(1e-6, percentile(all, 0.99));
      o.bar_label = "voxels";
      o.threads = c.threads;
      const RgbImage img = render_panels(items, o,
                                         {"VSeg " + std::to_string(r.err[0].faces) + " faces", "VSeg mesh exact labels", "MC+Taubin", "MC+HC"});
      write_png_image(c.path(name + ".png"), img);
      return name + ".png";
    }
    return "";
  };
  std::vector<std::string> fig63;
  for (const std::string& in : {std::string("bunny"), std::string("box"), std::string("cone")}) {
    const std::string f = render_errors(in, "fig6_3_error_" + in);
    if (!f.empty()) fig63.push_back(f);
  }
  for (const std::string& f : fig63)
    d.figure(f, "Fig. 6.3: " + f.substr(13, f.size() - 17) + " at ~" + std::to_string(mid) +
                    " faces, each vertex coloured by its distance to the original surface (one scale for the four; "
                    "the top 1% saturate).");

  // ---- 6.2: quality -------------------------------------------------------------------------
  d.heading(2, "6.2 Mesh quality");
  report::Table qual{{"input", "budget", "tets", "min dihedral (deg)", "tets >= 30 deg"}, {}};
  for (const Row& r : rows)
    qual.rows.push_back({r.input, std::to_string(r.budget), std::to_string(r.tets), num(r.min_dihedral, 2), pct(r.frac30, 2)});
  write_table(c, "mesh_quality", qual);
  {
    report::Plot p;
    p.title = "min dihedral angle of every tet, VSeg meshes at ~" + std::to_string(mid) + " faces";
    p.x.label = "min dihedral (deg)";
    p.y.label = "fraction of tets";
    p.x.lo = 0, p.x.hi = 90;
    p.width = 720;
    for (const auto& [name, v] : mid_dihedrals) p.histograms.push_back({name, 0, 90, histogram_fractions(v, 0, 90, 45), ""});
    write_svg(c, "fig6_4_min_dihedral_hist", report::plot_svg(p));
  }
  std::string cut_png;
  if (cut.num_faces() > 0) {
    RenderItem it;
    it.mesh = &cut;
    it.face_scalars = cut_scalars;
    RenderOptions o;
    o.width = 700, o.height = 560;
    o.view = view_from_eye({-1, -0.45, 0.35});
    o.scalar_lo = 0, o.scalar_hi = 70;
    o.bar_label = "min dihedral (deg)";
    o.smooth = false;
    o.wireframe = true;
    o.wire_width = 0.6;
    o.threads = c.threads;
    write_png_image(c.path("fig6_4_cut_" + cut_name + ".png"), render_meshes({it}, o));
    cut_png = "fig6_4_cut_" + cut_name + ".png";
  }
  d.paragraph("Every tet of VSeg's final mesh (`mesh.msh`, after sliver removal) is counted. Per budget: ");
  d.table(qual, "", "mesh_quality.csv");
  if (!cut_png.empty())
    d.figure_row({"fig6_4_min_dihedral_hist.svg", cut_png},
                 "Fig. 6.4: histograms of the min dihedral angle (left) and a cut through the " + cut_name +
                     " mesh at x = its centre, every face coloured by its tet's min dihedral (right).", 520);
  // triangle angles
  {
    report::Plot p;
    p.title = "triangle angles of the surfaces at ~" + std::to_string(mid) + " faces (all inputs)";
    p.x.label = "angle (deg)";
    p.y.label = "fraction of angles";
    p.x.lo = 0, p.x.hi = 180;
    for (int k = 0; k < kM; ++k) {
      std::vector<double> a;
      for (const Row& r : rows) a.insert(a.end(), r.angles[k].begin(), r.angles[k].end());
      if (!a.empty()) p.histograms.push_back({kMethods[k], 0, 180, histogram_fractions(a, 0, 180, 60), ""});
    }
    write_svg(c, "fig6_5_triangle_angles", report::plot_svg(p));
  }
  // quality against distance to the boundary
  const double dmax = 8, bw = 0.5;
  const std::size_t nb = std::size_t(dmax / bw);
  std::vector<std::vector<double>> bins(nb);
  for (const auto& [dd, q] : near) bins[std::min(nb - 1, std::size_t(dd / bw))].push_back(q);
  report::Table nt{{"distance to boundary (vox)", "tets", "mean min dihedral", "1st percentile", "min", "tets < 30 deg"}, {}};
  report::Series smean{"mean", {}, {}}, sp1{"1st percentile", {}, {}}, smin{"minimum", {}, {}};
  smin.dashed = true;
  for (std::size_t i = 0; i < nb; ++i) {
    if (bins[i].empty()) continue;
    double s = 0, mn = 180;
    std::size_t bad = 0;
    for (double q : bins[i]) s += q, mn = std::min(mn, q), bad += q < 30;
    const double x = (double(i) + 0.5) * bw;
    smean.x.push_back(x), smean.y.push_back(s / double(bins[i].size()));
    sp1.x.push_back(x), sp1.y.push_back(percentile(bins[i], 0.01));
    smin.x.push_back(x), smin.y.push_back(mn);
    nt.rows.push_back({num(double(i) * bw, 1) + (i + 1 == nb ? "+" : ".." + num(double(i + 1) * bw, 1)),
                       std::to_string(bins[i].size()), num(s / double(bins[i].size()), 2), num(percentile(bins[i], 0.01), 2),
                       num(mn, 2), pct(double(bad) / double(bins[i].size()), 3)});
  }
  write_table(c, "quality_vs_boundary_distance", nt);
  {
    report::Plot p;
    p.title = "min dihedral against distance to the nearest boundary (all inputs, ~" + std::to_string(mid) + " faces)";
    p.x.label = "distance of the tet's centroid to the original surface (voxels)";
    p.y.label = "min dihedral (deg)";
    p.y.lo = 0, p.y.hi = 80;
    p.width = 720;
    p.series = {smean, sp1, smin};
    write_svg(c, "fig6_5b_quality_vs_distance", report::plot_svg(p));
  }
  d.figure_row({"fig6_5_triangle_angles.svg", "fig6_5b_quality_vs_distance.svg"},
               "Fig. 6.5: triangle angles of VSeg's surfaces against the baselines' (left); the min dihedral of VSeg's tets "
               "against their distance to the boundary (right; the thesis: quality falls near boundaries).",
               520);
  d.table(nt, "Min dihedral by distance of the tet's centroid to the original surface, all inputs at ~" + std::to_string(mid) +
                  " faces.", "quality_vs_boundary_distance.csv");
  d.paragraph("CGAL Mesh_3 is not run here (it is a benchmark-only peer): `tools/bench/bench_mesher_labels` measures it "
              "side by side with the labelled mode (paper/bench_mesher_labels_*.txt).");

  // ---- claims ----------------------------------------------------------------------------------
  {
    int below_n = 0, below_win = 0, above_n = 0, above_lose = 0, oracle_win = 0, oracle_n = 0;
    std::size_t most_faces = 0;
    std::string no_surface;  // runs whose brightest region has no face (left out of the counts)
    int no_surface_n = 0;
    for (const Row& r : rows) {
      const double best = std::min(r.err[1].mean, r.err[2].mean);
      if (r.err[3].faces > 0) ++oracle_n, oracle_win += r.err[3].mean < best;
      if (r.err[0].faces == 0) {
        no_surface += std::string(no_surface_n++ ? ", " : "") + r.input + " at " + std::to_string(r.budget) + " (" +
                      std::to_string(r.regions) + " regions)";
        continue;
      }
      most_faces = std::max(most_faces, r.err[0].faces);
      if (r.err[0].faces < 20000) ++below_n, below_win += r.err[0].mean < best;
      if (r.err[0].faces >= 35000) ++above_n, above_lose += r.err[0].mean > best;
    }
    Claim cl;
    cl.claim = "VSeg's mean surface error beats the smoothing baselines below 20k faces and loses above 35k (Fig. 6.2)";
    cl.thesis = "beats MC+Taubin and MC+HC up to 20k faces; above 35k worse than MC+HC";
    cl.ours = "below 20k faces VSeg's mean error is lower than the better baseline's in " + std::to_string(below_win) + " of " +
              std::to_string(below_n) + " runs; at 35k faces and more it is higher in " +
              (above_n ? std::to_string(above_lose) + " of " + std::to_string(above_n) + " runs"
                       : "- runs (not measured: VSeg's surfaces reached at most " + std::to_string(most_faces) +
                             " faces, whatever the budget)") +
              ". VSeg's mesh with exact labels (the mesher alone) beats the better baseline in " + std::to_string(oracle_win) +
              " of " + std::to_string(oracle_n) + " runs" +
              (no_surface_n ? ". Left out: " + std::to_string(no_surface_n) + " run(s) where VSeg's brightest region has no "
                              "surface (the merging left many regions): " + no_surface
                            : std::string(""));
    const bool wins_below = below_n > 0 && 2 * below_win > below_n;
    if (below_n == 0)
      cl.verdict = "not measured";
    else if (!wins_below)
      cl.verdict = "not reproduced";
    else if (above_n == 0)
      cl.verdict = "reproduced below 20k (35k+ not measured)";
    else
      cl.verdict = 2 * above_lose > above_n ? "reproduced" : "beaten";
    c.claims.push_back(cl);
  }
  {
    // the inputs with sharp edges against the smooth ones (sphere, bunny): is VSeg's larger
    // maximum an effect of the edges? Its own maximum (in voxels, the same voxel everywhere)
    // should then be larger on the sharp inputs than on the smooth ones.
    int n = 0, worse = 0;
    std::vector<double> ratio, sharp_max, smooth_max;
    std::string sharp;
    for (const Row& r : rows) {
      if (r.err[0].faces == 0) continue;
      if (r.input == "sphere" || r.input == "bunny") smooth_max.push_back(r.err[0].max);
      if (r.input != "box" && r.input != "pyramid" && r.input != "cone") continue;
      if (sharp.find(r.input) == std::string::npos) sharp += (sharp.empty() ? "" : ", ") + r.input;
      const double best = std::min(r.err[1].max, r.err[2].max);
      ++n, worse += r.err[0].max > best;
      ratio.push_back(r.err[0].max / best);
      sharp_max.push_back(r.err[0].max);
    }
    const double ms = median(sharp_max), mm = median(smooth_max);
    Claim cl;
    cl.claim = "VSeg's maximum error is worse than the baselines', at sharp edges (Fig. 6.3)";
    cl.thesis = "larger maximum error along sharp edges (isotropic tets, L_min)";
    cl.ours = sharp + ": VSeg's maximum error above the better baseline's in " + std::to_string(worse) + " of " +
              std::to_string(n) + " runs (median ratio " + num(median(ratio), 2) + "); VSeg's median maximum " + num(ms, 2) +
              " voxels on these, " + num(mm, 2) + " on the smooth inputs (sphere, bunny)";
    if (n == 0)
      cl.verdict = "not measured";
    else if (2 * worse <= n)
      cl.verdict = "not reproduced (VSeg's maximum is not worse)";
    else if (std::isfinite(mm) && mm >= ms)
      cl.verdict = "reproduced in part (VSeg's maximum is worse, but no smaller on the smooth inputs: not an effect of "
                   "the edges)";
    else
      cl.verdict = "reproduced";
    c.claims.push_back(cl);
  }
  {
    double mn = 180;
    std::size_t good = 0, total = 0, slivers = 0, slivers_near = 0;
    for (const Row& r : rows) {
      mn = std::min(mn, r.min_dihedral);
      good += std::size_t(std::lround(r.frac30 * double(r.tets))), total += r.tets;
      slivers += r.slivers, slivers_near += r.slivers_near;
    }
    double qnear = kNaN, qfar = kNaN;
    if (!smean.y.empty()) qnear = smean.y.front(), qfar = smean.y.back();
    Claim cl;
    cl.claim = "slivers remain near boundaries; tet quality falls near them (Fig. 6.4)";
    cl.thesis = "poorly shaped tets and slivers close to the boundary; no guaranteed smallest dihedral";
    cl.ours = "worst tet of all " + std::to_string(rows.size()) + " meshes " + num(mn, 2) + " deg; " + std::to_string(slivers) +
              " tet(s) below " + num(kSliverDeg, 0) + " deg in " + std::to_string(total) + ", " + std::to_string(slivers_near) +
              " of them within 1 voxel of the surface; " + pct(total ? double(good) / double(total) : kNaN, 2) +
              " of tets >= 30 deg; mean min dihedral " + num(qnear, 1) + " deg within 0.5 voxel of the surface, " +
              num(qfar, 1) + " deg far from it";
    const std::string lower = qnear < qfar ? "quality still lower" : "quality not lower";
    if (slivers == 0)
      cl.verdict = "beaten (no tet below " + num(kSliverDeg, 0) + " deg; " + lower + " near boundaries)";
    else if (2 * slivers_near > slivers)
      cl.verdict = "reproduced (" + std::string(double(slivers) < 1e-4 * double(total) ? "rare: " : "") +
                   std::to_string(slivers) + " of " + std::to_string(total) + " tets, most near the surface)";
    else
      cl.verdict = "not reproduced (the few slivers are not near the boundaries)";
    c.claims.push_back(cl);
  }
  {
    double a[kM] = {0, 0, 0, 0};
    std::size_t n[kM] = {0, 0, 0, 0};
    for (const Row& r : rows)
      for (int k = 0; k < kM; ++k)
        if (r.budget == mid && r.err[k].faces) a[k] += r.err[k].angle30 * double(r.err[k].faces), n[k] += r.err[k].faces;
    Claim cl;
    cl.claim = "VSeg's surfaces have well-shaped triangles, MC+HC's do not (Fig. 6.5)";
    cl.thesis = "well-shaped triangles over the whole surface, sized to the local complexity";
    cl.ours = "triangles with all angles >= 30 deg at ~" + std::to_string(mid) + " faces: VSeg " +
              pct(n[0] ? a[0] / double(n[0]) : kNaN) + ", MC+Taubin " + pct(n[1] ? a[1] / double(n[1]) : kNaN) + ", MC+HC " +
              pct(n[2] ? a[2] / double(n[2]) : kNaN);
    cl.verdict = n[0] == 0 ? "not measured" : a[0] / double(n[0]) > a[2] / double(std::max<std::size_t>(1, n[2])) ? "reproduced" : "not reproduced";
    c.claims.push_back(cl);
  }
  return sec;
}

}  // namespace vseg::experiment
