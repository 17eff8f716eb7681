// bench_candidates: the pipeline's candidate-point filter, the old hash grid
// (candidate_points_grid) against the kd-tree version (candidate_points), on the inputs a
// `vseg run` wrote.
//
//   bench_candidates [--edges F] [--corners F] [--sizing F] [--report F] [--L_min MM]
//                    [--runs R] [--grid-from VOLUME] [--new-only K]
//
// Inputs (defaults from `vseg run data/Cranium.inv3 -o /tmp/cranium_run`):
//   --edges    /tmp/cranium_run/edges.xyz      sub-voxel edge points (round-trip decimal)
//   --corners  /tmp/cranium_run/corners.xyz    SUSAN corners
//   --sizing   /tmp/cranium_run/sizing.nii.gz  sizing field h (float32 voxels, exact)
//   --report   /tmp/cranium_run/report.json    L_min (parameters.L_min_mm) and the pipeline's
//                                              own counts, which both versions must reproduce
//   --grid-from VOLUME  take the grid geometry from VOLUME (e.g. data/Cranium.inv3) instead of
//              the NIfTI header, whose spacing and origin are float32; reports any difference.
// The two versions run alternately, R rounds (default 3), after one warm-up run of the new
// one; prints the median, min and max of each, the ratio of the medians, and checks on every
// run that both keep the same points in the same order. --new-only K runs only the kd-tree
// version, K times (for perf record), and prints its median.
#include <omp.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "bench_common.hpp"
#include "core/error.hpp"
#include "core/file_util.hpp"
#include "io/json.hpp"
#include "io/mesh_io.hpp"
#include "io/volume_io.hpp"
#include "mesh/candidates.hpp"

using namespace vseg;

namespace {

bool same(const CandidatePoints& a, const CandidatePoints& b) {
  return a.points.x == b.points.x && a.points.y == b.points.y && a.points.z == b.points.z &&
         a.from_corners == b.from_corners && a.from_edges == b.from_edges && a.from_box == b.from_box;
}

void print_grid(const char* what, const Grid& g) {
  std::printf("  %-22s spacing %.17g %.17g %.17g  origin %.17g %.17g %.17g\n", what, g.spacing.x,
              g.spacing.y, g.spacing.z, g.origin.x, g.origin.y, g.origin.z);
}

}  // namespace

int main(int argc, char** argv) {
  try {
    std::string edges_path = "/tmp/cranium_run/edges.xyz", corners_path = "/tmp/cranium_run/corners.xyz",
                sizing_path = "/tmp/cranium_run/sizing.nii.gz", report_path = "/tmp/cranium_run/report.json",
                grid_from;
    double L_min = -1;
    int runs = 3, new_only = 0;
    for (int i = 1; i < argc; ++i) {
      std::string a = argv[i];
      if (i + 1 >= argc) throw Error("bench_candidates: " + a + " needs a value (or is unknown)");
      std::string v = argv[++i];
      if (a == "--edges") edges_path = v;
      else if (a == "--corners") corners_path = v;
      else if (a == "--sizing") sizing_path = v;
      else if (a == "--report") report_path = v;
      else if (a == "--grid-from") grid_from = v;
      else if (a == "--L_min") L_min = std::atof(v.c_str());
      else if (a == "--runs") runs = std::max(1, std::atoi(v.c_str()));
      else if (a == "--new-only") new_only = std::max(1, std::atoi(v.c_str()));
      else throw Error("bench_candidates: unknown argument " + a);
    }

    double t0 = bench::now_seconds();
    Points edges = read_points_xyz(edges_path);
    Points corners = read_points_xyz(corners_path);
    AnyVolume any = read_volume(sizing_path);
    if (!std::holds_alternative<Volume<float>>(any)) throw Error(sizing_path + ": expected float32 voxels");
    Volume<float> h = std::move(std::get<Volume<float>>(any));
    long long expect_total = -1, expect_edges = -1;
    std::string report_text;
    if (!report_path.empty() && std::filesystem::exists(report_path)) {
      Json rep = Json::parse(read_file_text(report_path), report_path);
      if (L_min < 0) L_min = rep.at("parameters").at("L_min_mm").as_number();
      expect_total = rep.at("initial_mesh").at("candidate_points").as_int();
      expect_edges = rep.at("initial_mesh").at("from_edges").as_int();
    }
    if (L_min < 0) L_min = 1.5;
    std::printf("bench_candidates: %zu edge points (%s), %zu corners (%s), sizing %lld x %lld x %lld (%s)\n",
                edges.size(), edges_path.c_str(), corners.size(), corners_path.c_str(), (long long)h.nx(),
                (long long)h.ny(), (long long)h.nz(), sizing_path.c_str());
    std::printf("  L_min %g mm, %d rounds, %d OpenMP threads, sha %s, read in %.2f s\n", L_min, runs,
                omp_get_max_threads(), bench::context().sha.c_str(), bench::now_seconds() - t0);
    if (!grid_from.empty()) {
      Grid g = grid_of(read_volume(grid_from));
      if (g.dims != h.dims) throw Error(grid_from + ": dims differ from " + sizing_path);
      std::printf("  grid of %s %s the NIfTI header's\n", grid_from.c_str(),
                  g.same_geometry(h.grid()) ? "equals" : "differs from");
      if (!g.same_geometry(h.grid())) {
        print_grid(sizing_path.c_str(), h.grid());
        print_grid(grid_from.c_str(), g);
        static_cast<Grid&>(h) = g;
      }
    }

    CandidatePoints ref = candidate_points(h, corners, edges, L_min);  // warm-up
    if (new_only > 0) {
      bench::Timing t = bench::time_runs(new_only, 0, [&] {
        if (!same(candidate_points(h, corners, edges, L_min), ref)) throw Error("bench_candidates: runs differ");
      });
      std::printf("  kd-tree only: median %.4f s, min %.4f s, max %.4f s over %d runs; %zu points kept\n",
                  t.median, t.min, t.max, new_only, ref.points.size());
      return 0;
    }
    std::vector<double> t_old, t_new;
    bool all_same = true;
    for (int r = 0; r < runs; ++r) {
      double s = bench::now_seconds();
      CandidatePoints a = candidate_points_grid(h, corners, edges, L_min);
      t_old.push_back(bench::now_seconds() - s);
      s = bench::now_seconds();
      CandidatePoints b = candidate_points(h, corners, edges, L_min);
      t_new.push_back(bench::now_seconds() - s);
      bool ok = same(a, b) && same(b, ref);
      all_same = all_same && ok;
      std::printf("  round %d: grid %.3f s, kd-tree %.4f s, %s\n", r + 1, t_old.back(), t_new.back(),
                  ok ? "same points" : "DIFFERENT POINTS");
    }
    auto minmax = [](std::vector<double> v) {
      std::sort(v.begin(), v.end());
      return std::pair<double, double>(v.front(), v.back());
    };
    double m_old = bench::median_of(t_old), m_new = bench::median_of(t_new);
    auto [lo_old, hi_old] = minmax(t_old);
    auto [lo_new, hi_new] = minmax(t_new);
    std::printf("\n  %-26s %10s %10s %10s\n", "version", "median s", "min s", "max s");
    std::printf("  %-26s %10.3f %10.3f %10.3f\n", "hash grid (old pipeline)", m_old, lo_old, hi_old);
    std::printf("  %-26s %10.4f %10.4f %10.4f\n", "kd-tree (candidate_points)", m_new, lo_new, hi_new);
    std::printf("  ratio old / new: %.1fx\n", m_old / m_new);
    std::printf("  kept: %zu corners + %zu edge points + %zu box corners = %zu points; both versions %s\n",
                ref.from_corners, ref.from_edges, ref.from_box, ref.points.size(),
                all_same ? "identical on every run" : "DIFFER");
    bool report_ok = true;
    if (expect_total >= 0) {
      report_ok = (long long)ref.points.size() == expect_total && (long long)ref.from_edges == expect_edges;
      std::printf("  pipeline report: %lld candidate points, %lld from edges: %s\n", expect_total, expect_edges,
                  report_ok ? "reproduced" : "NOT reproduced");
    }
    bench::CsvRow("bench_candidates", "grid", "cranium", (long long)(edges.size() + corners.size()),
                  omp_get_max_threads())
        .print(m_old);
    bench::CsvRow("bench_candidates", "kdtree", "cranium", (long long)(edges.size() + corners.size()),
                  omp_get_max_threads())
        .print(m_new);
    return all_same && report_ok ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 2;
  }
}
