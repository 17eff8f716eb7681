// bench_mesher_labels: the labelled mode of the mesher (mesh_labels, src/mesh/labelled.hpp)
// against CGAL's Mesh_3 on the same label image, side by side in one run (issue 13).
//
//   build/bin/bench_mesher_labels [--quick] [--runs N] [--max-vertices N] [--no-mesh3]
//
//   --quick           a small image (100 x 110 x 40 voxels of 2 x 2 x 5 mm), same criteria:
//                     a smoke test, the goals are only meaningful at the full size
//   --runs N          timed runs of each mesher (median; default 1, the full size is slow)
//   --max-vertices N  vseg's vertex target; default: Mesh_3's vertex count (without
//                     Mesh_3: 52000, its count in the issue, at the full size; 0 with --quick)
//   --no-mesh3        skip Mesh_3 (profiling vseg's side; give --max-vertices, e.g. 69500)
//
// The label image. The head phantom (volume/phantom_head.hpp) on a 400 x 440 x 160 grid of
// 0.5 x 0.5 x 1.25 mm (a 200 x 220 x 200 mm field of view; the adult head fits at scale 1;
// labels only, so no PSF and no noise; 4^3 sub-cells per voxel as by default), its nine
// tissues grouped into three labels plus background:
//   0 background  air outside the head and sinus air (Mesh_3 leaves label 0 unmeshed)
//   1 soft        soft tissue (skin, muscle) and fat
//   2 bone        cortical bone and diploe
//   3 brain       CSF, grey and white matter (everything inside the inner table)
// Deterministic: the phantom does not depend on the thread count.
//
// Mesh_3 (benchmark peer only, never linked into the engine; Debian 12, as root):
//   apt-get install -y --no-install-recommends libcgal-dev
// then reconfigure: CMake defines VSEG_HAVE_CGAL=1 for every benchmark ("benchmark peers"
// line). Labeled_mesh_domain_3::create_labeled_image_mesh_domain on a CGAL::Image_3 built in
// memory (uint8 voxels, the image frame: voxel (0,0,0) at the origin; the grid's origin is
// added back in double afterwards), make_mesh_3 with facet angle 30 deg, facet size 3 mm,
// facet distance 1 mm, cell radius-edge ratio 3, cell size 3 mm; refinement, then perturb
// and exude (make_mesh_3's defaults, passed explicitly; no Lloyd, no ODT), sequential
// (Sequential_tag: the parallel tag needs TBB, libtbb-dev, only suggested by libcgal-dev).
// CGAL 5.5 gives perturb and exude, by default, a wall-clock budget equal to the time the
// refinement took, so Mesh_3's tets (not its vertices) vary a little from run to run and
// with the machine's load.
// Only make_mesh_3 is timed. The cells in the complex become a TetMesh (vertices used by
// them, tets positively oriented by our orient3d, region = subdomain index = label).
// Without libcgal-dev the program builds and runs the vseg side alone and says so.
//
// vseg: mesh_labels(labels, MeshParams with max_vertices = Mesh_3's vertex count, the other
// parameters at their defaults, 2 threads), timed as a whole (label interfaces, sizing
// field, adaptation, the tets' labels, the rasterised labels and the region surfaces: more
// than the meshing alone).
//
// Measured the same way for both meshes: the tets rasterised back to the input grid
// (mesh/rasterize.hpp: rasterize + labels_to_volume; voxels in no tet count as label 0),
// precision / recall / F-measure per label (volume/label_metrics.hpp) and their means
// weighted by the label's voxel count (the figure `vseg mesh --labels` reports, label 0
// included; and over labels 1-3 alone), the minimal dihedral angle and the fraction of tets
// whose minimal dihedral is >= 30 deg (delaunay/quality.hpp), vertices, tets, and covering
// (sum of the tet volumes against the box of voxel centres and against the labelled
// volume: Mesh_3 meshes only labels 1-3 and vseg the whole box, so this is reported, not
// compared).
//
// Goals (issue 13, at the full size): vseg >= 3x faster than Mesh_3 (there: 13.6 s for 52k
// vertices), voxel-weighted F-measure >= Mesh_3's (0.976 there), min dihedral >= Mesh_3's
// (Mesh_3 gives 6-12 deg, 94-95.5% of tets >= 30 deg with these settings). Each is printed
// with pass / MISS; nothing here is tuned to pass.
//
// Output: the inputs and per-run times (wall, the goal's measure, and the process's CPU
// seconds, the steadier figure on a shared machine), vseg's stages (core/report.hpp's stage
// log, summed by name over the last run) and growth trials, a side-by-side table, the goals,
// then CSV rows (bench_common.hpp) of the timed phases.
#include <omp.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <string>
#include <unordered_map>
#include <vector>

#include "bench_common.hpp"
#include "core/error.hpp"
#include "core/mesh.hpp"
#include "core/report.hpp"
#include "delaunay/predicates.hpp"
#include "delaunay/quality.hpp"
#include "mesh/labelled.hpp"
#include "mesh/params.hpp"
#include "mesh/rasterize.hpp"
#include "volume/label_metrics.hpp"
#include "volume/phantom_head.hpp"
#include "volume/volume.hpp"

#ifdef VSEG_HAVE_CGAL
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Image_3.h>
#include <CGAL/Labeled_mesh_domain_3.h>
#include <CGAL/Mesh_complex_3_in_triangulation_3.h>
#include <CGAL/Mesh_criteria_3.h>
#include <CGAL/Mesh_triangulation_3.h>
#include <CGAL/make_mesh_3.h>
#endif

using namespace vseg;

namespace {

constexpr int kLabels = 3;  // tissue labels 1..3 (0 is the background)
const char* const kLabelName[kLabels + 1] = {"background", "soft", "bone", "brain"};

// Mesh_3's criteria (issue 13).
struct Criteria {
  double facet_angle = 30, facet_size = 3, facet_distance = 1, radius_edge = 3, cell_size = 3;
};

std::int32_t group_label(std::uint8_t head_label) {
  switch (HeadLabel(head_label)) {
    case HeadLabel::air:
    case HeadLabel::sinus: return 0;
    case HeadLabel::soft:
    case HeadLabel::fat: return 1;
    case HeadLabel::cortical:
    case HeadLabel::diploe: return 2;
    case HeadLabel::csf:
    case HeadLabel::grey:
    case HeadLabel::white: return 3;
  }
  throw Error("bench_mesher_labels: unknown head label " + std::to_string(int(head_label)));
}

struct Evaluation {
  std::size_t vertices = 0, tets = 0;
  std::vector<LabelScore> scores;  // rasterised mesh labels against the input
  double f_weighted_all = 0;       // weighted by in_b, label 0 included (as vseg mesh --labels)
  double f_weighted_tissue = 0;    // labels 1..3 only
  double min_dihedral = 0, median_min_dihedral = 0, p1_min_dihedral = 0;
  double frac_ge30 = 0, frac_lt10 = 0, frac_lt5 = 0;
  double tet_volume = 0;          // mm^3, sum of the tets' volumes
  std::size_t voxels_in_no_tet = 0;
  std::size_t flat_tets = 0;
  double seconds = 0;  // evaluation itself
};

Evaluation evaluate(const TetMesh& mesh, const Volume<std::int32_t>& labels) {
  const double s0 = bench::now_seconds();
  Evaluation e;
  e.vertices = mesh.num_points();
  e.tets = mesh.num_tets();
  const TetVoxels tv = rasterize(mesh, labels.grid());
  e.flat_tets = tv.flat_tets;
  e.voxels_in_no_tet = labels.grid().num_voxels() - tv.voxel.size();
  const Volume<std::int32_t> back = labels_to_volume(mesh.region, tv, labels.grid(), 0);
  e.scores = label_scores(back, labels);
  double wa = 0, na = 0, wt = 0, nt = 0;
  for (const LabelScore& s : e.scores) {
    wa += s.f_measure * double(s.in_b);
    na += double(s.in_b);
    if (s.label != 0) {
      wt += s.f_measure * double(s.in_b);
      nt += double(s.in_b);
    }
  }
  e.f_weighted_all = na > 0 ? wa / na : 0;
  e.f_weighted_tissue = nt > 0 ? wt / nt : 0;
  const TetMeshQuality q = tet_mesh_quality(mesh);
  const QualitySummary qs = summarize(q.min_dihedral, {5, 10, 30});
  e.min_dihedral = qs.min;
  e.median_min_dihedral = qs.p50;
  e.p1_min_dihedral = qs.p1;
  const double n = double(std::max<std::size_t>(1, qs.count));
  e.frac_lt5 = double(qs.below[0]) / n;
  e.frac_lt10 = double(qs.below[1]) / n;
  e.frac_ge30 = 1.0 - double(qs.below[2]) / n;
  for (double v : q.volume) e.tet_volume += v;
  e.seconds = bench::now_seconds() - s0;
  return e;
}

// CPU seconds of the whole process (all threads): on a shared machine a run's wall time
// includes waiting for a core, its CPU time does not.
double cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

const LabelScore* score_of(const Evaluation& e, std::int32_t label) {
  for (const LabelScore& s : e.scores)
    if (s.label == label) return &s;
  return nullptr;
}

#ifdef VSEG_HAVE_CGAL
// Puts every tet in positive orientation (orient3d > 0) by swapping two corners; returns the
// number swapped, counts the flat ones in *flat.
std::size_t orient_positively(TetMesh& m, std::size_t* flat) {
  std::size_t swapped = 0;
  *flat = 0;
  for (std::size_t t = 0; t < m.num_tets(); ++t) {
    std::uint32_t* c = &m.tet[4 * t];
    double p[4][3];
    for (int i = 0; i < 4; ++i) {
      const Vec3 v = m.points[c[i]];
      p[i][0] = v.x, p[i][1] = v.y, p[i][2] = v.z;
    }
    const double o = orient3d(p[0], p[1], p[2], p[3]);
    if (o < 0) {
      std::swap(c[2], c[3]);
      ++swapped;
    } else if (o == 0) {
      ++*flat;
    }
  }
  return swapped;
}

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Domain = CGAL::Labeled_mesh_domain_3<K>;
using Tr = CGAL::Mesh_triangulation_3<Domain, CGAL::Default, CGAL::Sequential_tag>::type;
using C3t3 = CGAL::Mesh_complex_3_in_triangulation_3<Tr>;
using Criteria3 = CGAL::Mesh_criteria_3<Tr>;

struct Mesh3Result {
  TetMesh mesh;
  std::vector<double> seconds, cpu;
  double median = 0, cpu_median = 0;
  std::size_t triangulation_vertices = 0;  // all vertices of the triangulation
  std::size_t swapped = 0, flat = 0, other_labels = 0;
};

// The label image as a CGAL::Image_3 in memory (uint8), in the image frame.
CGAL::Image_3 make_image(const Volume<std::int32_t>& labels) {
  const Grid& g = labels.grid();
  _image* im = _createImage(std::size_t(g.nx()), std::size_t(g.ny()), std::size_t(g.nz()), 1, g.spacing.x,
                            g.spacing.y, g.spacing.z, 1, WK_FIXED, SGN_UNSIGNED);
  if (!im || !im->data) throw Error("bench_mesher_labels: CGAL could not allocate the image");
  im->tx = im->ty = im->tz = 0;
  auto* d = static_cast<std::uint8_t*>(im->data);
  for (std::size_t v = 0; v < g.num_voxels(); ++v) d[v] = std::uint8_t(labels.data[v]);  // x fastest, as ours
  return CGAL::Image_3(im);
}

Mesh3Result run_mesh3(const Volume<std::int32_t>& labels, const Criteria& cr, int runs) {
  namespace P = CGAL::parameters;
  const Grid& g = labels.grid();
  const CGAL::Image_3 image = make_image(labels);
  const Domain domain = Domain::create_labeled_image_mesh_domain(image);
  const Criteria3 criteria(P::facet_angle = cr.facet_angle, P::facet_size = cr.facet_size,
                           P::facet_distance = cr.facet_distance, P::cell_radius_edge_ratio = cr.radius_edge,
                           P::cell_size = cr.cell_size);
  Mesh3Result r;
  C3t3 c3t3;
  for (int run = 0; run < runs; ++run) {
    const double s = bench::now_seconds(), c = cpu_seconds();
    c3t3 = CGAL::make_mesh_3<C3t3>(domain, criteria, P::no_lloyd(), P::no_odt(), P::perturb(), P::exude());
    r.seconds.push_back(bench::now_seconds() - s);
    r.cpu.push_back(cpu_seconds() - c);
    std::printf("  Mesh_3 run %d: %.3f s (CPU %.3f s), %zu vertices in the triangulation, %zu cells in the complex\n", run + 1,
                r.seconds.back(), r.cpu.back(), std::size_t(c3t3.triangulation().number_of_vertices()),
                std::size_t(c3t3.number_of_cells_in_complex()));
    std::fflush(stdout);
  }
  r.median = bench::median_of(r.seconds);
  r.cpu_median = bench::median_of(r.cpu);
  r.triangulation_vertices = c3t3.triangulation().number_of_vertices();
  std::unordered_map<const void*, std::uint32_t> id;
  TetMesh& m = r.mesh;
  m.tet.reserve(4 * c3t3.number_of_cells_in_complex());
  m.region.reserve(c3t3.number_of_cells_in_complex());
  for (auto cell = c3t3.cells_in_complex_begin(); cell != c3t3.cells_in_complex_end(); ++cell) {
    for (int i = 0; i < 4; ++i) {
      const auto vh = cell->vertex(i);
      auto [it, fresh] = id.try_emplace(&*vh, std::uint32_t(m.points.size()));
      if (fresh) {
        const auto& p = vh->point().point();
        m.points.push_back(g.origin + Vec3{CGAL::to_double(p.x()), CGAL::to_double(p.y()), CGAL::to_double(p.z())});
      }
      m.tet.push_back(it->second);
    }
    const int label = int(c3t3.subdomain_index(cell));
    if (label < 1 || label > kLabels) ++r.other_labels;
    m.region.push_back(std::int32_t(label));
  }
  r.swapped = orient_positively(m, &r.flat);
  return r;
}
#endif

std::string fmt(const char* f, double v) {
  char b[64];
  std::snprintf(b, sizeof b, f, v);
  return b;
}

void row(const char* name, const std::string& a, const std::string& b) {
  std::printf("  %-44s %14s %14s\n", name, a.c_str(), b.c_str());
}

}  // namespace

int main(int argc, char** argv) {
  try {
    bool quick = false;
    int runs = 1;
    long long max_vertices_arg = -1;
    bool no_mesh3 = false;
    for (int i = 1; i < argc; ++i) {
      const std::string a = argv[i];
      if (a == "--quick") {
        quick = true;
        continue;
      }
      if (a == "--no-mesh3") {
        no_mesh3 = true;
        continue;
      }
      if (i + 1 >= argc) throw Error(a + " needs a value (or is unknown)");
      if (a == "--runs") runs = std::max(1, std::atoi(argv[++i]));
      else if (a == "--max-vertices") max_vertices_arg = std::max(0LL, std::atoll(argv[++i]));
      else throw Error("unknown argument " + a);
    }
    const int threads = 2;
    omp_set_num_threads(threads);
    set_quiet(true);

    // ---- the label image ----
    HeadPhantomParams hp;
    hp.dims = quick ? std::array<std::int64_t, 3>{100, 110, 40} : std::array<std::int64_t, 3>{400, 440, 160};
    hp.spacing = quick ? Vec3{2, 2, 5} : Vec3{0.5, 0.5, 1.25};
    hp.blur_sigma_mm = 0;
    hp.noise_sigma_hu = 0;
    double t0 = bench::now_seconds();
    Volume<std::int32_t> labels;
    double head_scale = 1;
    {
      const HeadPhantom ph = make_head_phantom(hp);
      head_scale = ph.head_scale;
      labels = Volume<std::int32_t>(ph.labels.grid(), uninitialized);
      for (std::size_t v = 0; v < labels.data.size(); ++v) labels.data[v] = group_label(ph.labels.data[v]);
    }
    const double t_phantom = bench::now_seconds() - t0;
    const Grid& g = labels.grid();
    std::size_t count[kLabels + 1] = {0, 0, 0, 0};
    for (std::int32_t l : labels.data) ++count[l];
    const double voxel_volume = g.spacing.x * g.spacing.y * g.spacing.z;
    const double box_volume = double(g.nx() - 1) * g.spacing.x * double(g.ny() - 1) * g.spacing.y *
                              double(g.nz() - 1) * g.spacing.z;
    const double labelled_volume = double(count[1] + count[2] + count[3]) * voxel_volume;
    char input[128];
    std::snprintf(input, sizeof input, "head3labels_%lldx%lldx%lld_%gx%gx%gmm", (long long)g.nx(), (long long)g.ny(),
                  (long long)g.nz(), g.spacing.x, g.spacing.y, g.spacing.z);

    std::printf("bench_mesher_labels%s: the labelled mode against Mesh_3 on the head phantom's labels\n",
                quick ? " --quick" : "");
    std::printf("  sha %s, %s, %s; load average before: %s\n", bench::context().sha.c_str(),
                bench::context().cpu.c_str(), bench::context().compiler.c_str(),
                bench::shell_line("cut -d' ' -f1-3 /proc/loadavg").c_str());
    std::printf("  image: %lld x %lld x %lld voxels (%zu), spacing %g x %g x %g mm, head scale %.3f, built in %.2f s\n",
                (long long)g.nx(), (long long)g.ny(), (long long)g.nz(), g.num_voxels(), g.spacing.x, g.spacing.y,
                g.spacing.z, head_scale, t_phantom);
    std::printf("  labels:");
    for (int l = 0; l <= kLabels; ++l)
      std::printf(" %d %s %.2f%%%s", l, kLabelName[l], 100.0 * double(count[l]) / double(g.num_voxels()),
                  l < kLabels ? "," : "\n");
    const Criteria crit;
    std::printf("  Mesh_3 criteria: facet angle %g deg, facet size %g mm, facet distance %g mm, radius-edge %g, "
                "cell size %g mm; refine + perturb + exude, sequential\n",
                crit.facet_angle, crit.facet_size, crit.facet_distance, crit.radius_edge, crit.cell_size);
    std::fflush(stdout);

    // ---- Mesh_3 ----
    bool have_mesh3 = false;
    TetMesh mesh3;
    double mesh3_seconds = 0, mesh3_cpu = 0;
    std::size_t mesh3_vertices = 0;
#ifdef VSEG_HAVE_CGAL
    if (no_mesh3) {
      std::printf("  Mesh_3: skipped (--no-mesh3)\n");
    } else {
      Mesh3Result r = run_mesh3(labels, crit, runs);
      have_mesh3 = true;
      mesh3_seconds = r.median;
      mesh3_cpu = r.cpu_median;
      mesh3_vertices = r.mesh.num_points();
      std::printf("  Mesh_3: median %.3f s over %d run(s); complex: %zu vertices (triangulation %zu), %zu tets; "
                  "%zu tets reoriented, %zu flat, %zu with a label outside 1..%d\n",
                  r.median, runs, r.mesh.num_points(), r.triangulation_vertices, r.mesh.num_tets(), r.swapped, r.flat,
                  r.other_labels, kLabels);
      mesh3 = std::move(r.mesh);
    }
#else
    (void)no_mesh3;
    std::printf("  Mesh_3: skipped (libcgal-dev not found)\n");
#endif
    std::fflush(stdout);

    // ---- vseg ----
    MeshParams mp;
    if (max_vertices_arg >= 0) mp.max_vertices = std::uint64_t(max_vertices_arg);
    else if (have_mesh3) mp.max_vertices = mesh3_vertices;
    else mp.max_vertices = quick ? 0 : 52000;
    std::printf("  vseg: mesh_labels, %d threads, max_vertices %llu%s, other parameters at their defaults\n", threads,
                (unsigned long long)mp.max_vertices,
                max_vertices_arg >= 0 ? " (--max-vertices)" : have_mesh3 ? " (Mesh_3's count)" : " (no Mesh_3)");
    std::fflush(stdout);
    std::vector<double> vseg_runs, vseg_cpu;
    LabelledMesh lm;
    for (int run = 0; run < runs; ++run) {
      lm = LabelledMesh{};
      clear_stage_log();
      const double s = bench::now_seconds(), c = cpu_seconds();
      lm = mesh_labels(labels, mp, threads);
      vseg_runs.push_back(bench::now_seconds() - s);
      vseg_cpu.push_back(cpu_seconds() - c);
      std::printf("  vseg run %d: %.3f s (CPU %.3f s), %zu vertices, %zu tets, %zu iteration(s), stop: %s\n", run + 1,
                  vseg_runs.back(), vseg_cpu.back(), lm.mesh.num_points(), lm.mesh.num_tets(), lm.adapt.iterations.size(),
                  lm.adapt.stop.c_str());
      std::fflush(stdout);
    }
    const double vseg_seconds = bench::median_of(vseg_runs), vseg_cpu_seconds = bench::median_of(vseg_cpu);
    std::printf("  vseg: median %.3f s over %d run(s); %zu tets labelled by their nearest voxel\n", vseg_seconds, runs,
                lm.tets_from_nearest);
    {
      // Stages nest (the adaptation holds its trials' candidate points and initial Delaunay),
      // so the rows do not add up to the total; summed by name, in first-finishing order.
      std::vector<std::pair<std::string, std::pair<double, int>>> stages;
      for (const StageTime& st : stage_log()) {
        auto it = std::find_if(stages.begin(), stages.end(), [&](const auto& x) { return x.first == st.name; });
        if (it == stages.end()) stages.push_back({st.name, {st.seconds, 1}});
        else it->second.first += st.seconds, ++it->second.second;
      }
      std::printf("  vseg stages of the last run (s, summed by name; nested stages included in their parent):\n");
      for (const auto& x : stages) std::printf("    %-28s %8.3f  x%d\n", x.first.c_str(), x.second.first, x.second.second);
      std::printf("  vseg growth probes (scale: initial candidates):");
      for (const GrowthProbe& pr : lm.adapt.growth.probes) std::printf(" [%.4f: %zu]", pr.scale, pr.candidates);
      std::printf("\n  vseg growth trials (mesher round %d):", lm.mesher_rounds);
      for (const GrowthTrial& t : lm.adapt.growth.trials)
        std::printf(" [scale %.4f: %zu -> %zu vertices, %zu it, %.2f s, %s]", t.scale, t.initial_vertices, t.vertices,
                    t.iterations, t.seconds, t.stop.c_str());
      std::printf("\n  vseg adaptation steps, summed over the kept trial's %zu iterations (s):", lm.adapt.iterations.size());
      double st[5] = {0, 0, 0, 0, 0};
      for (const AdaptIteration& it : lm.adapt.iterations)
        st[0] += it.split_seconds, st[1] += it.split_insert_seconds, st[2] += it.variational_seconds,
            st[3] += it.refine_seconds, st[4] += it.measure_seconds;
      std::printf(" split %.3f, insert split points %.3f, variational %.3f, refinement %.3f, measures %.3f\n", st[0],
                  st[1], st[2], st[3], st[4]);
    }

    // ---- the same measures for both ----
    const Evaluation ev = evaluate(lm.mesh, labels);
    Evaluation e3;
    if (have_mesh3) e3 = evaluate(mesh3, labels);
    std::printf("  evaluation (rasterise + scores + quality): vseg %.2f s%s\n\n", ev.seconds,
                have_mesh3 ? fmt(", Mesh_3 %.2f s", e3.seconds).c_str() : "");

    auto m3 = [&](const std::string& s) { return have_mesh3 ? s : std::string("-"); };
    std::printf("  %-44s %14s %14s\n", "", "Mesh_3", "vseg");
    row("wall s (median; Mesh_3 1 thread, vseg 2)", m3(fmt("%.3f", mesh3_seconds)), fmt("%.3f", vseg_seconds));
    row("CPU s (median; process, all threads)", m3(fmt("%.3f", mesh3_cpu)), fmt("%.3f", vseg_cpu_seconds));
    row("vertices", m3(std::to_string(e3.vertices)), std::to_string(ev.vertices));
    row("tets", m3(std::to_string(e3.tets)), std::to_string(ev.tets));
    for (int l = 0; l <= kLabels; ++l) {
      const LabelScore* a = have_mesh3 ? score_of(e3, l) : nullptr;
      const LabelScore* b = score_of(ev, l);
      char name[64];
      std::snprintf(name, sizeof name, "F label %d %s (P / R)", l, kLabelName[l]);
      auto cell = [](const LabelScore* s) {
        if (!s) return std::string("-");
        char c[64];
        std::snprintf(c, sizeof c, "%.4f", s->f_measure);
        return std::string(c);
      };
      row(name, cell(a), cell(b));
      auto pr = [](const LabelScore* s) {
        if (!s) return std::string("-");
        char c[64];
        std::snprintf(c, sizeof c, "%.3f/%.3f", s->precision, s->recall);
        return std::string(c);
      };
      row("", pr(a), pr(b));
    }
    row("F voxel-weighted, labels 0-3", m3(fmt("%.4f", e3.f_weighted_all)), fmt("%.4f", ev.f_weighted_all));
    row("F voxel-weighted, labels 1-3", m3(fmt("%.4f", e3.f_weighted_tissue)), fmt("%.4f", ev.f_weighted_tissue));
    row("min dihedral, deg", m3(fmt("%.2f", e3.min_dihedral)), fmt("%.2f", ev.min_dihedral));
    row("1st percentile of min dihedral, deg", m3(fmt("%.2f", e3.p1_min_dihedral)), fmt("%.2f", ev.p1_min_dihedral));
    row("median min dihedral, deg", m3(fmt("%.2f", e3.median_min_dihedral)), fmt("%.2f", ev.median_min_dihedral));
    row("tets with min dihedral >= 30 deg, %", m3(fmt("%.2f", 100 * e3.frac_ge30)), fmt("%.2f", 100 * ev.frac_ge30));
    row("tets with min dihedral < 10 deg, %", m3(fmt("%.3f", 100 * e3.frac_lt10)), fmt("%.3f", 100 * ev.frac_lt10));
    row("tets with min dihedral < 5 deg, %", m3(fmt("%.3f", 100 * e3.frac_lt5)), fmt("%.3f", 100 * ev.frac_lt5));
    row("tet volume / box of voxel centres, %", m3(fmt("%.2f", 100 * e3.tet_volume / box_volume)),
        fmt("%.2f", 100 * ev.tet_volume / box_volume));
    row("tet volume / labelled (1-3) volume, %", m3(fmt("%.2f", 100 * e3.tet_volume / labelled_volume)),
        fmt("%.2f", 100 * ev.tet_volume / labelled_volume));
    row("voxels in no tet (counted as label 0)", m3(std::to_string(e3.voxels_in_no_tet)),
        std::to_string(ev.voxels_in_no_tet));
    row("flat tets (index space)", m3(std::to_string(e3.flat_tets)), std::to_string(ev.flat_tets));

    std::printf("\n  goals (issue 13%s)\n", quick ? "; --quick: not the goal's image, for the record only" : "");
    std::printf("  %-34s %-12s %10s %10s %10s  %s\n", "goal", "target", "Mesh_3", "vseg", "measured", "result");
    auto verdict = [&](bool pass) { return have_mesh3 ? (pass ? "pass" : "MISS") : "n/a (no Mesh_3)"; };
    auto goal = [&](const char* name, const char* target, const std::string& a, const std::string& b,
                    const std::string& measured, const char* result) {
      std::printf("  %-34s %-12s %10s %10s %10s  %s\n", name, target, a.c_str(), b.c_str(), measured.c_str(), result);
    };
    const double speed = vseg_seconds > 0 ? mesh3_seconds / vseg_seconds : 0;
    goal("speed: Mesh_3 s / vseg s", ">= 3", m3(fmt("%.3f", mesh3_seconds)), fmt("%.3f", vseg_seconds),
         m3(fmt("%.2fx", speed)), verdict(speed >= 3));
    const double cpu_speed = vseg_cpu_seconds > 0 ? mesh3_cpu / vseg_cpu_seconds : 0;
    goal("  (CPU s, for the record)", "", m3(fmt("%.3f", mesh3_cpu)), fmt("%.3f", vseg_cpu_seconds),
         m3(fmt("%.2fx", cpu_speed)), "");
    goal("F voxel-weighted, labels 0-3", ">= Mesh_3's", m3(fmt("%.4f", e3.f_weighted_all)),
         fmt("%.4f", ev.f_weighted_all), m3(fmt("%+.4f", ev.f_weighted_all - e3.f_weighted_all)),
         verdict(ev.f_weighted_all >= e3.f_weighted_all));
    goal("  (labels 1-3 only, for the record)", ">= Mesh_3's", m3(fmt("%.4f", e3.f_weighted_tissue)),
         fmt("%.4f", ev.f_weighted_tissue), m3(fmt("%+.4f", ev.f_weighted_tissue - e3.f_weighted_tissue)),
         verdict(ev.f_weighted_tissue >= e3.f_weighted_tissue));
    goal("min dihedral, deg", ">= Mesh_3's", m3(fmt("%.2f", e3.min_dihedral)), fmt("%.2f", ev.min_dihedral),
         m3(fmt("%+.2f", ev.min_dihedral - e3.min_dihedral)), verdict(ev.min_dihedral >= e3.min_dihedral));
    const double vr = mp.max_vertices ? double(ev.vertices) / double(mp.max_vertices) : 0;
    goal("vertices / max_vertices (info)", "1 +- 0.1", std::to_string(mp.max_vertices), std::to_string(ev.vertices),
         fmt("%.3f", vr), mp.max_vertices == 0 ? "n/a" : std::fabs(vr - 1) <= 0.1 ? "within" : "outside");
    std::printf("  load average after: %s; peak RSS %.0f MiB\n\n",
                bench::shell_line("cut -d' ' -f1-3 /proc/loadavg").c_str(), bench::peak_rss_mib());

    bench::print_csv_header();
    bench::CsvRow("bench_mesher_labels", "phantom_labels", input, (long long)g.num_voxels(), threads).print(t_phantom);
    if (have_mesh3)
      bench::CsvRow("bench_mesher_labels", "mesh3_make_mesh_3", input, (long long)e3.vertices, 1).print(mesh3_seconds);
    bench::CsvRow("bench_mesher_labels", "vseg_mesh_labels", input, (long long)ev.vertices, threads).print(vseg_seconds);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_mesher_labels: %s\n", e.what());
    return 2;
  }
}
