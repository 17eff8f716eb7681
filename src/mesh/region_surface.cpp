#include "mesh/region_surface.hpp"

#include <omp.h>

#include <algorithm>
#include <atomic>
#include <parallel/algorithm>
#include <string>

#include "core/error.hpp"
#include "core/uninit_vector.hpp"

namespace vseg {

namespace {

using u32 = std::uint32_t;
constexpr u32 kNone = ~u32(0);

// Local index of vertex v among the corners of a tet that contains it.
inline int corner_of(const u32* c, u32 v) { return c[0] == v ? 0 : c[1] == v ? 1 : c[2] == v ? 2 : 3; }
// The corner of a tet that is none of a, b, u (all three corners of it); ids add mod 2^32.
inline u32 fourth(const u32* c, u32 a, u32 b, u32 u) { return c[0] + c[1] + c[2] + c[3] - a - b - u; }

// The labels to extract (output order) and each tet's surface index (-1: not extracted).
struct Selection {
  std::vector<std::int32_t> labels;
  std::vector<std::int32_t> surface_of_tet;
};

Selection select_labels(std::span<const std::int32_t> labels, const RegionSurfaceOptions& options) {
  const std::int64_t T = std::int64_t(labels.size());
  Selection sel;
  std::int32_t lo = std::numeric_limits<std::int32_t>::max(), hi = std::numeric_limits<std::int32_t>::min();
#pragma omp parallel for schedule(static) reduction(min : lo) reduction(max : hi)
  for (std::int64_t t = 0; t < T; ++t) lo = std::min(lo, labels[std::size_t(t)]), hi = std::max(hi, labels[std::size_t(t)]);
  const bool dense = T > 0 && std::int64_t(hi) - lo < 4 * T + 1024;  // a table over [lo, hi] is affordable

  if (options.labels.empty()) {
    if (dense) {
      std::vector<unsigned char> present(std::size_t(std::int64_t(hi) - lo + 1), 0);
#pragma omp parallel for schedule(static)
      for (std::int64_t t = 0; t < T; ++t)
        std::atomic_ref<unsigned char>(present[std::size_t(std::int64_t(labels[std::size_t(t)]) - lo)])
            .store(1, std::memory_order_relaxed);
      for (std::size_t k = 0; k < present.size(); ++k)
        if (present[k]) sel.labels.push_back(std::int32_t(std::int64_t(lo) + std::int64_t(k)));
    } else if (T > 0) {
      std::vector<std::int32_t> all(labels.begin(), labels.end());
      __gnu_parallel::sort(all.begin(), all.end());
      all.erase(std::unique(all.begin(), all.end()), all.end());
      sel.labels = std::move(all);
    }
  } else {
    sel.labels = options.labels;
  }

  // label -> surface index, sorted by label
  std::vector<std::pair<std::int32_t, std::int32_t>> order;
  for (std::size_t s = 0; s < sel.labels.size(); ++s) order.push_back({sel.labels[s], std::int32_t(s)});
  std::sort(order.begin(), order.end());
  for (std::size_t s = 1; s < order.size(); ++s)
    if (order[s].first == order[s - 1].first)
      throw Error("region_surfaces: label " + std::to_string(order[s].first) + " requested twice");

  sel.surface_of_tet.resize(labels.size());
  if (dense) {
    std::vector<std::int32_t> table(std::size_t(std::int64_t(hi) - lo + 1), -1);
    for (const auto& [label, s] : order)
      if (label >= lo && label <= hi) table[std::size_t(std::int64_t(label) - lo)] = s;
#pragma omp parallel for schedule(static)
    for (std::int64_t t = 0; t < T; ++t)
      sel.surface_of_tet[std::size_t(t)] = table[std::size_t(std::int64_t(labels[std::size_t(t)]) - lo)];
  } else {
#pragma omp parallel for schedule(static)
    for (std::int64_t t = 0; t < T; ++t) {
      const std::int32_t l = labels[std::size_t(t)];
      auto it = std::lower_bound(order.begin(), order.end(), std::pair<std::int32_t, std::int32_t>{l, -1});
      sel.surface_of_tet[std::size_t(t)] = it != order.end() && it->first == l ? it->second : -1;
    }
  }
  return sel;
}

// The face references 4 t + i (ascending) for which keep(t, i) holds, in parallel: each
// thread counts its static share of the tets, then writes from its prefix offset.
template <class Keep>
std::vector<u32> compact_faces(std::size_t num_tets, Keep keep) {
  const std::int64_t T = std::int64_t(num_tets);
  std::vector<std::size_t> count;
  std::vector<u32> out;
#pragma omp parallel
  {
    const int nth = omp_get_num_threads(), me = omp_get_thread_num();
#pragma omp single
    count.assign(std::size_t(nth) + 1, 0);
    const std::int64_t b = T * me / nth, e = T * (me + 1) / nth;
    std::size_t n = 0;
    for (std::int64_t t = b; t < e; ++t)
      for (int i = 0; i < 4; ++i) n += keep(std::size_t(t), i);
    count[std::size_t(me) + 1] = n;
#pragma omp barrier
#pragma omp single
    {
      for (int k = 0; k < nth; ++k) count[std::size_t(k) + 1] += count[std::size_t(k)];
      out.resize(count.back());
    }
    std::size_t w = count[std::size_t(me)];
    for (std::int64_t t = b; t < e; ++t)
      for (int i = 0; i < 4; ++i)
        if (keep(std::size_t(t), i)) out[w++] = u32(4 * t + i);
  }
  return out;
}

// Welds a list of faces into out.mesh.tri and out.mesh_vertex: vertices in order of first use.
void weld(const TetMesh& mesh, const std::vector<u32>& refs, RegionSurface& out) {
  const u32* tv = mesh.tet.data();
  std::vector<u32> local(mesh.num_points(), kNone);
  out.mesh.tri.resize(3 * refs.size());
  for (std::size_t f = 0; f < refs.size(); ++f) {
    const u32* c = tv + 4 * std::size_t(refs[f] / 4);
    const int* fc = kTetFace[refs[f] % 4];
    for (int k = 0; k < 3; ++k) {
      const u32 v = c[fc[k]];
      if (local[v] == kNone) {
        local[v] = u32(out.mesh_vertex.size());
        out.mesh_vertex.push_back(v);
      }
      out.mesh.tri[3 * f + std::size_t(k)] = local[v];
    }
  }
}

}  // namespace

std::vector<RegionSurface> region_surfaces(const TetMesh& mesh, const TetAdjacency& adjacency,
                                           std::span<const std::int32_t> labels, const RegionSurfaceOptions& options,
                                           RegionSurfaceStats* stats) {
  const std::size_t nt = mesh.num_tets(), nv = mesh.num_points();
  if (labels.size() != nt)
    throw Error("region_surfaces: " + std::to_string(labels.size()) + " labels for " + std::to_string(nt) + " tets");
  if (adjacency.num_tets() != nt)
    throw Error("region_surfaces: adjacency of " + std::to_string(adjacency.num_tets()) + " tets for a mesh of " +
                std::to_string(nt));
  RegionSurfaceStats st;
  double clock = omp_get_wtime();
  const u32* tv = mesh.tet.data();
  const std::int32_t* nb = adjacency.neighbor.data();
  const std::int32_t* lab = labels.data();

  // ---- the surface faces, grouped by surface, ascending reference within a surface ----
  Selection sel = select_labels(labels, options);
  const std::size_t S = sel.labels.size();
  const std::int32_t* sot = sel.surface_of_tet.data();
  std::vector<u32> listed = compact_faces(nt, [&](std::size_t t, int i) {
    if (sot[t] < 0) return false;
    const std::int32_t n = nb[4 * t + std::size_t(i)];
    return n < 0 || lab[n] != lab[t];
  });
  const std::size_t F = listed.size();
  if (F >= (std::size_t(1) << 30))
    throw Error("region_surfaces: " + std::to_string(F) + " surface faces, more than the 2^30 - 1 supported");
  std::vector<std::size_t> soff(S + 1, 0);
  for (u32 r : listed) ++soff[std::size_t(sot[r / 4]) + 1];
  for (std::size_t s = 0; s < S; ++s) soff[s + 1] += soff[s];
  UninitVector<u32> faces(F);
  {
    std::vector<std::size_t> fill(soff.begin(), soff.end() - 1);
    for (u32 r : listed) faces[fill[std::size_t(sot[r / 4])]++] = r;  // stable: keeps reference order
  }
  std::vector<u32>().swap(listed);
  UninitVector<u32> face_pos(4 * nt);  // read only at surface faces
  const std::int64_t FF = std::int64_t(F);
#pragma omp parallel for schedule(static)
  for (std::int64_t p = 0; p < FF; ++p) face_pos[faces[std::size_t(p)]] = u32(p);
  st.seconds_faces = omp_get_wtime() - clock;
  clock = omp_get_wtime();

  // ---- step 1: glue each half-edge a -> b (a < b) to its twin across the wedge of R_L ----
  // Walks rotate about the edge (a, b): in a tet entered through its face {a, b, u}, leave
  // through the other face with a and b, the one opposite u.
  UninitVector<u32> twin(3 * F);
#pragma omp parallel for schedule(static)
  for (std::int64_t h = 0; h < 3 * FF; ++h) twin[std::size_t(h)] = kNone;
  const std::size_t max_steps = nt + 1;  // a tet ring visits each tet at most once
  std::atomic<bool> broken{false};       // a walk did not end: not a conforming tessellation
  std::size_t hull_faces = 0;
#pragma omp parallel for schedule(dynamic, 4096) reduction(+ : hull_faces)
  for (std::int64_t p = 0; p < FF; ++p) {
    const u32 r = faces[std::size_t(p)], t = r / 4;
    const int fi = int(r % 4);
    const std::int32_t L = lab[t];
    hull_faces += nb[r] < 0;
    const u32* c = tv + 4 * std::size_t(t);
    const u32 v[3] = {c[kTetFace[fi][0]], c[kTetFace[fi][1]], c[kTetFace[fi][2]]};
    for (int k = 0; k < 3; ++k) {
      const u32 a = v[k], b = v[(k + 1) % 3], third = v[(k + 2) % 3];
      if (a > b) continue;  // glued from its twin's side
      // Through R_L from face {a, b, third} of t to the face G leaving R_L.
      u32 tt = t, u = third;
      int iu = 0;
      std::int32_t across = -1;
      std::size_t steps = 0;
      for (;; ++steps) {
        const u32* cc = tv + 4 * std::size_t(tt);
        iu = corner_of(cc, u);
        across = nb[4 * std::size_t(tt) + std::size_t(iu)];
        const u32 w = fourth(cc, a, b, u);
        if (across < 0 || lab[across] != L || steps > max_steps) {
          u = w;  // G = {a, b, w}
          break;
        }
        tt = u32(across);
        u = w;
      }
      const u32* cg = tv + 4 * std::size_t(tt);
      int kg = -1;  // G traverses the edge b -> a unless a tet is inverted
      for (int q = 0; q < 3; ++q)
        if (cg[kTetFace[iu][q]] == b && cg[kTetFace[iu][(q + 1) % 3]] == a) kg = q;
      if (steps > max_steps || kg < 0) {
        broken = true;
        continue;
      }
      const u32 pg = face_pos[4 * tt + u32(iu)];
      twin[3 * std::size_t(p) + std::size_t(k)] = 3 * pg + u32(kg);
      twin[3 * std::size_t(pg) + std::size_t(kg)] = 3 * u32(p) + u32(k);
    }
  }
  if (!broken) {
#pragma omp parallel for schedule(static)
    for (std::int64_t h = 0; h < 3 * FF; ++h)
      if (twin[std::size_t(h)] == kNone) broken = true;
  }
  if (broken)
    throw Error("region_surfaces: the tets around an edge do not form a ring (mesh not a conforming, positively "
                "oriented tessellation)");
  st.hull_faces = hull_faces;

  // Umbrella successor: corner c = 3 p + k (vertex k of face p) -> the corner of the same
  // vertex in the face glued across the edge leaving it.
  auto next_corner = [&](u32 c) {
    const u32 h = twin[c];
    return h - h % 3 + (h % 3 + 1) % 3;
  };
  st.seconds_gluing = omp_get_wtime() - clock;
  clock = omp_get_wtime();

  // ---- step 2: one surface vertex per umbrella, numbered in order of first use ----
  UninitVector<u32> copy(3 * F);
#pragma omp parallel for schedule(static)
  for (std::int64_t h = 0; h < 3 * FF; ++h) copy[std::size_t(h)] = kNone;
  std::vector<RegionSurface> out(S);
  // Surfaces in parallel, each numbered sequentially; every thread has two stamp arrays over
  // the mesh vertices (stamp = surface index + 1, never cleared), so the threads used here
  // are capped to keep that scratch under 512 MiB.
  const int threads = int(std::max<std::size_t>(
      1, std::min({std::size_t(omp_get_max_threads()), S, (std::size_t(512) << 20) / (8 * std::max<std::size_t>(nv, 1))})));
  std::size_t copies = 0, split_vertices = 0, pinched_edges = 0, swaps = 0;
#pragma omp parallel num_threads(threads) reduction(+ : copies, split_vertices, pinched_edges, swaps)
  {
    std::vector<u32> seen(nv, 0), split(nv, 0);
    std::vector<std::pair<std::uint64_t, u32>> edge_keys;
#pragma omp for schedule(dynamic, 1)
    for (std::int64_t si = 0; si < std::int64_t(S); ++si) {
      const std::size_t s = std::size_t(si);
      RegionSurface& rs = out[s];
      rs.label = sel.labels[s];
      const u32 mark = u32(s + 1);
      for (std::size_t p = soff[s]; p < soff[s + 1]; ++p)
        for (int k = 0; k < 3; ++k) {
          const u32 c0 = u32(3 * p) + u32(k);
          if (copy[c0] != kNone) continue;
          const u32 r = faces[p];
          const u32 v = tv[4 * std::size_t(r / 4) + std::size_t(kTetFace[r % 4][k])];
          if (seen[v] == mark) {
            ++copies;
            if (split[v] != mark) split[v] = mark, ++split_vertices;
          }
          seen[v] = mark;
          const u32 id = u32(rs.mesh_vertex.size());
          rs.mesh_vertex.push_back(v);
          u32 x = c0;
          do {
            copy[x] = id;
            x = next_corner(x);
          } while (x != c0);
        }
      // Step 3, and the count of pinched edges: the half-edges a -> b (a < b) by mesh edge;
      // a run of several is a pinched edge, glued once per wedge of R_L. Two of its gluings
      // between the same two umbrellas are swapped, and the umbrellas this splits at a and
      // at b get new vertices (numbered after the others).
      edge_keys.clear();
      for (std::size_t p = soff[s]; p < soff[s + 1]; ++p)
        for (int k = 0; k < 3; ++k) {
          const u32 h = u32(3 * p) + u32(k);
          const u32 a = rs.mesh_vertex[copy[h]], b = rs.mesh_vertex[copy[h - h % 3 + (h % 3 + 1) % 3]];
          if (a < b) edge_keys.push_back({std::uint64_t(a) << 32 | b, h});
        }
      std::sort(edge_keys.begin(), edge_keys.end());
      auto b_corner = [](u32 h) { return h - h % 3 + (h % 3 + 1) % 3; };
      auto renumber = [&](u32 c0) {  // c0's umbrella becomes a new vertex
        const u32 id = u32(rs.mesh_vertex.size());
        const u32 v = rs.mesh_vertex[copy[c0]];
        rs.mesh_vertex.push_back(v);
        ++copies;
        if (split[v] != mark) split[v] = mark, ++split_vertices;
        u32 x = c0;
        do {
          copy[x] = id;
          x = next_corner(x);
        } while (x != c0);
      };
      for (std::size_t q = 0; q < edge_keys.size();) {
        std::size_t e = q + 1;
        while (e < edge_keys.size() && edge_keys[e].first == edge_keys[q].first) ++e;
        pinched_edges += e - q > 1;
        for (bool swapped = e - q > 1; swapped;) {
          swapped = false;
          for (std::size_t i = q; i < e && !swapped; ++i)
            for (std::size_t j = i + 1; j < e && !swapped; ++j) {
              const u32 hi = edge_keys[i].second, hj = edge_keys[j].second;
              if (copy[hi] != copy[hj] || copy[b_corner(hi)] != copy[b_corner(hj)]) continue;
              const u32 gi = twin[hi], gj = twin[hj];
              twin[hi] = gj, twin[gj] = hi;
              twin[hj] = gi, twin[gi] = hj;
              ++swaps;
              renumber(hj);
              renumber(b_corner(hj));
              swapped = true;
            }
        }
        q = e;
      }
      // the mesh
      const std::size_t b = soff[s], nf = soff[s + 1] - b;
      rs.mesh.points.resize(rs.mesh_vertex.size());
      for (std::size_t q = 0; q < rs.mesh_vertex.size(); ++q) rs.mesh.points.set(q, mesh.points[rs.mesh_vertex[q]]);
      rs.mesh.tri.resize(3 * nf);
      rs.mesh.face_label.resize(nf);
      rs.face_tet.resize(nf);
      for (std::size_t f = 0; f < nf; ++f) {
        const u32 r = faces[b + f];
        for (int k = 0; k < 3; ++k) rs.mesh.tri[3 * f + std::size_t(k)] = copy[3 * (b + f) + std::size_t(k)];
        rs.mesh.face_label[f] = nb[r] < 0 ? kHullLabel : lab[nb[r]];
        rs.face_tet[f] = r;
      }
    }
  }
  st.vertex_copies = copies;
  st.nonmanifold_vertices = split_vertices;
  st.nonmanifold_edges = pinched_edges;
  st.edge_swaps = swaps;
  st.seconds_vertices = omp_get_wtime() - clock;
  st.surfaces = S;
  st.faces = F;
  if (stats) *stats = st;
  return out;
}

std::vector<RegionSurface> region_surfaces(const TetMesh& mesh, const RegionSurfaceOptions& options,
                                           RegionSurfaceStats* stats) {
  if (mesh.region.size() != mesh.num_tets())
    throw Error("region_surfaces: the mesh has " + std::to_string(mesh.region.size()) + " region labels for " +
                std::to_string(mesh.num_tets()) + " tets");
  return region_surfaces(mesh, tet_adjacency(mesh), mesh.region, options, stats);
}

RegionSurface interface_surface(const TetMesh& mesh, const TetAdjacency& adjacency,
                                std::span<const std::int32_t> labels, std::int32_t a, std::int32_t b) {
  const std::size_t nt = mesh.num_tets();
  if (a == b) throw Error("interface_surface: both labels are " + std::to_string(a));
  if (labels.size() != nt || adjacency.num_tets() != nt)
    throw Error("interface_surface: " + std::to_string(labels.size()) + " labels and an adjacency of " +
                std::to_string(adjacency.num_tets()) + " tets for " + std::to_string(nt) + " tets");
  const std::int32_t* nb = adjacency.neighbor.data();
  std::vector<u32> refs = compact_faces(nt, [&](std::size_t t, int i) {
    const std::int32_t n = nb[4 * t + std::size_t(i)];
    return labels[t] == a && n >= 0 && labels[std::size_t(n)] == b;
  });
  RegionSurface rs;
  rs.label = a;
  weld(mesh, refs, rs);
  rs.mesh.points.resize(rs.mesh_vertex.size());
  for (std::size_t q = 0; q < rs.mesh_vertex.size(); ++q) rs.mesh.points.set(q, mesh.points[rs.mesh_vertex[q]]);
  rs.mesh.face_label.assign(refs.size(), b);
  rs.face_tet = std::move(refs);
  return rs;
}

LabelInterfacePoints label_interface_points(const TetMesh& mesh, const TetAdjacency& adjacency,
                                            std::span<const std::int32_t> labels) {
  const std::size_t T = mesh.num_tets(), V = mesh.num_points();
  if (labels.size() != T || adjacency.num_tets() != T)
    throw Error("label_interface_points: " + std::to_string(labels.size()) + " labels and " +
                std::to_string(adjacency.num_tets()) + " adjacency entries for " + std::to_string(T) + " tets");
  std::vector<Vec3> sum(V, Vec3{});
  std::vector<std::uint8_t> on(V, 0), several(V, 0);
  std::vector<std::pair<std::int32_t, std::int32_t>> pair(V);  // the first label pair at each vertex
  LabelInterfacePoints r;
  for (std::size_t t = 0; t < T; ++t)
    for (int i = 0; i < 4; ++i) {
      const std::int32_t u = adjacency(t, i);
      if (u < 0 || std::size_t(u) < t || labels[std::size_t(u)] == labels[t]) continue;  // each face once
      const std::uint32_t a = mesh.tet[4 * t + std::size_t(kTetFace[i][0])], b = mesh.tet[4 * t + std::size_t(kTetFace[i][1])],
                          c = mesh.tet[4 * t + std::size_t(kTetFace[i][2])];
      // Outward from t (positively oriented tets); towards the larger label.
      Vec3 n = cross(mesh.points[b] - mesh.points[a], mesh.points[c] - mesh.points[a]);
      if (labels[std::size_t(u)] < labels[t]) n = -n;
      const std::pair<std::int32_t, std::int32_t> lp = std::minmax(labels[t], labels[std::size_t(u)]);
      for (std::uint32_t v : {a, b, c}) {
        if (on[v] && pair[v] != lp) several[v] = 1;
        sum[v] += n, on[v] = 1, pair[v] = lp;
      }
      r.surface.faces.insert(r.surface.faces.end(), {a, b, c});
    }
  std::vector<std::uint32_t> point_of(V, 0);
  for (std::size_t v = 0; v < V; ++v) {
    if (!on[v]) continue;
    point_of[v] = std::uint32_t(r.vertex.size());
    r.vertex.push_back(std::uint32_t(v));
    r.surface.pinned.push_back(several[v]);
    r.points.position.push_back(mesh.points[v]);
    const double len = norm(sum[v]);
    r.points.normal.push_back(len > 0 ? sum[v] / len : Vec3{});
  }
  for (std::uint32_t& v : r.surface.faces) v = point_of[v];  // mesh vertex -> its point
  return r;
}

}  // namespace vseg
