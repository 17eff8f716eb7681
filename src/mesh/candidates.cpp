// Candidate points: the greedy thinning rule (candidates.hpp) on a KdTree with kept marks,
// and the pipeline's original hash-grid filter as its twin.
//
// Why a static tree over every candidate rather than an index of the kept points: the kept
// set grows one point at a time, while the KdTree is built once; marking the kept points in
// a tree over all candidates gives an index of exactly the kept points (unmarked subtrees are
// skipped) at the cost of one build over C + E points and one root-to-leaf walk per kept
// point. Every query point is a tree point, so it lies inside the root cell and the search
// starts with zero gaps. The pruning bound is the kd-tree's (kdtree.cpp): it never exceeds
// the computed distance of any point of the cell, so "bound >= r^2" safely skips a cell for
// the strict test d2 < r^2, and the answer "is some kept point strictly within r" is exact
// whatever the visiting order. Which kept point is found does not matter: the rule only asks
// whether one exists, so the witness cache (the point that rejected or was the previous
// candidate) changes the time, never the result.
#include "mesh/candidates.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <unordered_map>
#include <vector>

#include "spatial/kdtree.hpp"

namespace vseg {
namespace {

// The field the rule reads: the volume h, or its growth scaling h_s = max(s h, L_min)
// voxel by voxel (adapt.hpp's scaled_sizing, the same float arithmetic) without building it.
struct SizingView {
  const Volume<float>& h;
  double s = 1;
  float floor = 0;
  bool scaled = false;
  SizingView(const Volume<float>& v) : h(v) {}  // NOLINT: a plain volume reads as itself
  SizingView(const Volume<float>& v, double scale, double L_min) : h(v), s(scale), floor(float(L_min)), scaled(true) {}
  double at(std::int64_t i, std::int64_t j, std::int64_t k) const {
    const float v = h(i, j, k);
    if (!scaled) return double(v);
    const float x = float(double(v) * s);
    return double(x < floor ? floor : x);  // NaN stays NaN
  }
};

// h at the voxel nearest p (llround: halves away from zero), clamped to the grid.
double sizing_at(const SizingView& hv, Vec3 p) {
  const Volume<float>& h = hv.h;
  Vec3 q = h.world_to_index(p);
  std::int64_t i = std::clamp<std::int64_t>(std::llround(q.x), 0, h.nx() - 1);
  std::int64_t j = std::clamp<std::int64_t>(std::llround(q.y), 0, h.ny() - 1);
  std::int64_t k = std::clamp<std::int64_t>(std::llround(q.z), 0, h.nz() - 1);
  return hv.at(i, j, k);
}

// r(p) of an edge point; std::max returns L_min for a NaN h.
double edge_radius(const SizingView& h, Vec3 p, double L_min) {
  return std::max(L_min, sizing_at(h, p));
}

using Node = KdTree::Node;
constexpr std::uint32_t LEAF = KdTree::LEAF;
// Leaves keep their kept slots as a 32-bit mask.
constexpr std::uint32_t LEAF_SIZE = 16;
static_assert(LEAF_SIZE <= 32);

// The kept points as marks on a KdTree over all candidates. mark_[u] != 0 iff the subtree
// of node u holds a kept point; for a leaf, bit b of mark_[u] is slot first + b.
class KeptIndex {
 public:
  explicit KeptIndex(const KdTree& t)
      : nodes_(t.nodes().data()), xyz_(t.leaf_xyz().data()), mark_(t.num_nodes(), 0),
        size_(std::uint32_t(t.size())) {}

  const double* slot_xyz(std::uint32_t s) const { return xyz_ + 3 * std::size_t(s); }

  // Marks slot s kept: one walk from the root, choosing the child by slot range.
  void keep(std::uint32_t s) {
    std::uint32_t u = 0, first = 0, count = size_;
    while (!(nodes_[u].b & LEAF)) {
      mark_[u] = 1;
      std::uint32_t left = count / 2;
      if (s < first + left) {
        u = u + 1;
        count = left;
      } else {
        u = nodes_[u].a;
        first += left;
        count -= left;
      }
    }
    mark_[u] |= std::uint32_t(1) << (s - nodes_[u].a);
  }

  // A kept slot with sq_dist(slot, q) < r2, or NO_POINT when there is none.
  // q must lie inside the tree's bounding box (every query here is a tree point).
  std::uint32_t find(const double q[3], double r2) const {
    if (!mark_[0]) return NO_POINT;
    Search s{nodes_, xyz_, mark_.data(), q[0], q[1], q[2], r2, {0, 0, 0}};
    return s.visit(0);
  }

 private:
  struct Search {
    const Node* nodes;
    const double* xyz;
    const std::uint32_t* mark;
    double q0, q1, q2, r2;
    double off2[3];  // squared per-axis gap between q and the current cell

    std::uint32_t visit(std::uint32_t u) {
      const Node& n = nodes[u];
      if (n.b & LEAF) {
        for (std::uint32_t m = mark[u]; m; m &= m - 1) {
          std::uint32_t s = n.a + std::uint32_t(std::countr_zero(m));
          const double* p = xyz + 3 * std::size_t(s);
          if (sq_dist(p[0], p[1], p[2], q0, q1, q2) < r2) return s;
        }
        return NO_POINT;
      }
      const KdTree::Descent dsc = KdTree::descend(n, u, q0, q1, q2);
      const int ax = dsc.axis;
      const std::uint32_t near_c = dsc.near, far_c = dsc.far;
      const double cut = dsc.gap;
      if (mark[near_c]) {
        std::uint32_t f = visit(near_c);
        if (f != NO_POINT) return f;
      }
      if (!mark[far_c]) return NO_POINT;
      double save = off2[ax];
      off2[ax] = cut * cut;
      double bound = (off2[0] + off2[1]) + off2[2];
      std::uint32_t f = bound < r2 ? visit(far_c) : NO_POINT;
      off2[ax] = save;
      return f;
    }
  };

  const Node* nodes_;
  const double* xyz_;
  std::vector<std::uint32_t> mark_;
  std::uint32_t size_;
};

}  // namespace

CandidatePoints candidate_points(const Volume<float>& h, const Points& corners,
                                 const Points& edge_points, double L_min) {
  return CandidateIndex(corners, edge_points).thin(h, L_min);
}

CandidateIndex::CandidateIndex(const Points& corners, const Points& edge_points) : nc_(corners.size()) {
  const std::size_t n = nc_ + edge_points.size();
  if (n == 0) return;
  x_.resize(n), y_.resize(n), z_.resize(n);
  std::copy(corners.x.begin(), corners.x.end(), x_.begin());
  std::copy(corners.y.begin(), corners.y.end(), y_.begin());
  std::copy(corners.z.begin(), corners.z.end(), z_.begin());
  std::copy(edge_points.x.begin(), edge_points.x.end(), x_.begin() + std::ptrdiff_t(nc_));
  std::copy(edge_points.y.begin(), edge_points.y.end(), y_.begin() + std::ptrdiff_t(nc_));
  std::copy(edge_points.z.begin(), edge_points.z.end(), z_.begin() + std::ptrdiff_t(nc_));
  tree_ = KdTree(x_.data(), y_.data(), z_.data(), n, KdTreeOptions{LEAF_SIZE});
}

namespace {
void append_box_points_impl(const SizingView& hv, double L_min, CandidatePoints& c);
}  // namespace

CandidatePoints CandidateIndex::thin(const Volume<float>& h, double L_min) const {
  return thin_impl(h, 1, false, L_min);
}

CandidatePoints CandidateIndex::thin(const Volume<float>& hv, double s, double L_min) const {
  return thin_impl(hv, s, true, L_min);
}

CandidatePoints CandidateIndex::thin_impl(const Volume<float>& field, double s, bool scaled, double L_min) const {
  const SizingView h = scaled ? SizingView(field, s, L_min) : SizingView(field);
  CandidatePoints c;
  const std::size_t nc = nc_, n = x_.size();
  if (n > 0) {
    const std::vector<double>&x = x_, &y = y_, &z = z_;
    // The squared radii first, in parallel (a map, so the same for any thread count): the
    // sizing loads are independent there, while in the greedy loop each one stalls it.
    std::vector<double> radius2(n);
    const double r2_corner = L_min * L_min;
#pragma omp parallel for schedule(static)
    for (std::size_t i = 0; i < n; ++i) {
      double r = i < nc ? L_min : edge_radius(h, {x[i], y[i], z[i]}, L_min);
      radius2[i] = i < nc ? r2_corner : r * r;
    }
    KeptIndex kept(tree_);
    const std::vector<std::uint32_t>& slot = tree_.id_slots();
    std::uint32_t witness = NO_POINT;  // the kept slot that rejected (or was) the last candidate
    for (std::size_t i = 0; i < n; ++i) {
      double q[3] = {x[i], y[i], z[i]};
      const double r2 = radius2[i];
      if (witness != NO_POINT) {
        const double* w = kept.slot_xyz(witness);
        if (sq_dist(w[0], w[1], w[2], q[0], q[1], q[2]) < r2) continue;
      }
      std::uint32_t f = kept.find(q, r2);
      if (f != NO_POINT) {
        witness = f;
        continue;
      }
      witness = slot[i];
      kept.keep(witness);
      c.points.push_back({q[0], q[1], q[2]});
      ++(i < nc ? c.from_corners : c.from_edges);
    }
  }
  append_box_points_impl(h, L_min, c);
  return c;
}

CandidatePoints candidate_points_grid(const Volume<float>& h, const Points& corners,
                                      const Points& edge_points, double L_min) {
  CandidatePoints c;
  Points& out = c.points;
  const double cell = std::max(L_min, 1e-3);
  std::unordered_map<std::uint64_t, std::vector<std::uint32_t>> grid;
  auto key = [&](std::int64_t i, std::int64_t j, std::int64_t k) {
    return (std::uint64_t(i + (1 << 20)) << 42) | (std::uint64_t(j + (1 << 20)) << 21) |
           std::uint64_t(k + (1 << 20));
  };
  auto try_add = [&](Vec3 p, double r) {
    std::int64_t cp[3];
    for (int a = 0; a < 3; ++a) cp[a] = std::int64_t(std::floor(p[a] / cell));
    std::int64_t reach = std::int64_t(std::ceil(r / cell));
    for (std::int64_t dk = -reach; dk <= reach; ++dk)
      for (std::int64_t dj = -reach; dj <= reach; ++dj)
        for (std::int64_t di = -reach; di <= reach; ++di) {
          auto it = grid.find(key(cp[0] + di, cp[1] + dj, cp[2] + dk));
          if (it == grid.end()) continue;
          for (std::uint32_t q : it->second)
            if (norm2(out[q] - p) < r * r) return false;
        }
    grid[key(cp[0], cp[1], cp[2])].push_back(std::uint32_t(out.size()));
    out.push_back(p);
    return true;
  };
  for (std::size_t i = 0; i < corners.size(); ++i) c.from_corners += try_add(corners[i], L_min);
  for (std::size_t i = 0; i < edge_points.size(); ++i)
    c.from_edges += try_add(edge_points[i], edge_radius(h, edge_points[i], L_min));
  append_box_points(h, L_min, c);
  return c;
}

void append_box_points(const Volume<float>& h, double L_min, CandidatePoints& c) {
  append_box_points_impl(h, L_min, c);
}

namespace {

void append_box_points_impl(const SizingView& hv, double L_min, CandidatePoints& c) {
  const Volume<float>& h = hv.h;
  const std::size_t before = c.points.size();
  const std::int64_t n[3] = {h.nx(), h.ny(), h.nz()};
  // The points of c closer than L_min / 2 to a box face go onto it (onto the edge or
  // corner for two or three faces): the box is a boundary of the mesh, and a vertex that
  // near it makes the tets between it and the face flat (Cranium, where the head rest
  // meets the last slice: vertices 0.01-0.8 mm above the face z = 0; the worst tets after
  // the sliver removal were 11.7 deg, 16.0 deg with this rule).
  {
    const double sp[3] = {h.grid().spacing.x, h.grid().spacing.y, h.grid().spacing.z};
    for (std::size_t i = 0; i < before; ++i) {
      Vec3 q = h.world_to_index(c.points[i]);
      int moved = 0, on = 0;
      for (int a = 0; a < 3; ++a) {
        if (n[a] < 2) continue;
        const double hi = double(n[a] - 1);
        if (q[a] > 0 && q[a] * sp[a] < 0.5 * L_min) q[a] = 0, ++moved;
        else if (q[a] < hi && (hi - q[a]) * sp[a] < 0.5 * L_min) q[a] = hi, ++moved;
        on += q[a] == 0 || q[a] == hi;
      }
      // Not onto a box corner, which is a point of its own below.
      if (moved > 0 && on < 3) c.points.set(i, h.index_to_world(q));
    }
  }
  // The box points, each with the box planes it lies on (bit 2a: index axis a at 0,
  // bit 2a + 1: at its end), in a hash grid. The spacing of box points is measured among the
  // points of one box feature: a point on a face against the points on that face (its edges
  // and corners included), a point on a box edge against the points on that edge. The hull
  // of the mesh is the box, so a box edge is tessellated by its own vertices alone: a vertex
  // that lies off it, however near, does not split it (Cranium, 244 mm box edges next to the
  // scalp's edge points, had no vertex between their corners, and the flat tets along them
  // were the mesh's worst).
  // The hash grid's cell: a query visits (2 ceil(r / cell) + 1)^3 cells for a radius r up to
  // h / 2, so the cell is no smaller than two voxels (a cell of 4 L_min alone made a tiny L_min
  // visit ~1e9 cells per query). Any cell gives the same answers.
  const double min_spacing = std::min({h.grid().spacing.x, h.grid().spacing.y, h.grid().spacing.z});
  const double cell = std::max(4 * std::max(L_min, 1e-3), 2 * min_spacing);
  std::unordered_map<std::uint64_t, std::vector<std::pair<std::uint32_t, std::uint8_t>>> on_box;  // cell -> (id, planes)
  const auto key = [&](Vec3 p) {
    std::uint64_t k = 0;
    for (int a = 0; a < 3; ++a) k = k * 2097152u + std::uint64_t(std::int64_t(std::floor(p[a] / cell)) + 1048576);
    return k;
  };
  const auto add_box_point = [&](Vec3 w, std::uint8_t planes) {
    on_box[key(w)].push_back({std::uint32_t(c.points.size()), planes});
    c.points.push_back(w);
  };
  // A box point on (at least) `planes` strictly within r of p.
  const auto near_on_feature = [&](Vec3 p, double r, std::uint8_t planes) {
    const double cells = std::ceil(r / cell);
    if (cells * cells * cells > double(on_box.size())) {  // more cells to look at than are occupied
      // (a field of metres, T_avg 1e6 mm: ~1e15 cells a query): the box points one by one
      for (const auto& [k, points] : on_box)
        for (const auto& [q, on] : points)
          if ((on & planes) == planes && norm2(c.points[q] - p) < r * r) return true;
      return false;
    }
    const std::int64_t reach = std::int64_t(cells);
    for (std::int64_t dk = -reach; dk <= reach; ++dk)
      for (std::int64_t dj = -reach; dj <= reach; ++dj)
        for (std::int64_t di = -reach; di <= reach; ++di) {
          const auto it = on_box.find(key(p + Vec3{double(di) * cell, double(dj) * cell, double(dk) * cell}));
          if (it == on_box.end()) continue;
          for (const auto& [q, on] : it->second)
            if ((on & planes) == planes && norm2(c.points[q] - p) < r * r) return true;
        }
    return false;
  };
  const auto planes_at = [&](const Vec3& q) {  // q in index coordinates, on the box up to rounding
    std::uint8_t m = 0;
    for (int a = 0; a < 3; ++a) {
      if (n[a] < 2) continue;
      const double hi = double(n[a] - 1), tol = 1e-9 * std::max(1.0, hi);
      if (std::fabs(q[a]) <= tol) m |= std::uint8_t(1u << (2 * a));
      else if (std::fabs(q[a] - hi) <= tol) m |= std::uint8_t(1u << (2 * a + 1));
    }
    return m;
  };
  for (int k = 0; k < 8; ++k) {  // the corners (voxel centres), always
    const Vec3 q{double((k & 1) * (n[0] - 1)), double(((k >> 1) & 1) * (n[1] - 1)), double(((k >> 2) & 1) * (n[2] - 1))};
    add_box_point(h.index_to_world(q), planes_at(q));
  }
  // Projections onto the box of the points near it: a point within max(L_min, h(p)) of a box
  // face gets its foot on that face (and, near two faces, on their edge), kept when no point
  // lies strictly within L_min and no box point of the foot's feature (above) within
  // max(L_min, h / 2) at the foot. Where tissue meets the box the box is then sampled as
  // densely as the tissue's edges next to it (a sparse face under dense edge points leaves
  // flat tets between them).
  {
    const std::size_t existing = c.points.size();
    const KdTree kept(c.points);
    const double sp[3] = {h.grid().spacing.x, h.grid().spacing.y, h.grid().spacing.z};
    for (std::size_t i = 0; i < existing; ++i) {
      const Vec3 p = c.points[i];
      const double hp = sizing_at(hv, p);
      const double reach = std::max(L_min, std::isfinite(hp) ? hp : L_min);
      const Vec3 q = h.world_to_index(p);
      // the faces p is near: per axis -1 none, else the index coordinate of the face
      double face[3];
      int near_faces = 0;
      for (int a = 0; a < 3; ++a) {
        const double hi = double(n[a] - 1);
        face[a] = -1;
        if (n[a] < 2) continue;
        if (q[a] * sp[a] < reach && q[a] <= hi - q[a]) face[a] = 0;
        else if ((hi - q[a]) * sp[a] < reach) face[a] = hi;
        near_faces += face[a] >= 0;
      }
      if (near_faces == 0) continue;
      // the feet: on each near face, and on the edge of two near faces
      Vec3 feet[6];
      int m = 0;
      for (int a = 0; a < 3; ++a)
        if (face[a] >= 0) {
          Vec3 f = q;
          f[a] = face[a];
          feet[m++] = f;
        }
      for (int a = 0; a < 3; ++a)
        for (int b = a + 1; b < 3; ++b)
          if (face[a] >= 0 && face[b] >= 0) {
            Vec3 f = q;
            f[a] = face[a], f[b] = face[b];
            feet[m++] = f;
          }
      for (int f = 0; f < m; ++f) {
        const Vec3 w = h.index_to_world(feet[f]);
        const double hw = sizing_at(hv, w);
        const double r = std::max(L_min, 0.5 * (std::isfinite(hw) ? hw : L_min));
        const double l = std::max(L_min, 1e-3);
        const std::uint8_t planes = planes_at(feet[f]);
        if (kept.nearest(w).d2 < l * l || near_on_feature(w, r, planes)) continue;
        add_box_point(w, planes);
      }
    }
  }
  // The lattices, coarse to fine: level s spaces the box's extent on each axis into
  // ceil(extent / s) equal steps (so its points include the box's faces, edges and corners);
  // a point is kept on the level that matches the field there, s <= h(p) < 2 s (the coarsest
  // level keeps every h(p) >= s), and when no point kept so far lies strictly within
  // max(L_min, h(p) / 2) (for a point on the box: no point within L_min, and no box point of
  // its feature within max(L_min, h(p) / 2), as above). Levels stop above 2 L_min: finer
  // sizes occur only near the image edges, which the edge points already sample. They also
  // stop above the voxel spacing (h is read at the nearest voxel, so a finer lattice only
  // repeats its values; this binds only for L_min below half a voxel), which bounds a level's
  // lattice by the voxel count: every level enumerates its whole lattice, and L_min = 0.01 mm
  // on the head phantom asked for levels down to 0.02 mm, ~1e12 lattice points.
  const double mm[3] = {double(n[0] - 1) * h.grid().spacing.x, double(n[1] - 1) * h.grid().spacing.y,
                        double(n[2] - 1) * h.grid().spacing.z};
  const double s_max = std::max({mm[0], mm[1], mm[2]});
  const double s_min = std::max(2 * std::max(L_min, 1e-3), std::min(min_spacing, s_max));
  const double l_min = std::max(L_min, 1e-3);
  for (double s = s_max; s >= s_min; s *= 0.5) {
    const KdTree kept(c.points);
    std::int64_t steps[3];
    for (int a = 0; a < 3; ++a) steps[a] = n[a] > 1 ? std::max<std::int64_t>(1, std::int64_t(std::ceil(mm[a] / s))) : 0;
    for (std::int64_t k = 0; k <= steps[2]; ++k)
      for (std::int64_t j = 0; j <= steps[1]; ++j)
        for (std::int64_t i = 0; i <= steps[0]; ++i) {
          const std::int64_t at[3] = {i, j, k};
          bool corner = true;
          std::uint8_t planes = 0;
          Vec3 q;
          for (int a = 0; a < 3; ++a) {
            q[a] = steps[a] ? double(at[a]) * double(n[a] - 1) / double(steps[a]) : 0.0;
            corner = corner && (at[a] == 0 || at[a] == steps[a]);
            if (steps[a] && at[a] == 0) planes |= std::uint8_t(1u << (2 * a));
            if (steps[a] && at[a] == steps[a]) planes |= std::uint8_t(1u << (2 * a + 1));
          }
          if (corner) continue;  // the 8 corners are in already
          const Vec3 p = h.index_to_world(q);
          const double hp = sizing_at(hv, p);
          if (!(hp >= s) || (s < s_max && !(hp < 2 * s))) continue;  // not this level (NaN: none)
          const double r = std::max(L_min, 0.5 * hp);
          if (planes == 0) {
            if (!kept.empty() && kept.nearest(p).d2 < r * r) continue;
            c.points.push_back(p);
          } else {
            if (kept.nearest(p).d2 < l_min * l_min || near_on_feature(p, r, planes)) continue;
            add_box_point(p, planes);
          }
        }
  }
  c.from_box = c.points.size() - before;
}

}  // namespace

}  // namespace vseg
