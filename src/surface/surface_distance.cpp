#include "surface/surface_distance.hpp"

#include <utility>

#include <algorithm>
#include <cmath>
#include <numeric>

namespace vseg {

Vec3 nearest_on_segment(Vec3 p, Vec3 a, Vec3 b) {
  const Vec3 e = b - a;
  const double l2 = dot(e, e);
  return l2 > 0 ? a + e * std::clamp(dot(p - a, e) / l2, 0.0, 1.0) : a;
}

double point_triangle_distance2(Vec3 p, Vec3 a, Vec3 b, Vec3 c, Vec3* closest) {
  // Voronoi regions of the triangle: vertices, edges, interior (by the signs of the
  // barycentric-coordinate numerators). They assume area: a flat triangle (collinear or
  // coincident corners, e.g. c on the segment ab) takes the nearest point of its three edges.
  Vec3 ab = b - a, ac = c - a, ap = p - a;
  const auto nearest_on_edges = [&] {
    Vec3 best = a;
    for (const auto& [u, w] : {std::pair{a, b}, std::pair{b, c}, std::pair{c, a}}) {
      const Vec3 e = nearest_on_segment(p, u, w);
      if (norm2(e - p) < norm2(best - p)) best = e;
    }
    return best;
  };
  Vec3 q;
  if (!(norm2(cross(ab, ac)) > 1e-24 * norm2(ab) * norm2(ac))) {
    q = nearest_on_edges();
    if (closest) *closest = q;
    return norm2(p - q);
  }
  double d1 = dot(ab, ap), d2 = dot(ac, ap);
  if (d1 <= 0 && d2 <= 0) {
    q = a;
  } else {
    Vec3 bp = p - b;
    double d3 = dot(ab, bp), d4 = dot(ac, bp);
    Vec3 cp = p - c;
    double d5 = dot(ab, cp), d6 = dot(ac, cp);
    double vc = d1 * d4 - d3 * d2, vb = d5 * d2 - d1 * d6, va = d3 * d6 - d5 * d4;
    if (d3 >= 0 && d4 <= d3) {
      q = b;
    } else if (d6 >= 0 && d5 <= d6) {
      q = c;
    } else if (vc <= 0 && d1 >= 0 && d3 <= 0) {
      q = a + (d1 / (d1 - d3)) * ab;
    } else if (vb <= 0 && d2 >= 0 && d6 <= 0) {
      q = a + (d2 / (d2 - d6)) * ac;
    } else if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
      q = b + ((d4 - d3) / ((d4 - d3) + (d5 - d6))) * (c - b);
    } else {
      double denom = va + vb + vc;
      if (!(denom > 0)) {  // flat after all (rounding): the nearest of its three edges
        q = nearest_on_edges();
      } else {
        double v = vb / denom, w = vc / denom;
        q = a + v * ab + w * ac;
      }
    }
  }
  if (closest) *closest = q;
  return norm2(p - q);
}

TriangleBvh::TriangleBvh(const TriMesh& mesh) : mesh_(mesh) {
  const std::uint32_t nf = std::uint32_t(mesh.num_faces());
  order_.resize(nf);
  std::iota(order_.begin(), order_.end(), 0u);
  // Per-triangle float boxes rounded outward once (so each contains its double triangle),
  // and centroids for the splits.
  std::vector<float> boxes(6 * std::size_t(nf)), centroids(3 * std::size_t(nf));
#pragma omp parallel for schedule(static)
  for (std::int64_t f = 0; f < std::int64_t(nf); ++f) {
    Vec3 p[3] = {mesh.points[mesh.tri[3 * f]], mesh.points[mesh.tri[3 * f + 1]], mesh.points[mesh.tri[3 * f + 2]]};
    for (int a = 0; a < 3; ++a) {
      double lo = std::min({p[0][a], p[1][a], p[2][a]}), hi = std::max({p[0][a], p[1][a], p[2][a]});
      float flo = float(lo), fhi = float(hi);
      if (double(flo) > lo) flo = std::nextafter(flo, -1e30f);
      if (double(fhi) < hi) fhi = std::nextafter(fhi, 1e30f);
      boxes[6 * std::size_t(f) + std::size_t(a)] = flo;
      boxes[6 * std::size_t(f) + 3 + std::size_t(a)] = fhi;
      centroids[3 * std::size_t(f) + std::size_t(a)] = float((p[0][a] + p[1][a] + p[2][a]) / 3);
    }
  }
  nodes_.reserve(2 * std::size_t(nf / 2 + 1));
  if (nf) build(0, nf, boxes, centroids);
  tri_xyz_.resize(9 * std::size_t(nf));
  for (std::uint32_t s = 0; s < nf; ++s)
    for (int c = 0; c < 3; ++c) {
      Vec3 p = mesh.points[mesh.tri[3 * std::size_t(order_[s]) + c]];
      for (int a = 0; a < 3; ++a) tri_xyz_[9 * std::size_t(s) + 3 * c + a] = p[a];
    }
}

std::uint32_t TriangleBvh::build(std::uint32_t begin, std::uint32_t end, const std::vector<float>& boxes,
                                 std::vector<float>& centroids) {
  std::uint32_t id = std::uint32_t(nodes_.size());
  nodes_.push_back({});
  Node node{};
  for (int a = 0; a < 3; ++a) node.lo[a] = 1e30f, node.hi[a] = -1e30f;
  float clo[3] = {1e30f, 1e30f, 1e30f}, chi[3] = {-1e30f, -1e30f, -1e30f};
  for (std::uint32_t s = begin; s < end; ++s) {
    const std::size_t f = order_[s];
    for (int a = 0; a < 3; ++a) {
      node.lo[a] = std::min(node.lo[a], boxes[6 * f + std::size_t(a)]);
      node.hi[a] = std::max(node.hi[a], boxes[6 * f + 3 + std::size_t(a)]);
      clo[a] = std::min(clo[a], centroids[3 * f + std::size_t(a)]);
      chi[a] = std::max(chi[a], centroids[3 * f + std::size_t(a)]);
    }
  }
  if (end - begin <= 4) {
    node.first = begin;
    node.count = end - begin;
    nodes_[id] = node;
    return id;
  }
  int axis = 0;
  for (int a = 1; a < 3; ++a)
    if (chi[a] - clo[a] > chi[axis] - clo[axis]) axis = a;
  std::uint32_t mid = begin + (end - begin) / 2;
  std::nth_element(order_.begin() + begin, order_.begin() + mid, order_.begin() + end,
                   [&](std::uint32_t x, std::uint32_t y) {
                     float cx = centroids[3 * x + axis], cy = centroids[3 * y + axis];
                     return cx != cy ? cx < cy : x < y;
                   });
  node.count = 0;
  nodes_[id] = node;
  build(begin, mid, boxes, centroids);
  nodes_[id].first = build(mid, end, boxes, centroids);
  return id;
}

namespace {
inline double box_distance2(const float* lo, const float* hi, Vec3 p) {
  double d = 0;
  for (int a = 0; a < 3; ++a) {
    double v = p[a];
    double e = v < lo[a] ? lo[a] - v : (v > hi[a] ? v - hi[a] : 0.0);
    d += e * e;
  }
  return d;
}
}  // namespace

double TriangleBvh::distance2(Vec3 p, std::uint32_t* face, double bound2) const {
  if (nodes_.empty()) return 1e300;
  double best = bound2;
  std::uint32_t best_face = ~0u;
  std::uint32_t stack[64];
  int top = 0;
  stack[top++] = 0;
  while (top) {
    const Node& n = nodes_[stack[--top]];
    if (box_distance2(n.lo, n.hi, p) >= best) continue;
    if (n.count) {
      for (std::uint32_t s = n.first; s < n.first + n.count; ++s) {
        const double* t = &tri_xyz_[9 * std::size_t(s)];
        double d = point_triangle_distance2(p, {t[0], t[1], t[2]}, {t[3], t[4], t[5]}, {t[6], t[7], t[8]});
        if (d < best || (d == best && best_face != ~0u && order_[s] < best_face)) {
          best = d;
          best_face = order_[s];
        }
      }
      continue;
    }
    std::uint32_t left = std::uint32_t(&n - nodes_.data()) + 1, right = n.first;
    double dl = box_distance2(nodes_[left].lo, nodes_[left].hi, p);
    double dr = box_distance2(nodes_[right].lo, nodes_[right].hi, p);
    // push the farther child first so the nearer one is searched first
    if (dl <= dr) {
      if (dr < best) stack[top++] = right;
      if (dl < best) stack[top++] = left;
    } else {
      if (dl < best) stack[top++] = left;
      if (dr < best) stack[top++] = right;
    }
  }
  if (face) *face = best_face;
  return best;
}

namespace {
// splitmix64: a small, portable, seedable generator (identical on every platform).
struct SplitMix {
  std::uint64_t s;
  std::uint64_t next() {
    std::uint64_t z = (s += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
  }
  double uniform() { return double(next() >> 11) * 0x1.0p-53; }
};
double triangle_area(const TriMesh& m, std::size_t f) {
  Vec3 a = m.points[m.tri[3 * f]], b = m.points[m.tri[3 * f + 1]], c = m.points[m.tri[3 * f + 2]];
  return 0.5 * norm(cross(b - a, c - a));
}
}  // namespace

Points sample_surface(const TriMesh& m, std::size_t n_samples, std::uint64_t seed, std::vector<std::uint32_t>* faces) {
  double total = 0;
  for (std::size_t f = 0; f < m.num_faces(); ++f) total += triangle_area(m, f);
  Points out;
  if (faces) faces->clear();
  if (total <= 0 || n_samples == 0) return out;
  double density = double(n_samples) / total;
  SplitMix rng{seed};
  out.reserve(n_samples + m.num_faces());
  for (std::size_t f = 0; f < m.num_faces(); ++f) {
    std::size_t k = std::size_t(triangle_area(m, f) * density + rng.uniform());
    Vec3 a = m.points[m.tri[3 * f]], b = m.points[m.tri[3 * f + 1]], c = m.points[m.tri[3 * f + 2]];
    for (std::size_t s = 0; s < k; ++s) {
      // uniform in the triangle: reflect the unit square's upper half onto the lower
      double u = rng.uniform(), v = rng.uniform();
      if (u + v > 1) u = 1 - u, v = 1 - v;
      out.push_back(a + u * (b - a) + v * (c - a));
      if (faces) faces->push_back(std::uint32_t(f));
    }
  }
  return out;
}

DistanceStats summarize_distances(const std::vector<double>& d, int bins, double hist_max) {
  DistanceStats s;
  s.samples = d.size();
  double sum = 0, sum2 = 0, mx = 0;
  for (double x : d) sum += x, sum2 += x * x, mx = std::max(mx, x);
  if (!d.empty()) {
    s.mean = sum / double(d.size());
    s.rms = std::sqrt(sum2 / double(d.size()));
  }
  s.max = mx;
  s.hist_max = hist_max > 0 ? hist_max : mx;
  s.histogram.assign(std::size_t(std::max(bins, 1)), 0);
  for (double x : d) {
    std::size_t b = s.hist_max > 0 ? std::size_t(x / s.hist_max * double(s.histogram.size())) : 0;
    s.histogram[std::min(b, s.histogram.size() - 1)]++;
  }
  return s;
}

DistanceStats sample_distance(const Points& samples, const TriMesh& target, int bins, double hist_max) {
  TriangleBvh bvh(target);
  std::vector<double> d(samples.size());
  const std::int64_t n = std::int64_t(samples.size());
#pragma omp parallel
  {
    // Consecutive samples come from the same or a neighbouring face: the exact distance to
    // the previous answer's face is a tight upper bound that prunes most of the tree. When
    // nothing closer is found, that bound is itself the answer.
    std::uint32_t prev_face = ~0u;
#pragma omp for schedule(static)
    for (std::int64_t s = 0; s < n; ++s) {
      Vec3 p = samples[std::size_t(s)];
      double bound = 1e300;
      if (prev_face != ~0u) {
        const std::uint32_t* t = &target.tri[3 * std::size_t(prev_face)];
        bound = point_triangle_distance2(p, target.points[t[0]], target.points[t[1]], target.points[t[2]]);
      }
      std::uint32_t face = ~0u;
      double d2 = bvh.distance2(p, &face, bound);
      if (face != ~0u) prev_face = face;
      d[std::size_t(s)] = std::sqrt(d2);
    }
  }
  return summarize_distances(d, bins, hist_max);
}

MetroResult metro_distance(const TriMesh& a, const TriMesh& b, std::size_t samples_per_mesh, std::uint64_t seed) {
  MetroResult r;
  Points sa = sample_surface(a, samples_per_mesh, seed);
  Points sb = sample_surface(b, samples_per_mesh, seed + 1);
  r.forward = sample_distance(sa, b);
  r.backward = sample_distance(sb, a);
  r.forward.area = 0, r.backward.area = 0;
  for (std::size_t f = 0; f < a.num_faces(); ++f) r.forward.area += triangle_area(a, f);
  for (std::size_t f = 0; f < b.num_faces(); ++f) r.backward.area += triangle_area(b, f);
  r.hausdorff = std::max(r.forward.max, r.backward.max);
  return r;
}

DistanceStats sdf_distance(const TriMesh& mesh, const std::function<double(Vec3)>& sdf, std::size_t n_samples,
                           std::uint64_t seed, int bins) {
  Points s = sample_surface(mesh, n_samples, seed);
  std::vector<double> d(s.size());
  const std::int64_t n = std::int64_t(s.size());
#pragma omp parallel for schedule(static)
  for (std::int64_t q = 0; q < n; ++q) d[std::size_t(q)] = std::abs(sdf(s[std::size_t(q)]));
  DistanceStats st = summarize_distances(d, bins, 0);
  for (std::size_t f = 0; f < mesh.num_faces(); ++f) st.area += triangle_area(mesh, f);
  return st;
}

}  // namespace vseg
