// Lab 10, reference solution: the kernels of one adaptation round written directly from the
// equations, and the slice picture.
#include <algorithm>
#include <cmath>
#include <fstream>
#include <stdexcept>
#include <vector>

#include "common/lab.hpp"
#include "lab.hpp"
#include "mesh/edge_split.hpp"
#include "spatial/kdtree.hpp"

namespace lab10 {
namespace {

vseg::Vec3 vertex(const vseg::Triangulation& tri, vseg::VertexId v) {
  const double* p = tri.point(v);
  return {p[0], p[1], p[2]};
}

void subdivide(const vseg::SizingSampler& h, vseg::Vec3 a, vseg::Vec3 b, double T, int depth, int max_depth,
               std::vector<vseg::Vec3>& q, std::vector<double>& len) {
  const double l = lab10::control_length(h, a, b);  // qualified: vseg::control_length is found by ADL too
  if (l < T || depth >= max_depth) {
    q.push_back(b);
    len.push_back(l);
    return;
  }
  const vseg::Vec3 m = 0.5 * (a + b);
  subdivide(h, a, m, T, depth + 1, max_depth, q, len);
  subdivide(h, m, b, T, depth + 1, max_depth, q, len);
}

}  // namespace

double control_length(const vseg::SizingSampler& h, vseg::Vec3 a, vseg::Vec3 b) {
  return norm(b - a) * (1.0 / h(a) + 1.0 / h(b)) * 0.5;
}

std::vector<vseg::Vec3> split_edge(const vseg::SizingSampler& h, vseg::Vec3 a, vseg::Vec3 b, double T, double min_tail,
                                   int max_depth) {
  if (!(T > 0 && T < 1)) throw std::invalid_argument("split_edge: T must be in (0, 1)");
  std::vector<vseg::Vec3> q{a}, out;
  std::vector<double> len;
  subdivide(h, a, b, T, 0, max_depth, q, len);
  double total = 0;
  for (double l : len) total += l;
  double sum = 0, k = 1;
  for (std::size_t j = 0; j < len.size(); ++j) {
    const double before = sum;
    sum += len[j];
    if (!(sum > k)) continue;
    if (j > 0) {
      if (total - before < min_tail) break;
      out.push_back(q[j]);
    }
    k = std::floor(sum) + 1;
  }
  return out;
}

std::vector<double> odt_targets(const vseg::Triangulation& tri, const vseg::SizingSampler& h) {
  const std::size_t nv = tri.num_vertices();
  std::vector<double> sw(nv, 0.0), swc(3 * nv, 0.0);
  std::vector<std::uint8_t> hull(nv, 0);
  for (std::size_t t = 0; t < tri.num_slots(); ++t) {
    if (!tri.is_live(vseg::TetId(t))) continue;
    const vseg::VertexId* tv = &tri.tet_v[4 * t];
    if (tri.is_ghost(vseg::TetId(t))) {
      for (int k = 0; k < 3; ++k) hull[tv[k]] = 1;
      continue;
    }
    const vseg::Vec3 p0 = vertex(tri, tv[0]), p1 = vertex(tri, tv[1]), p2 = vertex(tri, tv[2]), p3 = vertex(tri, tv[3]);
    const vseg::Vec3 d1 = p1 - p0, d2 = p2 - p0, d3 = p3 - p0;
    const double D = dot(d1, cross(d2, d3));
    const vseg::Vec3 N = norm2(d1) * cross(d2, d3) + norm2(d2) * cross(d3, d1) + norm2(d3) * cross(d1, d2);
    const vseg::Vec3 c = p0 + N / (2 * D);
    const double hg = h(0.25 * (p0 + p1 + p2 + p3));
    const double w = (D / 6) / (hg * hg * hg);
    for (int k = 0; k < 4; ++k) {
      sw[tv[k]] += w;
      swc[3 * tv[k]] += w * c.x, swc[3 * tv[k] + 1] += w * c.y, swc[3 * tv[k] + 2] += w * c.z;
    }
  }
  std::vector<double> target(tri.xyz.begin(), tri.xyz.end());
  for (std::size_t v = 0; v < nv; ++v) {
    if (!tri.is_inserted(vseg::VertexId(v)) || hull[v] || !(sw[v] > 0)) continue;
    for (int a = 0; a < 3; ++a) target[3 * v + std::size_t(a)] = swc[3 * v + std::size_t(a)] / sw[v];
  }
  return target;
}

std::size_t adaptation_round(vseg::Triangulation& tri, const vseg::SizingSampler& h, const RoundParams& p) {
  // 1. candidates along every edge, by edge, from its first vertex
  vseg::Points cand;
  for (const auto& [a, b] : tri.edges())
    for (const vseg::Vec3& q : split_edge(h, vertex(tri, a), vertex(tri, b), p.T, p.min_tail)) cand.push_back(q);
  // 2. the filter against the current vertices and the kept candidates
  vseg::Points current;
  for (std::size_t v = 0; v < tri.num_vertices(); ++v)
    if (tri.is_inserted(vseg::VertexId(v))) current.push_back(vertex(tri, vseg::VertexId(v)));
  const vseg::KdTree tree(current);
  vseg::FilterParams fp;
  fp.L_min = p.L_min;
  fp.min_control = p.min_control;
  const std::vector<std::uint32_t> kept = vseg::filter_new_points(cand, tree, h, fp, 1);
  vseg::Points add;
  for (std::uint32_t i : kept) add.push_back(cand[i]);
  if (add.size() > 0) tri.insert_points(add);
  // 3. every vertex to its eq. 4.4 target, clamped to the box of the grid
  std::vector<double> target = odt_targets(tri, h);
  const vseg::Grid& g = h.grid();
  for (std::size_t i = 0; i + 2 < target.size(); i += 3) {
    vseg::Vec3 q = g.world_to_index({target[i], target[i + 1], target[i + 2]});
    bool outside = false;
    for (int a = 0; a < 3; ++a) {
      const double hi = double(g.dims[std::size_t(a)] - 1);
      if (q[a] < 0) q[a] = 0, outside = true;
      if (q[a] > hi) q[a] = hi, outside = true;
    }
    if (!outside) continue;
    const vseg::Vec3 w = g.index_to_world(q);
    target[i] = w.x, target[i + 1] = w.y, target[i + 2] = w.z;
  }
  std::vector<vseg::VertexId> ids;
  std::vector<double> xyz;
  for (std::size_t v = 0; v < tri.num_vertices(); ++v) {
    if (!tri.is_inserted(vseg::VertexId(v))) continue;
    ids.push_back(vseg::VertexId(v));
    xyz.insert(xyz.end(), {target[3 * v], target[3 * v + 1], target[3 * v + 2]});
  }
  tri.relocate(ids, xyz, vseg::RelocateMethod::Rebuild);
  return add.size();
}

std::vector<std::vector<vseg::Vec3>> slice_polygons(const vseg::Triangulation& tri, double z0,
                                                    std::vector<vseg::TetId>* tets) {
  static constexpr int kEdges[6][2] = {{0, 1}, {0, 2}, {0, 3}, {1, 2}, {1, 3}, {2, 3}};
  std::vector<std::vector<vseg::Vec3>> out;
  if (tets) tets->clear();
  for (std::size_t t = 0; t < tri.num_slots(); ++t) {
    if (!tri.is_live(vseg::TetId(t)) || tri.is_ghost(vseg::TetId(t))) continue;
    vseg::Vec3 p[4];
    for (int k = 0; k < 4; ++k) p[k] = vertex(tri, tri.tet_v[4 * t + std::size_t(k)]);
    std::vector<vseg::Vec3> poly;
    for (int k = 0; k < 4; ++k)
      if (p[k].z == z0) poly.push_back(p[k]);
    for (const auto& e : kEdges) {
      const vseg::Vec3 a = p[e[0]], b = p[e[1]];
      if ((a.z - z0) * (b.z - z0) < 0) {
        const double s = (z0 - a.z) / (b.z - a.z);
        poly.push_back({a.x + s * (b.x - a.x), a.y + s * (b.y - a.y), z0});
      }
    }
    if (poly.size() < 3) continue;
    vseg::Vec3 c{0, 0, 0};
    for (const auto& q : poly) c = c + q;
    c = c / double(poly.size());
    std::sort(poly.begin(), poly.end(), [&](const vseg::Vec3& u, const vseg::Vec3& v) {
      return std::atan2(u.y - c.y, u.x - c.x) < std::atan2(v.y - c.y, v.x - c.x);
    });
    double area = 0;
    for (std::size_t i = 0; i < poly.size(); ++i) {
      const vseg::Vec3& u = poly[i];
      const vseg::Vec3& v = poly[(i + 1) % poly.size()];
      area += u.x * v.y - v.x * u.y;
    }
    if (area > 0) {
      out.push_back(std::move(poly));
      if (tets) tets->push_back(vseg::TetId(t));
    }
  }
  return out;
}

void write_slice_svg(const std::string& path, const std::vector<std::vector<vseg::Vec3>>& polygons,
                     const std::vector<double>& value, double mm_per_px) {
  if (value.size() != polygons.size()) throw std::invalid_argument("write_slice_svg: one value per polygon");
  double lo[2] = {1e300, 1e300}, hi[2] = {-1e300, -1e300};
  for (const auto& poly : polygons)
    for (const auto& q : poly) lo[0] = std::min(lo[0], q.x), lo[1] = std::min(lo[1], q.y), hi[0] = std::max(hi[0], q.x), hi[1] = std::max(hi[1], q.y);
  if (polygons.empty()) lo[0] = lo[1] = hi[0] = hi[1] = 0;
  std::ofstream f(path);
  if (!f) throw std::runtime_error("write_slice_svg: cannot write " + path);
  const double W = (hi[0] - lo[0]) / mm_per_px, H = (hi[1] - lo[1]) / mm_per_px;
  f << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << W << "\" height=\"" << H << "\">\n";
  for (std::size_t i = 0; i < polygons.size(); ++i) {
    const double v = std::clamp(value[i], 0.0, 2.0);
    const int r = v < 1 ? int(255 * v) : 255, g = v < 1 ? int(255 * v) : int(255 * (2 - v)), b = v < 1 ? 255 : int(255 * (2 - v));
    f << "<polygon points=\"";
    for (const auto& q : polygons[i]) f << (q.x - lo[0]) / mm_per_px << ',' << (q.y - lo[1]) / mm_per_px << ' ';
    f << "\" fill=\"rgb(" << r << ',' << g << ',' << b << ")\" stroke=\"black\" stroke-width=\"0.5\"/>\n";
  }
  f << "</svg>\n";
  if (!f) throw std::runtime_error("write_slice_svg: error writing " + path);
}

}  // namespace lab10
