// Validators of the triangulation invariants (see validate.hpp).
#include "delaunay/validate.hpp"

#include <algorithm>
#include <array>

#include "delaunay/predicates.hpp"

namespace vseg {

namespace {
constexpr std::size_t kMaxMessages = 5;

void add(ValidationReport& r, const std::string& msg) {
  ++r.failures;
  if (r.errors.size() < kMaxMessages) r.errors.push_back(msg);
}

std::array<VertexId, 3> face_key(const Triangulation& tri, TetId t, std::uint32_t f) {
  std::array<VertexId, 3> key{};
  for (std::uint32_t k = 0, m = 0; k < 4; ++k)
    if (k != f) key[m++] = tri.tet_v[4 * std::size_t(t) + k];
  std::sort(key.begin(), key.end());
  return key;
}

void append(ValidationReport& into, const ValidationReport& from) {
  into.failures += from.failures;
  for (const auto& e : from.errors)
    if (into.errors.size() < 4 * kMaxMessages) into.errors.push_back(e);
}
}  // namespace

std::string ValidationReport::summary() const {
  if (ok()) return "ok";
  std::string s = std::to_string(failures) + " failure(s)";
  for (const auto& e : errors) s += "; " + e;
  return s;
}

ValidationReport check_combinatorics(const Triangulation& tri) {
  ValidationReport r;
  const std::size_t nt = tri.num_slots();
  for (TetId t = 0; t < nt; ++t) {
    if (!tri.is_live(t)) continue;
    const VertexId* tv = &tri.tet_v[4 * std::size_t(t)];
    for (int k = 0; k < 4; ++k) {
      if (k < 3 && tv[k] == GHOST) add(r, "tet " + std::to_string(t) + ": ghost vertex not at corner 3");
      if (tv[k] != GHOST && tv[k] >= tri.num_vertices()) add(r, "tet " + std::to_string(t) + ": bad vertex id");
      for (int j = 0; j < k; ++j)
        if (tv[j] == tv[k]) add(r, "tet " + std::to_string(t) + ": repeated corner");
    }
    for (std::uint32_t f = 0; f < 4; ++f) {
      const FaceRef a = tri.tet_adj[4 * std::size_t(t) + f];
      const TetId n = a >> 2;
      if (n >= nt || !tri.is_live(n)) {
        add(r, "tet " + std::to_string(t) + " face " + std::to_string(f) + ": neighbour is not a live tet");
        continue;
      }
      if (tri.tet_adj[a] != 4 * t + f)
        add(r, "tet " + std::to_string(t) + " face " + std::to_string(f) + ": adjacency not symmetric");
      if (face_key(tri, t, f) != face_key(tri, n, a & 3))
        add(r, "tet " + std::to_string(t) + " face " + std::to_string(f) + ": neighbour shares another triangle");
    }
  }
  for (VertexId v = 0; v < tri.num_vertices(); ++v) {
    const TetId t = tri.vertex_tet[v];
    if (t == NO_TET) continue;
    bool has = t < nt && tri.is_live(t);
    if (has) {
      has = false;
      for (int k = 0; k < 4; ++k) has |= tri.tet_v[4 * std::size_t(t) + k] == v;
    }
    if (!has) add(r, "vertex " + std::to_string(v) + ": vertex_tet is not incident");
  }
  return r;
}

ValidationReport check_orientation(const Triangulation& tri) {
  ValidationReport r;
  for (TetId t = 0; t < tri.num_slots(); ++t) {
    if (!tri.is_live(t)) continue;
    const VertexId* tv = &tri.tet_v[4 * std::size_t(t)];
    if (tv[3] != GHOST) {
      if (orient3d(tri.point(tv[0]), tri.point(tv[1]), tri.point(tv[2]), tri.point(tv[3])) <= 0)
        add(r, "tet " + std::to_string(t) + ": not positively oriented");
    } else {
      const FaceRef a = tri.tet_adj[4 * std::size_t(t) + 3];
      const VertexId d = tri.tet_v[a];  // the interior tet's corner opposite the hull face
      if (d == GHOST || orient3d(tri.point(tv[0]), tri.point(tv[1]), tri.point(tv[2]), tri.point(d)) >= 0)
        add(r, "ghost tet " + std::to_string(t) + ": hull triangle not facing outward");
    }
  }
  return r;
}

ValidationReport check_delaunay(const Triangulation& tri) {
  ValidationReport r;
  for (TetId t = 0; t < tri.num_slots(); ++t) {
    if (!tri.is_live(t)) continue;
    for (std::uint32_t f = 0; f < 4; ++f) {
      const FaceRef a = tri.tet_adj[4 * std::size_t(t) + f];
      const VertexId q = tri.tet_v[a];  // the neighbour's corner opposite the shared face
      if (q == GHOST) continue;
      if (tri.in_conflict(t, q))
        add(r, "tet " + std::to_string(t) + " face " + std::to_string(f) + ": vertex " + std::to_string(q) +
                   " across the face is in conflict (not locally Delaunay)");
    }
  }
  return r;
}

ValidationReport check_euler(const Triangulation& tri) {
  ValidationReport r;
  const long long T = (long long)tri.num_tets();
  const long long H = (long long)tri.num_ghost_tets();
  const long long V = (long long)tri.num_inserted();
  const long long E = (long long)tri.edges().size();
  const long long F = (4 * T + H) / 2;
  if (V - E + F - T != 1)
    add(r, "Euler characteristic V - E + F - T = " + std::to_string(V - E + F - T) + " (V " + std::to_string(V) +
               ", E " + std::to_string(E) + ", F " + std::to_string(F) + ", T " + std::to_string(T) + "), expected 1");
  std::vector<VertexId> hull = tri.hull_faces();
  std::sort(hull.begin(), hull.end());
  const long long Vh = (long long)(std::unique(hull.begin(), hull.end()) - hull.begin());
  if (H % 2 != 0 || Vh - 3 * H / 2 + H != 2)
    add(r, "hull Euler characteristic V - E + F = " + std::to_string(Vh - 3 * H / 2 + H) + ", expected 2");
  return r;
}

ValidationReport check_empty_spheres(const Triangulation& tri) {
  ValidationReport r;
  for (TetId t = 0; t < tri.num_slots(); ++t) {
    if (!tri.is_live(t)) continue;
    const VertexId* tv = &tri.tet_v[4 * std::size_t(t)];
    for (VertexId q = 0; q < tri.num_vertices(); ++q) {
      if (!tri.is_inserted(q) || q == tv[0] || q == tv[1] || q == tv[2] || q == tv[3]) continue;
      if (tv[3] == GHOST) {
        if (orient3d(tri.point(tv[0]), tri.point(tv[1]), tri.point(tv[2]), tri.point(q)) > 0)
          add(r, "vertex " + std::to_string(q) + " outside hull triangle of ghost tet " + std::to_string(t));
      } else if (tri.in_conflict(t, q)) {
        add(r, "vertex " + std::to_string(q) + " inside the circumsphere of tet " + std::to_string(t));
      }
    }
  }
  return r;
}

ValidationReport validate(const Triangulation& tri) {
  ValidationReport r = check_combinatorics(tri);
  if (!r.ok()) return r;  // the other checks assume consistent adjacency
  append(r, check_orientation(tri));
  append(r, check_delaunay(tri));
  append(r, check_euler(tri));
  return r;
}

}  // namespace vseg
