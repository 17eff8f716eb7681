// vseg delaunay IN.xyz [-o OUT] [--threads N] [--check] [--brute]: 3-D Delaunay triangulation
// of a point list.
//
// IN.xyz: one point per line, three numbers separated by white space. Prints the counts
// (points, duplicates, tets, hull triangles) and the phase times (sort, locate, cavity,
// fill). -o OUT writes the finite tets: OUT.node + OUT.ele when OUT ends in .node or .ele,
// else .mesh / .vtu / .vtk / .msh by extension. Without -o nothing is written. --check runs
// the validators (adjacency, orientation, local Delaunay, Euler characteristic); --brute
// adds the O(#T #V) empty-sphere check (small inputs only). A failed check exits with 1.
// --threads N (default: all OpenMP threads) inserts the large rounds in parallel; the
// output is canonicalised, so it is the same file for every N.
#include <cstdio>
#include <algorithm>
#include <string>

#include "cli.hpp"
#include "core/error.hpp"
#include "core/report.hpp"
#include "delaunay/predicates.hpp"
#include "delaunay/triangulation.hpp"
#include "delaunay/validate.hpp"
#include "io/mesh_io.hpp"

namespace vseg {
namespace {

int run_delaunay(cli::Args& a) {
  const std::string in = a.positional("IN.xyz");
  const auto out = a.take("-o");
  const bool check = a.take_flag("--check");
  const bool brute = a.take_flag("--brute");
  const int threads = int(a.take_int("--threads", 0));
  a.finish();
  if (out && !is_tet_mesh_path(*out))
    throw Error(*out + ": not a tet mesh extension (.node .ele .mesh .vtu .vtk .msh)");
  const Points points = read_points_xyz(in);
  const double t0 = wall_seconds();
  Triangulation tri;
  tri.set_threads(threads, true);
  try {
    tri.insert_points(points);
  } catch (const Error& e) {
    fail(in, e.what());
  }
  const double seconds = wall_seconds() - t0;
  std::printf("points      %zu (%zu duplicates)\n", points.size(), tri.duplicates().size());
  std::printf("tets        %zu\nhull faces  %zu\n", tri.num_tets(), tri.num_ghost_tets());
  std::printf("time        %.3f s (%.0f points/s, %d threads): sort %.3f  locate %.3f  cavity %.3f  fill %.3f  "
              "canonical %.3f\n",
              seconds, double(points.size()) / std::max(seconds, 1e-9), tri.resolved_threads(), tri.times.sort,
              tri.times.locate, tri.times.cavity, tri.times.fill, tri.times.canonical);
  if (tri.resolved_threads() > 1)
    std::printf("parallel    %llu points deferred to the sequential pass\n", (unsigned long long)tri.times.deferred);
  if (predicate_counters_enabled()) {
    const PredicateCounters c = predicate_counters();
    std::printf("predicates  orient3d %llu (%llu exact)  insphere %llu (%llu exact, %llu zero)\n",
                (unsigned long long)c.orient3d_calls, (unsigned long long)c.orient3d_exact,
                (unsigned long long)c.insphere_calls, (unsigned long long)c.insphere_exact,
                (unsigned long long)c.insphere_zero);
  }
  int status = 0;
  if (check || brute) {
    ValidationReport r = validate(tri);
    std::printf("check       %s\n", r.summary().c_str());
    if (!r.ok()) status = 1;
    if (brute) {
      ValidationReport b = check_empty_spheres(tri);
      std::printf("empty-sphere %s\n", b.summary().c_str());
      if (!b.ok()) status = 1;
    }
  }
  if (out) {
    const TetMesh mesh = tri.to_tet_mesh();
    write_tet_mesh(*out, mesh);
    std::printf("wrote       %s\n", out->c_str());
  }
  return status;
}

cli::Registrar reg_delaunay{{"delaunay", "IN.xyz [-o OUT.node|.ele|.mesh|.vtu] [--threads N] [--check] [--brute]",
                             "3-D Delaunay triangulation of a point list, with optional validation",
                             run_delaunay}};

}  // namespace
}  // namespace vseg
