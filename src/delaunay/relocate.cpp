// Moving vertices: rebuild, or local repair by vertex removal + re-insertion.
//
// Vertex removal (remove_vertex). The ball B(v) of a vertex v (its incident tets, ghost tets
// included) is a topological ball whose boundary is the link of v. After deleting v, the
// Delaunay triangulation of the remaining points differs from the old one only inside
// B(v), and there it equals the Delaunay triangulation of the link vertices L restricted to
// B(v) (Devillers 2002, "On deletion in Delaunay triangulations"): every link triangle has
// an empty circumsphere with respect to V \ {v}, so it is a face of DT(L) too, and the tets
// of DT(L) on the v side of the link triangles fill the hole exactly. With the same
// symbolic perturbation (input ids) in DT(L) this holds for degenerate inputs as well.
//
// So: build DT(L) as a small Triangulation (the same code), find each link triangle in it,
// keep the tets on the v side (flood fill that never crosses a link triangle), and splice
// them into the hole. Ghost tets work unchanged: a hull vertex has GHOST in its link and the
// ghost tets of DT(L) on the v side become the new hull.
#include <algorithm>
#include <array>
#include <cmath>

#include "core/error.hpp"
#include "core/report.hpp"
#include "delaunay/triangulation.hpp"
#include "delaunay/predicates.hpp"

namespace vseg {

namespace {

using FaceKey = std::array<VertexId, 3>;

FaceKey sorted_key(VertexId a, VertexId b, VertexId c) {
  FaceKey k{a, b, c};
  std::sort(k.begin(), k.end());
  return k;
}

// Parity of the permutation taking list a to list b (both the same 4 distinct values).
int parity(const VertexId a[4], const VertexId b[4]) {
  int pos[4];
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j)
      if (a[i] == b[j]) pos[i] = j;
  int inv = 0;
  for (int i = 0; i < 4; ++i)
    for (int j = i + 1; j < 4; ++j) inv += pos[i] > pos[j];
  return inv & 1;
}

constexpr VertexId kMark = DEAD - 1;  // stands for "the corner opposite the face"

}  // namespace

void Triangulation::remove_vertex(VertexId v) {
  if (!is_inserted(v)) return;
  std::vector<TetId> ball;
  incident_tets(v, ball);
  // Hole boundary: the face opposite v in each ball tet, with the tet outside it.
  struct Hole {
    VertexId corners[4];  // the ball tet with v replaced by kMark
    FaceRef outside;
  };
  std::vector<Hole> hole(ball.size());
  std::vector<VertexId> link;
  for (std::size_t i = 0; i < ball.size(); ++i) {
    const TetId t = ball[i];
    for (std::uint32_t k = 0; k < 4; ++k) {
      const VertexId u = tet_v[4 * std::size_t(t) + k];
      hole[i].corners[k] = u == v ? kMark : u;
      if (u == v) hole[i].outside = tet_adj[4 * std::size_t(t) + k];
      else if (u != GHOST) link.push_back(u);
    }
  }
  std::sort(link.begin(), link.end());
  link.erase(std::unique(link.begin(), link.end()), link.end());

  // DT(L) with the parent's perturbation order.
  std::vector<double> lxyz(3 * link.size());
  std::vector<std::uint32_t> lids(link.size());
  for (std::size_t i = 0; i < link.size(); ++i) {
    for (int c = 0; c < 3; ++c) lxyz[3 * i + c] = xyz[3 * std::size_t(link[i]) + c];
    lids[i] = input_id[link[i]];
  }
  Triangulation sub;
  sub.insert_batch(PointView::packed(lxyz.data()), link.size(), lids.data());  // throws if L is flat
  // sub vertex -> parent vertex, via the input ids (the sub reorders its vertices).
  std::vector<VertexId> parent(sub.num_vertices());
  for (std::size_t k = 0; k < parent.size(); ++k) parent[k] = vertex_of_input[sub.input_id[k]];
  auto map = [&](VertexId u) { return u == GHOST ? GHOST : parent[u]; };

  // Every face of DT(L), keyed by its parent vertex triple.
  std::vector<std::pair<FaceKey, FaceRef>> faces;
  for (TetId s = 0; s < sub.num_slots(); ++s) {
    if (!sub.is_live(s)) continue;
    const VertexId* sv = &sub.tet_v[4 * std::size_t(s)];
    for (std::uint32_t g = 0; g < 4; ++g) {
      VertexId c[3];
      for (std::uint32_t k = 0, m = 0; k < 4; ++k)
        if (k != g) c[m++] = map(sv[k]);
      faces.emplace_back(sorted_key(c[0], c[1], c[2]), 4 * s + g);
    }
  }
  std::sort(faces.begin(), faces.end());

  // For each link triangle, the DT(L) tet on the v side: the one whose corner list, with
  // its opposite corner replaced by kMark, is an even permutation of the ball tet's list.
  std::vector<std::int32_t> hole_of(4 * sub.num_slots(), -1);  // sub FaceRef -> hole index
  std::vector<TetId> inside;
  std::vector<char> in_set(sub.num_slots(), 0);
  for (std::size_t h = 0; h < hole.size(); ++h) {
    VertexId c[3];
    for (int k = 0, m = 0; k < 4; ++k)
      if (hole[h].corners[k] != kMark) c[m++] = hole[h].corners[k];
    const FaceKey key = sorted_key(c[0], c[1], c[2]);
    auto it = std::lower_bound(faces.begin(), faces.end(), std::make_pair(key, FaceRef(0)));
    FaceRef chosen = ~FaceRef(0);
    for (; it != faces.end() && it->first == key; ++it) {
      const TetId s = it->second >> 2;
      VertexId sc[4];
      for (std::uint32_t k = 0; k < 4; ++k)
        sc[k] = k == (it->second & 3) ? kMark : map(sub.tet_v[4 * std::size_t(s) + k]);
      if (parity(hole[h].corners, sc) == 0) chosen = it->second;
    }
    if (chosen == ~FaceRef(0)) throw Error("delaunay: vertex removal: a link triangle is missing from DT(link)");
    hole_of[chosen] = std::int32_t(h);
    if (!in_set[chosen >> 2]) {
      in_set[chosen >> 2] = 1;
      inside.push_back(chosen >> 2);
    }
  }
  for (std::size_t i = 0; i < inside.size(); ++i) {  // flood fill, never across the link
    const TetId s = inside[i];
    for (std::uint32_t g = 0; g < 4; ++g) {
      if (hole_of[4 * s + g] >= 0) continue;
      const TetId n = sub.tet_adj[4 * std::size_t(s) + g] >> 2;
      if (!in_set[n]) {
        in_set[n] = 1;
        inside.push_back(n);
      }
    }
  }

  // Splice: reuse the ball's slots, then the free list; free the surplus.
  std::vector<TetId> slot(sub.num_slots(), NO_TET);
  for (std::size_t i = 0; i < inside.size(); ++i) slot[inside[i]] = i < ball.size() ? ball[i] : new_tet();
  for (std::size_t i = inside.size(); i < ball.size(); ++i) {
    tet_v[4 * std::size_t(ball[i])] = DEAD;
    free_tets.push_back(ball[i]);
  }
  vertex_tet[v] = NO_TET;
  for (TetId s : inside) {
    const TetId t = slot[s];
    for (std::uint32_t k = 0; k < 4; ++k) {
      const VertexId u = map(sub.tet_v[4 * std::size_t(s) + k]);
      tet_v[4 * std::size_t(t) + k] = u;
      if (u != GHOST) vertex_tet[u] = t;
    }
  }
  for (TetId s : inside) {
    const TetId t = slot[s];
    for (std::uint32_t g = 0; g < 4; ++g) {
      const std::int32_t h = hole_of[4 * s + g];
      if (h >= 0) {
        const FaceRef out = hole[std::size_t(h)].outside;
        tet_adj[4 * std::size_t(t) + g] = out;
        tet_adj[out] = 4 * t + g;
      } else {
        const FaceRef n = sub.tet_adj[4 * std::size_t(s) + g];
        tet_adj[4 * std::size_t(t) + g] = 4 * slot[n >> 2] + (n & 3);
      }
    }
  }
  seq_.last_tet = inside.empty() ? NO_TET : slot[inside[0]];
}

RelocateResult Triangulation::relocate(const std::vector<VertexId>& ids, const std::vector<double>& new_xyz,
                                       RelocateMethod method, double local_fraction) {
  if (new_xyz.size() != 3 * ids.size())
    throw Error("delaunay: relocate: " + std::to_string(ids.size()) + " ids but " + std::to_string(new_xyz.size()) +
                " coordinates (expected 3 per id)");
  std::vector<char> moved(num_vertices(), 0);
  for (std::size_t i = 0; i < ids.size(); ++i) {
    if (ids[i] >= num_vertices()) throw Error("delaunay: relocate: vertex id " + std::to_string(ids[i]) + " out of range");
    if (moved[ids[i]]) throw Error("delaunay: relocate: vertex id " + std::to_string(ids[i]) + " given twice");
    moved[ids[i]] = 1;
    for (int c = 0; c < 3; ++c)
      if (!coordinate_in_exact_range(new_xyz[3 * i + c]))
        throw Error("delaunay: relocate: new position of vertex " + std::to_string(ids[i]) +
                    " is outside the exact range (0 or 2^-100 <= |c| <= 2^100)");
  }
  RelocateResult result;
  if (method == RelocateMethod::Auto)
    method = double(ids.size()) < local_fraction * double(num_inserted()) ? RelocateMethod::Local
                                                                           : RelocateMethod::Rebuild;
  auto set_positions = [&] {
    for (std::size_t i = 0; i < ids.size(); ++i)
      for (int c = 0; c < 3; ++c) xyz[3 * std::size_t(ids[i]) + c] = new_xyz[3 * i + c];
  };
  bool local_done = false;
  if (method == RelocateMethod::Local && num_slots() > 0) {
    try {
      for (VertexId v : ids) remove_vertex(v);
      set_positions();
      std::vector<VertexId> order(ids.begin(), ids.end());
      SpatialSortOptions sort_options;
      sort_options.threads = resolved_threads();
      BrioRounds rounds;
      brio_sort(PointView::packed(xyz.data()), order, sort_options, &rounds, input_id.data());
      std::vector<Duplicate> dups;
      insert_ids(order, rounds, dups);
      for (Duplicate& d : dups) {
        d.input = input_id[d.vertex];
        vertex_of_input[d.input] = d.existing;
      }
      for (VertexId v : ids)
        if (is_inserted(v)) vertex_of_input[input_id[v]] = v;
      std::erase_if(duplicates_, [&](const Duplicate& d) { return moved[d.vertex] != 0; });
      duplicates_.insert(duplicates_.end(), dups.begin(), dups.end());
      result.duplicates = std::move(dups);
      result.used = RelocateMethod::Local;
      local_done = true;
    } catch (const Error&) {
      // DT(link) was flat (a hull vertex over a planar patch): rebuild instead.
    }
  }
  if (!local_done) {
    set_positions();
    clear_tets();
    std::vector<VertexId> order(num_vertices());
    for (std::size_t v = 0; v < order.size(); ++v) order[v] = VertexId(v);
    const double t0 = wall_seconds();
    SpatialSortOptions sort_options;
    sort_options.threads = resolved_threads();
    BrioRounds rounds;
    brio_sort(PointView::packed(xyz.data()), order, sort_options, &rounds, input_id.data());
    times.sort += wall_seconds() - t0;
    std::vector<Duplicate> dups;
    duplicates_.clear();
    insert_ids(order, rounds, dups);
    for (VertexId v = 0; v < num_vertices(); ++v)
      if (is_inserted(v)) vertex_of_input[input_id[v]] = v;
    for (Duplicate& d : dups) {
      d.input = input_id[d.vertex];
      vertex_of_input[d.input] = d.existing;
      if (moved[d.vertex]) result.duplicates.push_back(d);
    }
    duplicates_ = std::move(dups);
    result.used = RelocateMethod::Rebuild;
  }
  return result;
}

}  // namespace vseg
