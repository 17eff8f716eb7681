// The tet face graph in the max-flow layout; see tet_graph.hpp.
#include "classify/tet_graph.hpp"

#include <string>

#include "core/error.hpp"

namespace vseg {

TetGraph tet_face_graph(const TetMesh& mesh, const TetAdjacency& adj, bool with_areas, bool with_faces) {
  const std::size_t T = mesh.num_tets();
  if (adj.num_tets() != T)
    throw Error("tet graph: the adjacency has " + std::to_string(adj.num_tets()) + " tets, the mesh " + std::to_string(T));
  if (T >= (std::size_t(1) << 31)) throw Error("tet graph: too many tets");
  const std::int32_t* nb = adj.neighbor.data();
  // Pass 1: edges (faces to a larger neighbour) and arcs (faces to any neighbour) per tet.
  UninitVector<std::uint32_t> ebase(T + 1), abase(T + 1);  // [0] set below
#pragma omp parallel for schedule(static)
  for (std::size_t t = 0; t < T; ++t) {
    std::uint32_t up = 0, deg = 0;
    for (int i = 0; i < 4; ++i) {
      const std::int32_t o = nb[4 * t + std::size_t(i)];
      up += o > std::int32_t(t);
      deg += o >= 0;
    }
    ebase[t + 1] = up;
    abase[t + 1] = deg;
  }
  ebase[0] = abase[0] = 0;
  for (std::size_t t = 0; t < T; ++t) {
    ebase[t + 1] += ebase[t];
    abase[t + 1] += abase[t];
  }
  const std::size_t E = ebase[T];
  if (2 * E != abase[T]) throw Error("tet graph: the face adjacency is not symmetric");
  if (2 * E >= (std::size_t(1) << 31)) throw Error("tet graph: too many faces");
  TetGraph g;
  cluster::PairedGraph& pg = g.graph;
  pg.n = std::uint32_t(T);
  pg.first = std::move(abase);
  pg.out.resize(2 * E);
  pg.head.resize(2 * E);
  if (with_areas) pg.w.resize(E), g.area.resize(E);
  if (with_faces) g.face.resize(E);
  const UninitVector<std::uint32_t>& abase_ = pg.first;
  bool asymmetric = false;
  // Pass 2.
#pragma omp parallel for schedule(static) reduction(|| : asymmetric)
  for (std::size_t t = 0; t < T; ++t) {
    std::uint32_t e = ebase[t], pos = abase_[t];
    for (int i = 0; i < 4; ++i) {
      const std::int32_t o = nb[4 * t + std::size_t(i)];
      if (o < 0) continue;
      if (o > std::int32_t(t)) {
        pg.head[2 * std::size_t(e)] = std::uint32_t(o);
        pg.head[2 * std::size_t(e) + 1] = std::uint32_t(t);
        pg.out[pos++] = 2 * e;
        if (with_faces) g.face[e] = std::uint32_t(4 * t + std::size_t(i));
        if (with_areas) {
          const std::uint32_t* c = &mesh.tet[4 * t];
          const Vec3 a = mesh.points[c[kTetFace[i][0]]], b = mesh.points[c[kTetFace[i][1]]],
                     d = mesh.points[c[kTetFace[i][2]]];
          g.area[e] = pg.w[e] = 0.5 * norm(cross(b - a, d - a));
        }
        ++e;
      } else {
        // The edge of the smaller neighbour o that is this face: rank of t among o's larger neighbours.
        std::uint32_t rank = 0;
        bool found = false;
        for (int j = 0; j < 4; ++j) {
          const std::int32_t x = nb[4 * std::size_t(o) + std::size_t(j)];
          if (x == std::int32_t(t)) {
            found = true;
            break;
          }
          rank += x > o;
        }
        asymmetric = asymmetric || !found;
        pg.out[pos++] = 2 * (ebase[std::size_t(o)] + rank) + 1;
      }
    }
  }
  if (asymmetric) throw Error("tet graph: the face adjacency is not symmetric");
  return g;
}

}  // namespace vseg
