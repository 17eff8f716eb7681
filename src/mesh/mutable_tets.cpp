#include "mesh/mutable_tets.hpp"

#include <algorithm>

namespace vseg {

MutableTets::MutableTets(const TetMesh& mesh) {
  const std::size_t nv = mesh.num_points();
  xyz.resize(3 * nv);
  for (std::size_t v = 0; v < nv; ++v) {
    xyz[3 * v] = mesh.points.x[v];
    xyz[3 * v + 1] = mesh.points.y[v];
    xyz[3 * v + 2] = mesh.points.z[v];
  }
  incident_.resize(nv);
  const std::size_t nt = mesh.num_tets();
  tets_.reserve(nt + nt / 8);
  labelled_ = nt > 0 && mesh.region.size() == nt;
  if (labelled_) label_.reserve(nt + nt / 8);
  for (std::size_t t = 0; t < nt; ++t)
    add_tet({mesh.tet[4 * t], mesh.tet[4 * t + 1], mesh.tet[4 * t + 2], mesh.tet[4 * t + 3]},
            labelled_ ? mesh.region[t] : 0);
}

std::uint32_t MutableTets::add_tet(const Tet& t, std::int32_t label) {
  std::uint32_t slot;
  if (!free_.empty()) {
    slot = free_.back();
    free_.pop_back();
    tets_[slot] = t;
    if (labelled_) label_[slot] = label;
  } else {
    slot = std::uint32_t(tets_.size());
    tets_.push_back(t);
    if (labelled_) label_.push_back(label);
  }
  for (std::uint32_t v : t) incident_[v].push_back(slot);
  return slot;
}

std::uint32_t MutableTets::add_vertex(Vec3 p) {
  xyz.push_back(p.x), xyz.push_back(p.y), xyz.push_back(p.z);
  incident_.emplace_back();
  return std::uint32_t(incident_.size() - 1);
}

void MutableTets::remove_tet(std::uint32_t t) {
  for (std::uint32_t v : tets_[t]) {
    std::vector<std::uint32_t>& list = incident_[v];
    auto it = std::find(list.begin(), list.end(), t);
    *it = list.back();
    list.pop_back();
  }
  tets_[t] = {kNone, kNone, kNone, kNone};
  free_.push_back(t);
}

void MutableTets::edge_links(std::uint32_t a, const std::uint32_t* b, int nb, EdgeLinks& out) const {
  for (int e = 0; e < nb; ++e) out.count[e] = 0, out.overflow[e] = false;
  for (std::uint32_t t : incident_[a]) {
    const Tet& q = tets_[t];
    int ia = -1;
    for (int i = 0; i < 4; ++i)
      if (q[std::size_t(i)] == a) ia = i;
    for (int e = 0; e < nb; ++e) {
      int ib = -1;
      for (int i = 0; i < 4; ++i)
        if (q[std::size_t(i)] == b[e]) ib = i;
      if (ib < 0) continue;
      if (out.count[e] == EdgeLinks::kMax) {
        out.overflow[e] = true;
        continue;
      }
      int rest[2], r = 0;
      for (int i = 0; i < 4; ++i)
        if (i != ia && i != ib) rest[r++] = i;
      // (ia, ib, rest0, rest1) is an even permutation of (0, 1, 2, 3) iff (a, b, c, d) keeps
      // the tet's orientation; count inversions.
      const int perm[4] = {ia, ib, rest[0], rest[1]};
      int inversions = 0;
      for (int i = 0; i < 4; ++i)
        for (int j = i + 1; j < 4; ++j) inversions += perm[i] > perm[j];
      EdgeLinks::Link l{q[std::size_t(rest[0])], q[std::size_t(rest[1])], t};
      if (inversions & 1) std::swap(l.c, l.d);
      out.links[e][out.count[e]++] = l;
    }
  }
}

bool MutableTets::chain_ring(const EdgeLinks& in, int e, std::vector<std::uint32_t>& ring,
                             std::vector<std::uint32_t>& ring_tets, bool& closed) const {
  const EdgeLinks::Link* links = in.links[e];
  const int n = in.count[e];
  if (in.overflow[e] || n < 1) return false;
  ring.clear();
  ring_tets.clear();
  // An open ring starts at the link whose c ends no other link; a closed one at links[0].
  int first = 0;
  closed = true;
  for (int i = 0; i < n && closed; ++i) {
    bool ends_one = false;
    for (int j = 0; j < n; ++j) ends_one = ends_one || links[j].d == links[i].c;
    if (!ends_one) first = i, closed = false;
  }
  if (closed && n < 3) return false;
  const std::uint32_t start = links[first].c;
  std::uint32_t at = start;
  for (int step = 0; step < n; ++step) {
    int found = -1;
    for (int i = 0; i < n; ++i)
      if (links[i].c == at) {
        if (found >= 0) return false;  // two links from one vertex: not a simple ring
        found = i;
      }
    if (found < 0) return false;  // a second gap: not one chain
    ring.push_back(at);
    ring_tets.push_back(links[found].tet);
    at = links[found].d;
    if (at == start) return closed && step + 1 == n;
  }
  if (closed) return false;
  ring.push_back(at);  // the open ring's last vertex
  return true;
}

bool MutableTets::edge_ring(std::uint32_t a, std::uint32_t b, std::vector<std::uint32_t>& ring,
                            std::vector<std::uint32_t>& ring_tets, bool& closed) const {
  EdgeLinks links;
  edge_links(a, &b, 1, links);
  return chain_ring(links, 0, ring, ring_tets, closed);
}

std::uint32_t MutableTets::neighbor(std::uint32_t t, int k) const {
  const Tet& q = tets_[t];
  std::uint32_t f[3];
  int m = 0;
  for (int i = 0; i < 4; ++i)
    if (i != k) f[m++] = q[std::size_t(i)];
  for (std::uint32_t u : incident_[f[0]]) {
    if (u == t) continue;
    const Tet& r = tets_[u];
    int hits = 0;
    for (std::uint32_t v : r) hits += (v == f[1]) + (v == f[2]);
    if (hits == 2) return u;
  }
  return kNone;
}

TetMesh MutableTets::to_tet_mesh(std::vector<std::uint32_t>* kept) const {
  TetMesh m;
  const std::size_t nv = num_vertices();
  if (kept) kept->clear();
  std::vector<std::uint32_t> id(nv, kNone);
  std::uint32_t n = 0;
  for (std::size_t v = 0; v < nv; ++v) {
    if (incident_[v].empty()) continue;
    id[v] = n++;
    m.points.push_back({xyz[3 * v], xyz[3 * v + 1], xyz[3 * v + 2]});
    if (kept) kept->push_back(std::uint32_t(v));
  }
  m.tet.reserve(4 * num_tets());
  for (std::size_t t = 0; t < tets_.size(); ++t)
    if (tets_[t][0] != kNone) {
      for (std::uint32_t v : tets_[t]) m.tet.push_back(id[v]);
      if (labelled_) m.region.push_back(label_[t]);
    }
  return m;
}

}  // namespace vseg
