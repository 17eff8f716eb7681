// vseg delaunay IN.xyz [-o OUT] [--threads N] [--check] [--brute]: 3-D Delaunay triangulation
// of a point list.
//
// IN.xyz: one point per line, three numbers separated by white space. Prints the counts
// (points, duplicates, tets, hull triangles) and the phase times (sort, locate, cavity,
// fill). -o OUT writes the finite tets: OUT.node + OUT.ele when OUT ends in .node or .ele,
// else .mesh / .vtu / .vtk / .msh by extension. The written points are the input points in
// input order (point i of the file is vertex i of the mesh, whatever order the triangulation
// inserted them in); a duplicate input point stays in the list, referenced by no tet (as
// TetGen does). Without -o nothing is written. --check runs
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

// The finite tets over the caller's numbering: every input point, in input order, and each
// tet corner v renumbered to input_id[v]. Duplicates are never inserted, so no tet uses them.
TetMesh tets_in_input_order(const Triangulation& tri, const Points& input) {
  TetMesh mesh;
  mesh.points = input;
  mesh.tet.reserve(4 * tri.num_tets());
  for (TetId t = 0; t < tri.num_slots(); ++t)
    if (tri.is_live(t) && !tri.is_ghost(t))
      for (int k = 0; k < 4; ++k) mesh.tet.push_back(tri.input_id[tri.tet_v[4 * std::size_t(t) + std::size_t(k)]]);
  return mesh;
}

int run_delaunay(cli::Args& a) {
  const std::string in = a.positional("IN.xyz");
  const auto out = a.take("--output");
  const bool check = a.take_flag("--check");
  const bool brute = a.take_flag("--brute");
  const int threads = int(a.take_int("--threads", 0));
  a.finish();
  if (out && !is_tet_mesh_path(*out)) fail(*out, "not a tet mesh extension (.node .ele .mesh .vtu .vtk .msh)");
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
    const TetMesh mesh = tets_in_input_order(tri, points);
    write_tet_mesh(*out, mesh);
    std::printf("wrote       %s\n", out->c_str());
  }
  return status;
}

cli::Registrar reg_delaunay{{
    .name = "delaunay",
    .stage = cli::Stage::delaunay,
    .rank = 1,
    .usage = "IN.xyz",
    .summary = "3-D Delaunay triangulation of a point list, with optional validation (§5.2)",
    .options =
        {
            cli::described("-o, --output", "FILE", "not written",
                           "the tets (.node+.ele .mesh .vtu .vtk .msh), vertices in input order"),
            cli::described("--threads", "N", "all threads", "insertion threads; the output is the same for every N"),
            cli::flag("--check", "validate adjacency, orientation, local Delaunay, Euler; exit 1 on failure"),
            cli::flag("--brute", "also the O(#T #V) empty-sphere check (small inputs only)"),
        },
    .run = run_delaunay,
    .details = {"IN.xyz: one point per line, three numbers separated by white space."},
}};

}  // namespace
}  // namespace vseg
