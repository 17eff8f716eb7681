#include "mesh/adapt.hpp"

#include <algorithm>
#include <cmath>

#include "core/report.hpp"
#include "delaunay/quality.hpp"
#include "mesh/candidates.hpp"
#include "mesh/edge_split.hpp"
#include "mesh/sizing_sampler.hpp"
#include "mesh/variational.hpp"
#include "spatial/kdtree.hpp"

namespace vseg {

namespace {

// Steps 1 and 3 end the same way: candidates filtered against each other and the current
// vertices (control metric and L_min), at most `room` of them kept, inserted.
std::size_t insert_filtered(Triangulation& tri, const Points& candidates, const SizingSampler& h,
                            const MeshParams& p, std::size_t room, int threads) {
  if (candidates.size() == 0 || room == 0) return 0;
  std::vector<VertexId> ids;
  const KdTree existing(inserted_points(tri, ids));
  FilterParams fp;
  fp.min_control = p.min_metric_spacing;
  fp.L_min = p.L_min;
  std::vector<std::uint32_t> keep = filter_new_points(candidates, existing, h, fp, threads);
  if (keep.size() > room) keep.resize(room);
  Points batch;
  for (std::uint32_t i : keep) batch.push_back(candidates[i]);
  const std::size_t before = tri.num_inserted();
  tri.insert_points(batch);
  return tri.num_inserted() - before;
}

// Mean distance from the vertices nearest to some edge point to their nearest edge point.
double boundary_distance(const Triangulation& tri, const KdTree& edge_tree, const Points& edge_points,
                         int threads) {
  if (edge_tree.empty()) return 0;
  std::vector<VertexId> ids;
  const Points v = inserted_points(tri, ids);
  const KdTree vertices(v);
  std::vector<Neighbor> near(edge_points.size());
  vertices.nearest_batch(edge_points.x.data(), edge_points.y.data(), edge_points.z.data(), edge_points.size(),
                         near.data(), nullptr, threads);
  std::vector<std::uint8_t> boundary(v.size(), 0);
  for (const Neighbor& n : near) boundary[n.id] = 1;
  double sum = 0;
  std::size_t count = 0;
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (!boundary[i]) continue;
    sum += std::sqrt(edge_tree.nearest(v[i]).d2);
    ++count;
  }
  return count ? sum / double(count) : 0;
}

// Targets outside the image box are pulled back onto it (in index space, so oblique grids
// too): eq. 4.4 averages circumcentres, and those of the flat tets along the box faces lie
// outside it; a vertex moved out would become a hull vertex and grow the domain.
void clamp_to_box(const Grid& g, std::vector<double>& xyz) {
  for (std::size_t i = 0; i + 2 < xyz.size(); i += 3) {
    Vec3 q = g.world_to_index({xyz[i], xyz[i + 1], xyz[i + 2]});
    bool outside = false;
    for (int a = 0; a < 3; ++a) {
      const double hi = double(g.dims[std::size_t(a)] - 1);
      if (q[a] < 0) q[a] = 0, outside = true;
      if (q[a] > hi) q[a] = hi, outside = true;
    }
    if (!outside) continue;
    const Vec3 w = g.index_to_world(q);
    xyz[i] = w.x, xyz[i + 1] = w.y, xyz[i + 2] = w.z;
  }
}

}  // namespace

Json AdaptIteration::to_json() const {
  Json j = Json::object();
  j.set("split_candidates", (unsigned long long)split_candidates);
  j.set("split_inserted", (unsigned long long)split_inserted);
  j.set("moved", (unsigned long long)moved);
  j.set("refine_candidates", (unsigned long long)refine_candidates);
  j.set("refine_inserted", (unsigned long long)refine_inserted);
  j.set("vertices", (unsigned long long)vertices);
  j.set("tets", (unsigned long long)tets);
  j.set("boundary_distance_mm", boundary_distance_mm);
  j.set("min_dihedral_deg", min_dihedral_deg);
  j.set("seconds", seconds);
  return j;
}

Json AdaptResult::report() const {
  Json j = Json::object();
  j.set("initial_vertices", (unsigned long long)initial_vertices);
  j.set("vertices", (unsigned long long)tri.num_inserted());
  j.set("tets", (unsigned long long)tri.num_tets());
  j.set("stop", stop);
  Json its = Json::array();
  for (const AdaptIteration& it : iterations) its.push_back(it.to_json());
  j.set("iterations", its);
  return j;
}

InitialMesh initial_mesh(const Volume<float>& h, const CannyResult& edges, const Points& corners, double L_min,
                         int threads) {
  InitialMesh m;
  CandidatePoints cand;
  {
    StageTimer t("candidate points");
    cand = candidate_points(h, corners, edges.position, L_min);
  }
  m.from_corners = cand.from_corners;
  m.from_edges = cand.from_edges;
  m.from_box = cand.from_box;
  StageTimer t("initial delaunay");
  m.tri.set_threads(threads, true);
  m.tri.insert_points(cand.points);
  return m;
}

AdaptResult adapt_mesh(const Volume<float>& h, const CannyResult& edges, const Points& corners,
                       const MeshParams& p, int threads) {
  p.validate();
  return adapt_mesh(initial_mesh(h, edges, corners, p.L_min, threads).tri, h, edges, corners, p, threads);
}

AdaptResult adapt_mesh(Triangulation initial, const Volume<float>& h, const CannyResult& edges, const Points& corners,
                       const MeshParams& p, int threads) {
  p.validate();
  AdaptResult r;
  r.tri = std::move(initial);
  r.tri.set_threads(threads, true);
  r.initial_vertices = r.tri.num_inserted();
  const SizingSampler sampler(h, std::min(p.L_min, 1e-3));
  const ImageEdges image_edges(edges);
  const KdTree edge_tree(edges.position);
  EdgeSplitParams sp;
  sp.split.T = p.T;
  sp.split.min_tail = p.min_metric_spacing;
  sp.crossing.alpha_deg = p.alpha;
  sp.crossing.min_gap_mm = p.L_min;
  AttractionParams ap;
  ap.corner_weight = p.corner_weight;
  const std::size_t limit = p.max_vertices ? std::size_t(p.max_vertices) : ~std::size_t(0);

  r.stop = "iterations";
  Progress bar("adaptation", std::uint64_t(p.iterations));
  for (int iteration = 0; iteration < p.iterations; ++iteration) {
    const double t0 = wall_seconds();
    AdaptIteration it;
    const std::size_t n0 = r.tri.num_inserted();
    // 1. isotropic edge splitting (§5.2, eq. 4.1-4.3)
    const SplitPoints split = split_mesh_edges(r.tri.xyz.data(), r.tri.edges(), sampler, &image_edges, sp, threads);
    it.split_candidates = split.points.size();
    it.split_inserted = insert_filtered(r.tri, split.points, sampler, p, limit - std::min(limit, r.tri.num_inserted()),
                                        threads);
    // 2. variational step (eq. 4.4 and the boundary attraction); hull vertices stay
    const VariationalTargets targets = variational_targets(r.tri, sampler, edges.position, corners, ap, threads);
    std::vector<VertexId> ids;
    std::vector<double> to;
    moved_vertices(r.tri, targets, ids, to);
    clamp_to_box(h.grid(), to);
    it.moved = ids.size();
    if (!ids.empty()) r.tri.relocate(ids, to);
    // 3. boundary refinement (§5.2)
    const RefinementCandidates refine =
        boundary_refinement_points(r.tri, edges.position, edges.edges, std::numeric_limits<double>::infinity(), threads);
    it.refine_candidates = refine.points.size();
    it.refine_inserted = insert_filtered(r.tri, refine.points, sampler, p, limit - std::min(limit, r.tri.num_inserted()),
                                         threads);

    it.vertices = r.tri.num_inserted();
    it.tets = r.tri.num_tets();
    it.boundary_distance_mm = boundary_distance(r.tri, edge_tree, edges.position, threads);
    const TetMeshQuality q = tet_mesh_quality(r.tri.to_tet_mesh());
    it.min_dihedral_deg = q.min_dihedral.empty() ? 0 : *std::min_element(q.min_dihedral.begin(), q.min_dihedral.end());
    it.seconds = wall_seconds() - t0;
    r.iterations.push_back(it);
    bar.advance();
    if (r.tri.num_inserted() >= limit) {
      r.stop = "max_vertices";
      break;
    }
    if (double(r.tri.num_inserted() - n0) < p.tolerance * double(n0)) {
      r.stop = "converged";
      break;
    }
  }
  bar.finish();
  return r;
}

}  // namespace vseg
