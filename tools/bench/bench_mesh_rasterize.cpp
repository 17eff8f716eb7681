// bench_mesh_rasterize: the exact tet rasterisation (src/mesh/rasterize) on a CT-sized grid.
//
//   bench_mesh_rasterize [--points N] [--runs R] [--seed S] [--only THREADS K]
//
// Input: the Delaunay mesh (Triangulation) of the 8 box corners and N uniform random points
// (default 155000, about 1M tets) over a 256 x 256 x 108 grid with spacing 0.957 x 0.957 x
// 1.5 mm, made in world mm (so the world -> index mapping and its snapping are part of the
// run). Times rasterize with 1 and 2 threads in alternation, R rounds (default 5) after one
// warm-up each (wall and process CPU seconds: on a shared machine the CPU time is the
// steadier figure), then tet_of_voxel and majority_labels with 2 threads; checks on every run
// that the arrays are the same and, once, that every voxel centre is in exactly one tet.
// --only THREADS K runs rasterize alone K times with THREADS threads (for perf record).
#include <omp.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <random>
#include <string>
#include <vector>

#include "bench_common.hpp"
#include "core/error.hpp"
#include "delaunay/triangulation.hpp"
#include "mesh/rasterize.hpp"

using namespace vseg;

namespace {

bool same(const TetVoxels& a, const TetVoxels& b) { return a.begin == b.begin && a.voxel == b.voxel; }

// CPU seconds of the whole process (all threads): on a shared machine the wall time of a
// run includes waiting for a core, its CPU time does not.
double cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

}  // namespace

int main(int argc, char** argv) {
  try {
    std::size_t n_points = 155000;
    int runs = 5, only_threads = 0, only_runs = 0;
    unsigned long long seed = 1;
    for (int i = 1; i < argc; ++i) {
      const std::string a = argv[i];
      if (i + 1 >= argc) throw Error("bench_mesh_rasterize: " + a + " needs a value (or is unknown)");
      if (a == "--points") n_points = std::size_t(std::atoll(argv[++i]));
      else if (a == "--runs") runs = std::max(1, std::atoi(argv[++i]));
      else if (a == "--seed") seed = std::strtoull(argv[++i], nullptr, 10);
      else if (a == "--only" && i + 2 < argc) {
        only_threads = std::max(1, std::atoi(argv[++i]));
        only_runs = std::max(1, std::atoi(argv[++i]));
      } else throw Error("bench_mesh_rasterize: unknown argument " + a);
    }

    Grid g;
    g.dims = {256, 256, 108};
    g.spacing = {0.957, 0.957, 1.5};
    g.origin = {-122.0, -140.5, 30.25};
    const double hi[3] = {double(g.nx() - 1), double(g.ny() - 1), double(g.nz() - 1)};
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> u(0, 1);
    Points pts;
    for (int c = 0; c < 8; ++c) pts.push_back(g.index_to_world({c & 1 ? hi[0] : 0, c & 2 ? hi[1] : 0, c & 4 ? hi[2] : 0}));
    for (std::size_t n = 0; n < n_points; ++n)
      pts.push_back(g.index_to_world({u(rng) * hi[0], u(rng) * hi[1], u(rng) * hi[2]}));
    double t0 = bench::now_seconds();
    Triangulation tri(pts);
    const TetMesh mesh = tri.to_tet_mesh();
    const double t_delaunay = bench::now_seconds() - t0;
    std::printf("bench_mesh_rasterize: grid %lld x %lld x %lld (%zu voxels), spacing %g x %g x %g mm\n",
                (long long)g.nx(), (long long)g.ny(), (long long)g.nz(), g.num_voxels(), g.spacing.x, g.spacing.y,
                g.spacing.z);
    std::printf("  mesh: Delaunay of 8 corners + %zu uniform points (seed %llu): %zu points, %zu tets (%.2f s)\n",
                n_points, seed, mesh.num_points(), mesh.num_tets(), t_delaunay);
    std::printf("  sha %s, %s, %s\n", bench::context().sha.c_str(), bench::context().cpu.c_str(),
                bench::context().compiler.c_str());

    if (only_runs > 0) {
      omp_set_num_threads(only_threads);
      std::vector<double> cpu;
      bench::Timing t = bench::time_runs(only_runs, 1, [&] {
        const double c = cpu_seconds();
        (void)rasterize(mesh, g);
        cpu.push_back(cpu_seconds() - c);
      });
      std::printf("  rasterize only, %d threads: median %.4f s, min %.4f s, max %.4f s over %d runs; CPU median %.4f s\n",
                  only_threads, t.median, t.min, t.max, only_runs, bench::median_of(cpu));
      return 0;
    }

    omp_set_num_threads(2);
    const TetVoxels ref = rasterize(mesh, g);  // warm-up
    {
      std::vector<int> mult(g.num_voxels(), 0);
      for (std::uint32_t v : ref.voxel) ++mult[v];
      std::size_t not_once = 0;
      for (int c : mult) not_once += c != 1;
      std::size_t empty = 0;
      for (std::size_t t = 0; t < ref.num_tets(); ++t) empty += ref.count(t) == 0;
      std::printf("  check: %zu voxels not in exactly one tet; %zu flat, %zu reversed tets; %zu tets hold no centre;"
                  " %.2f centres per tet\n",
                  not_once, ref.flat_tets, ref.reversed_tets, empty, double(ref.voxel.size()) / double(ref.num_tets()));
      if (not_once) throw Error("bench_mesh_rasterize: coverage is not exactly once");
    }
    omp_set_num_threads(1);
    (void)rasterize(mesh, g);  // warm-up, 1 thread
    std::vector<double> t1, t2, c1, c2;
    bool all_same = true;
    for (int r = 0; r < runs; ++r) {
      for (int threads : {1, 2}) {
        omp_set_num_threads(threads);
        const double c = cpu_seconds(), s = bench::now_seconds();
        const TetVoxels tv = rasterize(mesh, g);
        (threads == 1 ? t1 : t2).push_back(bench::now_seconds() - s);
        (threads == 1 ? c1 : c2).push_back(cpu_seconds() - c);
        all_same = all_same && same(tv, ref);
      }
      std::printf("  round %d: 1 thread %.4f s (CPU %.4f s), 2 threads %.4f s (CPU %.4f s)\n", r + 1, t1.back(),
                  c1.back(), t2.back(), c2.back());
    }
    if (!all_same) throw Error("bench_mesh_rasterize: runs differ");
    omp_set_num_threads(2);
    bench::Timing t_inv = bench::time_runs(runs, 1, [&] { (void)tet_of_voxel(ref, g); });
    Volume<std::int32_t> labels(g, uninitialized);
    for (std::size_t n = 0; n < labels.data.size(); ++n) labels.data[n] = std::int32_t((n / 9973) % 5);
    bench::Timing t_maj = bench::time_runs(runs, 1, [&] { (void)majority_labels(ref, labels, mesh); });

    auto sorted = [](std::vector<double> v) {
      std::sort(v.begin(), v.end());
      return v;
    };
    const std::vector<double> s1 = sorted(t1), s2 = sorted(t2);
    std::printf("\n  %-34s %10s %10s %10s\n", "phase", "median s", "min s", "max s");
    std::printf("  %-34s %10.4f %10.4f %10.4f\n", "rasterize, 1 thread", bench::median_of(t1), s1.front(), s1.back());
    std::printf("  %-34s %10.4f %10.4f %10.4f\n", "rasterize, 2 threads", bench::median_of(t2), s2.front(), s2.back());
    std::printf("  %-34s %10.4f\n", "rasterize CPU s, 1 thread", bench::median_of(c1));
    std::printf("  %-34s %10.4f\n", "rasterize CPU s, 2 threads (sum)", bench::median_of(c2));
    std::printf("  %-34s %10.4f %10.4f %10.4f\n", "tet_of_voxel, 2 threads", t_inv.median, t_inv.min, t_inv.max);
    std::printf("  %-34s %10.4f %10.4f %10.4f\n", "majority_labels, 2 threads", t_maj.median, t_maj.min, t_maj.max);
    std::printf("  all runs identical: %s; peak RSS %.0f MiB\n\n", all_same ? "yes" : "NO", bench::peak_rss_mib());
    bench::print_csv_header();
    const std::string input = "delaunay_" + std::to_string(mesh.num_tets()) + "tets_256x256x108";
    bench::CsvRow("bench_mesh_rasterize", "rasterize", input, (long long)mesh.num_tets(), 1, seed).print(bench::median_of(t1));
    bench::CsvRow("bench_mesh_rasterize", "rasterize", input, (long long)mesh.num_tets(), 2, seed).print(bench::median_of(t2));
    bench::CsvRow("bench_mesh_rasterize", "tet_of_voxel", input, (long long)mesh.num_tets(), 2, seed).print(t_inv.median);
    bench::CsvRow("bench_mesh_rasterize", "majority_labels", input, (long long)mesh.num_tets(), 2, seed).print(t_maj.median);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_mesh_rasterize: %s\n", e.what());
    return 2;
  }
}
