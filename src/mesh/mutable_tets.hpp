// A tetrahedral mesh that can change: tets are removed and added by local operations (flips,
// edge removal) and vertices move (smoothing), as the mesh improvement of mesh/improve.hpp
// needs. Unlike `Triangulation` it keeps no Delaunay property: any conforming mesh of
// positively oriented tets (core/mesh.hpp) will do.
//
// Storage, flat: the coordinates xyz[3v + a]; the tets in slots, tet(t) its four vertex ids
// (a removed tet's slot is kept on a free list and reused by the next add); per vertex the
// slots of the tets holding it (vertex-to-tet incidence, a few dozen per vertex). Edges and
// faces are found through the incidence lists: the tets of edge (a, b) are those of a's list
// that hold b. Every operation is sequential and depends only on the mesh, so a run gives
// the same mesh every time.
#pragma once
#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "core/mesh.hpp"

namespace vseg {

class MutableTets {
 public:
  using Tet = std::array<std::uint32_t, 4>;
  static constexpr std::uint32_t kNone = 0xffffffffu;

  // Takes the points and tets of `mesh` (every tet positively oriented; not checked here).
  explicit MutableTets(const TetMesh& mesh);

  std::size_t num_vertices() const { return xyz.size() / 3; }
  std::size_t num_slots() const { return tets_.size(); }  // alive or free
  std::size_t num_tets() const { return tets_.size() - free_.size(); }
  bool alive(std::uint32_t t) const { return tets_[t][0] != kNone; }
  const Tet& tet(std::uint32_t t) const { return tets_[t]; }
  const double* point(std::uint32_t v) const { return xyz.data() + 3 * std::size_t(v); }
  const std::vector<std::uint32_t>& tets_of(std::uint32_t v) const { return incident_[v]; }

  std::uint32_t add_tet(const Tet& t, std::int32_t label = 0);
  // Per-tet labels (the input mesh's region, when it has one per tet): kept by every
  // operation, written back by to_tet_mesh. labelled() false: no labels (all 0).
  bool labelled() const { return labelled_; }
  std::int32_t label(std::uint32_t t) const { return labelled_ ? label_[t] : 0; }
  // A new vertex (in no tet yet); returns its id.
  std::uint32_t add_vertex(Vec3 p);
  void remove_tet(std::uint32_t t);

  // The ring of edge (a, b): the other two corners (c, d) of each tet around the edge,
  // ordered so that every (a, b, c, d) is positively oriented, chained c -> d. On return
  // ring_tets[i] has the other corners ring[i] and ring[i+1] (cyclically when the ring is
  // closed; an open ring, of an edge on the mesh hull, has one more vertex than tets, from
  // the first hull face's apex to the last's). False, with the outputs unspecified, when the
  // edge is not in the mesh or its tets do not form one chain.
  bool edge_ring(std::uint32_t a, std::uint32_t b, std::vector<std::uint32_t>& ring,
                 std::vector<std::uint32_t>& ring_tets, bool& closed) const;
  // The tets around up to three edges (a, b[0..nb-1]) from one scan of a's tets, as edge_ring
  // collects them; chain_ring(links, e, ...) then gives exactly what edge_ring(a, b[e], ...)
  // gives (the sliver removal looks at the six edges of a tet this way: three scans, not six).
  struct EdgeLinks {
    static constexpr int kMax = 64;  // tets around one edge (more: edge_ring fails)
    struct Link {
      std::uint32_t c, d, tet;  // (a, b, c, d) positively oriented
    };
    Link links[3][kMax];
    int count[3] = {0, 0, 0};
    bool overflow[3] = {false, false, false};
  };
  void edge_links(std::uint32_t a, const std::uint32_t* b, int nb, EdgeLinks& out) const;
  bool chain_ring(const EdgeLinks& links, int e, std::vector<std::uint32_t>& ring,
                  std::vector<std::uint32_t>& ring_tets, bool& closed) const;
  // Only closed rings (interior edges).
  bool edge_ring(std::uint32_t a, std::uint32_t b, std::vector<std::uint32_t>& ring,
                 std::vector<std::uint32_t>& ring_tets) const {
    bool closed = false;
    return edge_ring(a, b, ring, ring_tets, closed) && closed;
  }
  // The tet other than t holding the three corners of t other than corner k (the neighbour
  // across face k), or kNone on the hull.
  std::uint32_t neighbor(std::uint32_t t, int k) const;

  // The alive tets, in slot order, over the vertices some tet still holds (in id order; an
  // edge contraction leaves its removed vertex in no tet), with their labels as region when
  // labelled. kept, if given, receives for each output point its vertex id.
  TetMesh to_tet_mesh(std::vector<std::uint32_t>* kept = nullptr) const;

  std::vector<double> xyz;  // 3 #V, moved in place by the smoothing

 private:
  std::vector<Tet> tets_;
  std::vector<std::int32_t> label_;  // per slot, when labelled_
  bool labelled_ = false;
  std::vector<std::uint32_t> free_;
  std::vector<std::vector<std::uint32_t>> incident_;
};

}  // namespace vseg
