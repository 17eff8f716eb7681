#include "surface/mesh_topology.hpp"

#include <algorithm>
#include <numeric>
#include <parallel/algorithm>

namespace vseg {

namespace {
struct HalfEdge {
  std::uint32_t a, b;  // a < b
  std::uint32_t face;
  bool forward;        // the face traverses a -> b
};
}  // namespace

TopologyReport analyze_topology(const TriMesh& m) {
  TopologyReport r;
  const std::size_t nf = m.num_faces(), nv = m.num_points();
  r.faces = nf;
  std::vector<HalfEdge> he;
  he.reserve(3 * nf);
  std::vector<char> used(nv, 0);
  for (std::uint32_t f = 0; f < nf; ++f) {
    const std::uint32_t* t = &m.tri[3 * std::size_t(f)];
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) ++r.degenerate_faces;
    for (int c = 0; c < 3; ++c) {
      std::uint32_t a = t[c], b = t[(c + 1) % 3];
      used[a] = 1;
      he.push_back({std::min(a, b), std::max(a, b), f, a < b});
    }
  }
  r.vertices_used = std::size_t(std::count(used.begin(), used.end(), 1));
  std::sort(he.begin(), he.end(), [](const HalfEdge& x, const HalfEdge& y) {
    return x.a != y.a ? x.a < y.a : (x.b != y.b ? x.b < y.b : x.face < y.face);
  });
  // union-find over faces for components
  std::vector<std::uint32_t> parent(nf);
  std::iota(parent.begin(), parent.end(), 0u);
  auto find = [&](std::uint32_t x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  // runs of half-edges on the same vertex pair are one edge
  for (auto first = he.begin(); first != he.end();) {
    auto last = first + 1;
    while (last != he.end() && last->a == first->a && last->b == first->b) ++last;
    const auto n = last - first;
    ++r.edges;
    if (n == 1) ++r.boundary_edges;
    else if (n > 2) ++r.nonmanifold_edges;
    else if (first->forward == (first + 1)->forward) ++r.inconsistent_edges;
    for (auto q = first + 1; q != last; ++q) parent[find(q->face)] = find(first->face);
    first = last;
  }
  for (std::uint32_t f = 0; f < nf; ++f) r.components += find(f) == f;
  r.euler = (long long)r.vertices_used - (long long)r.edges + (long long)r.faces;

  // Vertex manifoldness: the faces around v, linked through shared edges at v, form one fan.
  std::vector<std::uint32_t> vf_off(nv + 1, 0), vf;
  for (std::uint32_t x : m.tri) ++vf_off[x + 1];
  for (std::size_t v = 0; v < nv; ++v) vf_off[v + 1] += vf_off[v];
  vf.resize(m.tri.size());
  std::vector<std::uint32_t> fill(vf_off.begin(), vf_off.end() - 1);
  for (std::uint32_t f = 0; f < nf; ++f)
    for (int c = 0; c < 3; ++c) vf[fill[m.tri[3 * std::size_t(f) + c]]++] = f;
  std::vector<std::uint32_t> local_parent;
  for (std::size_t v = 0; v < nv; ++v) {
    std::uint32_t b = vf_off[v], e = vf_off[v + 1];
    if (e - b < 2) continue;
    local_parent.resize(e - b);
    std::iota(local_parent.begin(), local_parent.end(), 0u);
    auto lfind = [&](std::uint32_t x) {
      while (local_parent[x] != x) x = local_parent[x] = local_parent[local_parent[x]];
      return x;
    };
    // two faces at v are linked when they share a second vertex
    for (std::uint32_t p = b; p < e; ++p)
      for (std::uint32_t q = p + 1; q < e; ++q) {
        const std::uint32_t* t1 = &m.tri[3 * std::size_t(vf[p])];
        const std::uint32_t* t2 = &m.tri[3 * std::size_t(vf[q])];
        bool shared = false;
        for (int c1 = 0; c1 < 3; ++c1)
          for (int c2 = 0; c2 < 3; ++c2)
            shared |= t1[c1] != v && t1[c1] == t2[c2];
        if (shared) local_parent[lfind(p - b)] = lfind(q - b);
      }
    std::size_t fans = 0;
    for (std::uint32_t p = 0; p < e - b; ++p) fans += lfind(p) == p;
    if (fans > 1) ++r.nonmanifold_vertices;
  }
  return r;
}

VertexAdjacency vertex_adjacency(const TriMesh& m) {
  const std::size_t nv = m.num_points();
  VertexAdjacency A;
  A.offset.assign(nv + 1, 0);
  for (std::size_t f = 0; f < m.num_faces(); ++f)
    for (int c = 0; c < 3; ++c) A.offset[m.tri[3 * f + c] + 1] += 2;
  for (std::size_t v = 0; v < nv; ++v) A.offset[v + 1] += A.offset[v];
  std::vector<std::uint32_t> raw(A.offset.back());
  std::vector<std::uint32_t> fill(A.offset.begin(), A.offset.end() - 1);
  for (std::size_t f = 0; f < m.num_faces(); ++f)
    for (int c = 0; c < 3; ++c) {
      std::uint32_t a = m.tri[3 * f + c];
      raw[fill[a]++] = m.tri[3 * f + (c + 1) % 3];
      raw[fill[a]++] = m.tri[3 * f + (c + 2) % 3];
    }
  // sort + unique each list, compacting in place
  std::uint32_t out = 0;
  std::vector<std::uint32_t> new_off(nv + 1, 0);
  for (std::size_t v = 0; v < nv; ++v) {
    auto b = raw.begin() + A.offset[v], e = raw.begin() + A.offset[v + 1];
    std::sort(b, e);
    e = std::unique(b, e);
    for (auto it = b; it != e; ++it) raw[out++] = *it;
    new_off[v + 1] = out;
  }
  raw.resize(out);
  A.adj = std::move(raw);
  A.offset = std::move(new_off);
  return A;
}

std::vector<std::uint64_t> sorted_edge_keys(const TriMesh& m) {
  std::vector<std::uint64_t> keys;
  keys.reserve(m.tri.size());
  for (std::size_t f = 0; f < m.num_faces(); ++f)
    for (int c = 0; c < 3; ++c) {
      std::uint64_t a = m.tri[3 * f + c], b = m.tri[3 * f + (c + 1) % 3];
      keys.push_back(std::min(a, b) << 32 | std::max(a, b));
    }
  __gnu_parallel::sort(keys.begin(), keys.end());  // OpenMP sort (libstdc++ parallel mode)
  return keys;
}

std::vector<char> boundary_vertices(const std::vector<std::uint64_t>& keys, std::size_t num_points) {
  std::vector<char> on(num_points, 0);
  for (std::size_t s = 0; s < keys.size();) {
    std::size_t e = s;
    while (e < keys.size() && keys[e] == keys[s]) ++e;
    if (e - s == 1) on[keys[s] >> 32] = on[keys[s] & 0xffffffffu] = 1;
    s = e;
  }
  return on;
}

std::vector<char> boundary_vertices(const TriMesh& m) { return boundary_vertices(sorted_edge_keys(m), m.num_points()); }

double signed_volume(const TriMesh& m) {
  double vol = 0;
  for (std::size_t f = 0; f < m.num_faces(); ++f) {
    Vec3 a = m.points[m.tri[3 * f]], b = m.points[m.tri[3 * f + 1]], c = m.points[m.tri[3 * f + 2]];
    vol += dot(a, cross(b, c));
  }
  return vol / 6.0;
}

double surface_area(const TriMesh& m) {
  double area = 0;
  for (std::size_t f = 0; f < m.num_faces(); ++f) {
    Vec3 a = m.points[m.tri[3 * f]], b = m.points[m.tri[3 * f + 1]], c = m.points[m.tri[3 * f + 2]];
    area += 0.5 * norm(cross(b - a, c - a));
  }
  return area;
}

}  // namespace vseg
