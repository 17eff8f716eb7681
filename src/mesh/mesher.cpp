#include "mesh/mesher.hpp"

#include <algorithm>
#include <cmath>

#include "core/report.hpp"

namespace vseg {

namespace {

MesherResult one_round(const Triangulation* initial, const Grid& grid, const Volume<float>& h, const CannyResult& edges,
                       const Points& corners, const MeshParams& params, int threads) {
  MesherResult r;
  {
    StageTimer t("adaptation");
    r.adapt = initial ? adapt_mesh(*initial, h, edges, corners, params, threads)
                      : adapt_mesh(h, edges, corners, params, threads);
  }
  r.mesh = r.adapt.tri.to_tet_mesh();
  StageTimer t("sliver removal");
  r.slivers = remove_slivers(r.mesh, grid, edges);
  return r;
}

double miss(std::size_t count, std::size_t target) {
  return std::fabs(double(count) - double(target)) / double(target);
}

}  // namespace

MesherResult run_mesher(const Triangulation* initial, const Grid& grid, const Volume<float>& h,
                        const CannyResult& edges, const Points& corners, const MeshParams& params, int threads) {
  MesherResult first = one_round(initial, grid, h, edges, corners, params, threads);
  const std::size_t target = params.max_vertices > 0 ? std::size_t(params.max_vertices) : 0;
  if (target == 0 || first.mesh.num_points() == 0 || miss(first.mesh.num_points(), target) <= 0.1) return first;
  MeshParams again = params;
  again.max_vertices =
      std::uint64_t(std::max(1.0, std::round(double(target) * double(target) / double(first.mesh.num_points()))));
  MesherResult second = one_round(nullptr, grid, h, edges, corners, again, threads);
  second.rounds = 2;
  if (miss(second.mesh.num_points(), target) < miss(first.mesh.num_points(), target)) return second;
  first.rounds = 2;
  return first;
}

}  // namespace vseg
