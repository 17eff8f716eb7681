// Benchmark of src/mesh/tet_adjacency and src/mesh/region_surface on a Delaunay mesh of
// random points in the unit box (plus its corners), ~1.1M tets by default:
//   adjacency          tet_adjacency
//   surfaces_shells    region_surfaces, labels from three concentric shells (few, smooth surfaces)
//   surfaces_random    region_surfaces, 4 random labels per tet (the worst case: most faces
//                      are surface faces, pinches everywhere)
// each with 1 and 2 threads, median of --runs runs after one warm-up.
//
//   build/bin/bench_mesh_surface [--quick] [--points N] [--runs N]
#include <omp.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <string>

#include "bench_common.hpp"
#include "delaunay/triangulation.hpp"
#include "mesh/region_surface.hpp"
#include "mesh/tet_adjacency.hpp"

using namespace vseg;
using namespace vseg::bench;

int main(int argc, char** argv) {
  const bool quick = has_arg(argc, argv, "--quick");
  int runs = quick ? 3 : 5;
  std::size_t n = quick ? 20000 : 170000;
  for (int i = 1; i + 1 < argc; ++i) {
    if (std::string(argv[i]) == "--runs") runs = std::atoi(argv[i + 1]);
    if (std::string(argv[i]) == "--points") n = std::size_t(std::atoll(argv[i + 1]));
  }
  print_csv_header();

  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Points p;
  for (int c = 0; c < 8; ++c) p.push_back({double(c & 1), double((c >> 1) & 1), double((c >> 2) & 1)});
  for (std::size_t i = 0; i < n; ++i) p.push_back({u(rng), u(rng), u(rng)});
  omp_set_num_threads(2);
  double t0 = now_seconds();
  Triangulation tri;
  tri.set_threads(2);
  tri.insert_points(p);
  const TetMesh mesh = tri.to_tet_mesh();
  const std::size_t nt = mesh.num_tets();
  std::printf("mesh: %zu points, %zu tets (Delaunay, 2 threads, %.2f s, not timed below)\n", mesh.num_points(), nt,
              now_seconds() - t0);
  const std::string input = "delaunay_random_" + std::to_string(n);

  std::vector<std::int32_t> shells(nt), random(nt);
  for (std::size_t t = 0; t < nt; ++t) {
    double c[3] = {0, 0, 0};
    for (int k = 0; k < 4; ++k) {
      const Vec3 q = mesh.points[mesh.tet[4 * t + std::size_t(k)]];
      c[0] += q.x / 4, c[1] += q.y / 4, c[2] += q.z / 4;
    }
    const double r = std::sqrt((c[0] - 0.5) * (c[0] - 0.5) + (c[1] - 0.5) * (c[1] - 0.5) + (c[2] - 0.5) * (c[2] - 0.5));
    shells[t] = r < 0.2 ? 0 : r < 0.35 ? 1 : r < 0.45 ? 2 : 3;
    random[t] = std::int32_t(rng() % 4);
  }

  for (int threads : {1, 2}) {
    omp_set_num_threads(threads);
    TetAdjacency adj;
    Timing ta = time_runs(runs, 1, [&] { adj = tet_adjacency(mesh); });
    std::printf("tet_adjacency, %d thread(s): median %.3f s (min %.3f, max %.3f), %zu hull faces, %.1f ns/tet\n",
                threads, ta.median, ta.min, ta.max, adj.hull_faces, 1e9 * ta.median / double(nt));
    CsvRow("bench_mesh_surface", "adjacency", input, (long long)nt, threads, 1).print(ta.median);
    for (int which = 0; which < 2; ++which) {
      const std::vector<std::int32_t>& labels = which ? random : shells;
      RegionSurfaceStats st;
      Timing ts = time_runs(runs, 1, [&] { (void)region_surfaces(mesh, adj, labels, {}, &st); });
      std::printf(
          "region_surfaces (%s), %d thread(s): median %.3f s (min %.3f, max %.3f); %zu surfaces, %zu faces "
          "(%zu on the box), %zu pinched edges, %zu split vertices (+%zu copies), %zu swaps; last run: faces %.3f s, "
          "gluing %.3f s, vertices %.3f s\n",
          which ? "4 random labels" : "4 shells", threads, ts.median, ts.min, ts.max, st.surfaces, st.faces,
          st.hull_faces, st.nonmanifold_edges, st.nonmanifold_vertices, st.vertex_copies, st.edge_swaps,
          st.seconds_faces, st.seconds_gluing, st.seconds_vertices);
      CsvRow("bench_mesh_surface", which ? "surfaces_random" : "surfaces_shells", input, (long long)nt, threads, 1)
          .print(ts.median);
    }
  }
  return 0;
}
