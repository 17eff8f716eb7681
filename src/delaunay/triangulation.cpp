// Triangulation: construction (initial tet, batches), adjacency queries and TetMesh export.
// Insertion of one vertex is in insert.cpp, parallel rounds in parallel_insert.cpp,
// relocation in relocate.cpp, the canonical numbering in canonical.cpp.
#include "delaunay/triangulation.hpp"

#include <algorithm>
#include <array>
#include <cmath>

#include <omp.h>

#include "core/error.hpp"
#include "core/report.hpp"
#include "delaunay/predicates.hpp"
#include "delaunay/spatial_sort.hpp"
#include "delaunay/walk.hpp"

namespace vseg {

Triangulation::Triangulation(const Points& points) { insert_points(points); }

std::vector<Duplicate> Triangulation::insert_points(const Points& batch) {
  if (batch.y.size() != batch.x.size() || batch.z.size() != batch.x.size())
    throw Error("delaunay: insert_points: the x, y and z arrays differ in length");
  return insert_batch(PointView{batch.x.data(), batch.y.data(), batch.z.data(), 1}, batch.size(), nullptr);
}

std::vector<Duplicate> Triangulation::insert_points(const std::vector<double>& batch_xyz) {
  if (batch_xyz.size() % 3 != 0) throw Error("delaunay: insert_points: coordinate count is not a multiple of 3");
  return insert_batch(PointView::packed(batch_xyz.data()), batch_xyz.size() / 3, nullptr);
}

std::vector<Duplicate> Triangulation::insert_batch(const PointView& batch, std::size_t n, const std::uint32_t* ids_in) {
  const std::size_t first = num_vertices();
  if (first + n >= std::size_t(DEAD)) throw Error("delaunay: too many vertices for 32-bit ids");
  for (std::size_t i = 0; i < n; ++i)
    for (int c = 0; c < 3; ++c)
      if (!coordinate_in_exact_range(batch(i, c)))
        throw Error("delaunay: insert_points: coordinate " + std::to_string(c) + " of point " + std::to_string(i) +
                    " (" + std::to_string(batch(i, c)) + ") is outside the exact range (0 or 2^-100 <= |c| <= 2^100)");
  const double t0 = wall_seconds();
  // Vertex ids in insertion order: sort the batch, then store it in that order.
  std::vector<VertexId> order(n);
  for (std::size_t i = 0; i < n; ++i) order[i] = VertexId(i);
  SpatialSortOptions sort_options;
  sort_options.threads = resolved_threads();
  BrioRounds rounds;  // twins in batch indices; ranks: the input ids (increasing with the index without ids_in)
  brio_sort(batch, order, sort_options, &rounds, ids_in);
  const std::uint32_t input_base = std::uint32_t(vertex_of_input.size());
  xyz.resize(3 * (first + n));
  input_id.resize(first + n);
  vertex_tet.resize(first + n, NO_TET);
  vertex_local.resize(first + n, 0xff);
  if (!ids_in) vertex_of_input.resize(input_base + n);
  const int threads = resolved_threads();
  const std::int64_t nk = std::int64_t(n);
#pragma omp parallel for schedule(static) num_threads(threads) if (threads > 1 && n >= 65536)
  for (std::int64_t ks = 0; ks < nk; ++ks) {  // order is a permutation: distinct writes
    const std::size_t k = std::size_t(ks);
    const std::size_t v = first + k, i = order[k];
    for (int c = 0; c < 3; ++c) xyz[3 * v + c] = batch(i, c);
    if (ids_in) {
      input_id[v] = ids_in[i];
    } else {
      input_id[v] = input_base + std::uint32_t(i);
      vertex_of_input[input_base + i] = VertexId(v);
    }
  }
  // Expected size: about 6.75 tets per vertex for uniform points, plus the hull. Reserved
  // pages that are never written cost no memory, so reserve generously and avoid the
  // transient 2x copy of vector growth.
  const std::size_t expect = std::size_t(7.5 * double(first + n)) + 1024;
  if (tet_v.capacity() < 4 * expect) {
    tet_v.reserve(4 * expect);
    tet_adj.reserve(4 * expect);
    stamp.reserve(expect);
  }
  std::vector<VertexId> ids;
  if (num_slots() == 0) {
    // No triangulation yet: earlier points that could not form a tet join this batch.
    for (std::size_t v = 0; v < first; ++v)
      if (vertex_tet[v] == NO_TET) ids.push_back(VertexId(v));
    duplicates_.clear();
  }
  const std::size_t joined = ids.size();
  for (std::size_t k = 0; k < n; ++k) ids.push_back(VertexId(first + k));
  if (joined > 0) {  // earlier points go first, as a round of their own; look for twins again
    for (std::size_t& e : rounds.ends) e += joined;
    rounds.ends.insert(rounds.ends.begin(), joined);
    rounds.twins = exact_duplicates(PointView::packed(xyz.data()), ids.data(), ids.size(), input_id.data(),
                                    resolved_threads());
  } else if (!rounds.twins.empty()) {  // batch indices -> vertex ids
    std::vector<VertexId> vertex_of(n);
    for (std::size_t k = 0; k < n; ++k) vertex_of[order[k]] = VertexId(first + k);
    for (auto& [p, r] : rounds.twins) p = vertex_of[p], r = vertex_of[r];
    std::sort(rounds.twins.begin(), rounds.twins.end());
  }
  times.sort += wall_seconds() - t0;
  std::vector<Duplicate> dups;
  insert_ids(ids, rounds, dups);
  for (Duplicate& d : dups) {
    d.input = input_id[d.vertex];
    if (!ids_in) vertex_of_input[d.input] = d.existing;
  }
  duplicates_.insert(duplicates_.end(), dups.begin(), dups.end());
  return dups;
}

void Triangulation::set_threads(int threads, bool reproducible) {
  threads_ = threads;
  reproducible_ = reproducible;
}

int Triangulation::resolved_threads() const {
  return std::max(1, std::min(threads_ > 0 ? threads_ : omp_get_max_threads(), 64));
}

// Inserts ids in order. The order is BRIO rounds (spatial_sort.hpp; rounds.ends); with
// several threads each large round is inserted by insert_round_parallel, the small early
// ones sequentially.
void Triangulation::insert_ids(std::vector<VertexId>& ids, const BrioRounds& rounds, std::vector<Duplicate>& dups) {
  if (ids.empty()) return;
  const int nthreads = resolved_threads();
  // Exact duplicates inside ids (rounds.twins) are set aside first: of each group of equal
  // points the one with the smallest input id is inserted (whatever the insertion order,
  // so the result does not depend on it or on the thread count), the others are marked
  // like inserted corners so that no thread inserts them.
  constexpr TetId kSetAside = NO_TET - 1;
  const Twins& twins = rounds.twins;
  for (const auto& [v, rep] : twins) vertex_tet[v] = kSetAside;
  const double w0 = wall_seconds();
  if (num_slots() == 0 && !build_initial_tet(ids)) {
    for (const auto& [v, rep] : twins) vertex_tet[v] = NO_TET;
    throw Error("delaunay: the " + std::to_string(num_vertices()) +
                " points are coplanar (or fewer than 4 distinct): no 3-D triangulation");
  }
  for (const auto& [v, rep] : twins) vertex_tet[v] = kSetAside;  // clear_tets() forgot them
  auto reset = [](Inserter& w) {
    w.cycles[0] = w.cycles[1] = w.cycles[2] = 0;
    w.walk_steps = w.cavity_tets = w.inserted = w.large_cavities = 0;
  };
  reset(seq_);
  for (Inserter& w : workers_) reset(w);
  constexpr std::size_t kParallelRound = 16384;  // smaller rounds: not worth the set-up
  std::size_t begin = 0;
  for (std::size_t end : rounds.ends) {
    if (nthreads > 1 && end - begin >= kParallelRound && begin >= 4096) {
      insert_round_parallel(ids.data() + begin, end - begin, nthreads, dups);
    } else {
      for (std::size_t k = begin; k < end; ++k) {
        const VertexId v = ids[k];
        if (vertex_tet[v] == NO_TET) insert_one(v, dups);  // (else a corner of the initial tet)
      }
    }
    begin = end;
  }
  for (const auto& [v, rep] : twins) vertex_tet[v] = NO_TET;
  update_vertex_tets();
  if (!twins.empty()) {
    // rep may itself duplicate a vertex of an earlier batch: then report that vertex.
    std::vector<std::pair<VertexId, VertexId>> older;
    for (const Duplicate& d : dups) older.emplace_back(d.vertex, d.existing);
    std::sort(older.begin(), older.end());
    for (const auto& [v, rep] : twins) {
      VertexId existing = rep;
      if (vertex_tet[rep] == NO_TET) {
        auto it = std::lower_bound(older.begin(), older.end(), std::make_pair(rep, VertexId(0)));
        if (it != older.end() && it->first == rep) existing = it->second;
      }
      dups.push_back({0, v, existing});
    }
  }
  double cycles[3] = {0, 0, 0};
  auto gather = [&](const Inserter& w) {
    for (int i = 0; i < 3; ++i) cycles[i] += double(w.cycles[i]);
    times.walk_steps += w.walk_steps;
    times.cavity_tets += w.cavity_tets;
    times.inserted += w.inserted;
    times.large_cavities += w.large_cavities;
  };
  gather(seq_);
  for (const Inserter& w : workers_) gather(w);
  const double wall = wall_seconds() - w0;
  const double total = cycles[0] + cycles[1] + cycles[2];
  if (total > 0) {
    times.locate += wall * cycles[0] / total;
    times.cavity += wall * cycles[1] / total;
    times.fill += wall * cycles[2] / total;
  }
  if (reproducible_) {
    const double c0 = wall_seconds();
    canonicalize();
    times.canonical += wall_seconds() - c0;
  }
}

void Triangulation::update_vertex_tets() {
  for (TetId t = 0; t < num_slots(); ++t) {
    if (!is_live(t)) continue;
    for (int k = 0; k < 4; ++k) {
      const VertexId u = tet_v[4 * std::size_t(t) + k];
      if (u != GHOST) vertex_tet[u] = t;
    }
  }
}

void Triangulation::clear_tets() {
  tet_v.clear();
  tet_adj.clear();
  stamp.clear();
  free_tets.clear();
  std::fill(vertex_tet.begin(), vertex_tet.end(), NO_TET);
  seq_.stamp_base = 0;
  seq_.last_tet = NO_TET;
}

// Finds the first four affinely independent points in insertion order and builds the tet
// (a, b, c, d), orient3d > 0, closed by four ghost tets on its outward faces.
bool Triangulation::build_initial_tet(std::vector<VertexId>& all) {
  std::vector<VertexId> ids;  // without the points set aside as duplicates
  for (VertexId v : all)
    if (vertex_tet[v] == NO_TET) ids.push_back(v);
  const std::size_t n = ids.size();
  if (n == 0) return false;
  std::size_t k1 = 1, k2, k3;
  const double* a = point(ids[0]);
  auto same = [](const double* p, const double* q) { return p[0] == q[0] && p[1] == q[1] && p[2] == q[2]; };
  while (k1 < n && same(point(ids[k1]), a)) ++k1;
  if (k1 >= n) return false;
  for (k2 = k1 + 1; k2 < n && collinear_exact(a, point(ids[k1]), point(ids[k2])); ++k2) {
  }
  if (k2 >= n) return false;
  double o = 0;
  for (k3 = k2 + 1; k3 < n; ++k3) {
    o = orient3d(a, point(ids[k1]), point(ids[k2]), point(ids[k3]));
    if (o != 0) break;
  }
  if (k3 >= n) return false;
  std::array<VertexId, 4> v = {ids[0], ids[k1], ids[k2], ids[k3]};
  if (o < 0) std::swap(v[1], v[2]);
  clear_tets();
  // Outward faces of a positive tet, counter-clockwise seen from outside (face f omits v_f).
  static const int face[4][3] = {{1, 2, 3}, {0, 3, 2}, {0, 1, 3}, {0, 2, 1}};
  for (int t = 0; t < 5; ++t) new_tet();
  for (int i = 0; i < 4; ++i) tet_v[i] = v[i];
  for (int f = 0; f < 4; ++f) {
    const TetId g = TetId(1 + f);
    for (int i = 0; i < 3; ++i) tet_v[4 * g + i] = v[face[f][i]];
    tet_v[4 * g + 3] = GHOST;
  }
  // Link the five tets by matching the vertex sets of their faces (25 pairs, once).
  for (TetId t = 0; t < 5; ++t)
    for (std::uint32_t f = 0; f < 4; ++f) {
      std::array<VertexId, 3> key{};
      for (std::uint32_t k = 0, m = 0; k < 4; ++k)
        if (k != f) key[m++] = tet_v[4 * t + k];
      std::sort(key.begin(), key.end());
      for (TetId u = 0; u < 5; ++u) {
        if (u == t) continue;
        for (std::uint32_t g = 0; g < 4; ++g) {
          std::array<VertexId, 3> other{};
          for (std::uint32_t k = 0, m = 0; k < 4; ++k)
            if (k != g) other[m++] = tet_v[4 * u + k];
          std::sort(other.begin(), other.end());
          if (other == key) tet_adj[4 * t + f] = 4 * u + g;
        }
      }
    }
  for (VertexId x : v) vertex_tet[x] = 0;
  seq_.last_tet = 0;
  return true;
}

TetId Triangulation::live_finite_tet(TetId hint) const {
  if (hint != NO_TET && hint < num_slots() && is_live(hint)) {
    if (!is_ghost(hint)) return hint;
    return tet_adj[4 * std::size_t(hint) + 3] >> 2;
  }
  for (TetId t = 0; t < num_slots(); ++t)
    if (is_live(t) && !is_ghost(t)) return t;
  return NO_TET;
}

std::size_t Triangulation::num_inserted() const {
  std::size_t n = 0;
  for (TetId t : vertex_tet) n += t != NO_TET;
  return n;
}

std::size_t Triangulation::num_tets() const {
  std::size_t n = 0;
  for (TetId t = 0; t < num_slots(); ++t) n += is_live(t) && !is_ghost(t);
  return n;
}

std::size_t Triangulation::num_ghost_tets() const {
  std::size_t n = 0;
  for (TetId t = 0; t < num_slots(); ++t) n += is_live(t) && is_ghost(t);
  return n;
}

// Breadth-first search over the tets around v, crossing only faces that contain v.
void Triangulation::incident_tets(VertexId v, std::vector<TetId>& out) const {
  out.clear();
  if (v >= vertex_tet.size() || vertex_tet[v] == NO_TET) return;
  out.push_back(vertex_tet[v]);
  for (std::size_t i = 0; i < out.size(); ++i) {
    const TetId t = out[i];
    for (std::uint32_t f = 0; f < 4; ++f) {
      if (tet_v[4 * std::size_t(t) + f] == v) continue;  // the face opposite v
      const TetId n = tet_adj[4 * std::size_t(t) + f] >> 2;
      if (std::find(out.begin(), out.end(), n) == out.end()) out.push_back(n);
    }
  }
}

std::vector<TetId> Triangulation::incident_tets(VertexId v) const {
  std::vector<TetId> out;
  incident_tets(v, out);
  return out;
}

std::vector<VertexId> Triangulation::vertex_ring(VertexId v) const {
  std::vector<TetId> tets;
  incident_tets(v, tets);
  std::vector<VertexId> ring;
  for (TetId t : tets)
    for (int k = 0; k < 4; ++k) {
      const VertexId u = tet_v[4 * std::size_t(t) + k];
      if (u != v && u != GHOST) ring.push_back(u);
    }
  std::sort(ring.begin(), ring.end());
  ring.erase(std::unique(ring.begin(), ring.end()), ring.end());
  return ring;
}

std::vector<std::pair<VertexId, VertexId>> Triangulation::edges() const {
  // Every finite tet lists its 6 edges under their smaller vertex (counting pass, then a
  // fill pass: a CSR of candidate partners per vertex, each edge once per tet around it);
  // then each vertex's short list is sorted and deduplicated, and the lists are
  // concatenated in vertex order: the edges sorted by (a, b).
  static constexpr int kEdge[6][2] = {{0, 1}, {0, 2}, {0, 3}, {1, 2}, {1, 3}, {2, 3}};
  const std::size_t nv = num_vertices(), ns = num_slots();
  std::vector<std::uint64_t> begin(nv + 1, 0);
  for (std::size_t t = 0; t < ns; ++t) {
    const VertexId* v = &tet_v[4 * t];
    if (v[0] == DEAD || v[3] == GHOST) continue;
    for (const auto& e : kEdge) ++begin[std::min(v[e[0]], v[e[1]]) + 1];
  }
  for (std::size_t i = 0; i < nv; ++i) begin[i + 1] += begin[i];
  std::vector<VertexId> partner(begin[nv]);
  std::vector<std::uint64_t> next(begin.begin(), begin.end() - 1);
  for (std::size_t t = 0; t < ns; ++t) {
    const VertexId* v = &tet_v[4 * t];
    if (v[0] == DEAD || v[3] == GHOST) continue;
    for (const auto& e : kEdge) {
      const VertexId a = v[e[0]], b = v[e[1]];
      partner[next[std::min(a, b)]++] = std::max(a, b);
    }
  }
  // Per vertex: sort and unique in place; count[v] = its distinct partners.
  std::vector<std::uint64_t> count(nv + 1, 0);
#pragma omp parallel for schedule(dynamic, 1024) if (nv >= 65536)
  for (std::size_t v = 0; v < nv; ++v) {
    VertexId* lo = partner.data() + begin[v];
    VertexId* hi = partner.data() + begin[v + 1];
    std::sort(lo, hi);
    count[v + 1] = std::uint64_t(std::unique(lo, hi) - lo);
  }
  for (std::size_t i = 0; i < nv; ++i) count[i + 1] += count[i];
  std::vector<std::pair<VertexId, VertexId>> out(count[nv]);
#pragma omp parallel for schedule(static) if (nv >= 65536)
  for (std::size_t v = 0; v < nv; ++v)
    for (std::uint64_t k = 0; k < count[v + 1] - count[v]; ++k)
      out[count[v] + k] = {VertexId(v), partner[begin[v] + k]};
  return out;
}

std::vector<VertexId> Triangulation::hull_faces() const {
  std::vector<VertexId> out;
  for (TetId t = 0; t < num_slots(); ++t)
    if (is_live(t) && is_ghost(t))
      for (int k = 0; k < 3; ++k) out.push_back(tet_v[4 * std::size_t(t) + k]);
  return out;
}

TetMesh Triangulation::to_tet_mesh(std::vector<VertexId>* vertex_of_point) const {
  TetMesh mesh;
  std::vector<std::uint32_t> index(num_vertices(), ~0u);
  if (vertex_of_point) vertex_of_point->clear();
  std::uint32_t n = 0;
  for (VertexId v = 0; v < num_vertices(); ++v) {
    if (vertex_tet[v] == NO_TET) continue;
    index[v] = n++;
    mesh.points.push_back({xyz[3 * std::size_t(v)], xyz[3 * std::size_t(v) + 1], xyz[3 * std::size_t(v) + 2]});
    if (vertex_of_point) vertex_of_point->push_back(v);
  }
  mesh.tet.reserve(4 * num_tets());
  for (TetId t = 0; t < num_slots(); ++t)
    if (is_live(t) && !is_ghost(t))
      for (int k = 0; k < 4; ++k) mesh.tet.push_back(index[tet_v[4 * std::size_t(t) + k]]);
  return mesh;
}

// ---- preview of an insertion ----------------------------------------------------------

namespace {
// kFace[f] of insert.cpp: face f's corners in the order that makes (x, y, z, f) an even
// permutation of (0, 1, 2, 3), so (x, y, z, p) keeps the tet's orientation.
constexpr std::uint8_t kPreviewFace[4][3] = {{1, 3, 2}, {0, 2, 3}, {0, 3, 1}, {0, 1, 2}};

// The visited set of the preview: open addressing on (t + 1) << 1 | in, linear probing;
// 0 is an empty slot.
struct SeenSet {
  std::vector<std::uint64_t>& slots;
  std::size_t used = 0;
  explicit SeenSet(std::vector<std::uint64_t>& s) : slots(s) {
    if (slots.size() < 256) slots.assign(256, 0);
    else std::fill(slots.begin(), slots.end(), 0);
  }
  static std::size_t hash(TetId t) { return std::size_t((std::uint64_t(t) * 0x9e3779b97f4a7c15ull) >> 32); }
  // 0: not seen, 1: seen outside, 2: seen in the cavity.
  int find(TetId t) const {
    const std::size_t mask = slots.size() - 1;
    for (std::size_t i = hash(t) & mask;; i = (i + 1) & mask) {
      const std::uint64_t e = slots[i];
      if (e == 0) return 0;
      if ((e >> 1) == std::uint64_t(t) + 1) return 1 + int(e & 1);
    }
  }
  void put(TetId t, bool in) {
    if (2 * (used + 1) > slots.size()) grow();
    const std::size_t mask = slots.size() - 1;
    std::size_t i = hash(t) & mask;
    while (slots[i] != 0) i = (i + 1) & mask;
    slots[i] = ((std::uint64_t(t) + 1) << 1) | std::uint64_t(in);
    ++used;
  }
  void grow() {
    std::vector<std::uint64_t> old(2 * slots.size(), 0);
    old.swap(slots);
    used = 0;
    for (std::uint64_t e : old)
      if (e != 0) put(TetId((e >> 1) - 1), (e & 1) != 0);
  }
};
}  // namespace

TetId Triangulation::locate(const double* p, TetId hint) const {
  TetId t = (hint != NO_TET && hint < num_slots() && is_live(hint)) ? hint : live_finite_tet(NO_TET);
  if (t == NO_TET) return NO_TET;
  if (is_ghost(t)) t = tet_adj[4 * std::size_t(t) + 3] >> 2;
  // The visibility walk of locate_point, its random first face from a generator of its own
  // (the same answer whatever the seed: the tet whose closure holds p).
  std::uint32_t rng = 0x9e3779b9u, entry = 4;
  for (;;) {
    const FaceRef next = detail::walk_step(*this, t, entry, p, rng);
    if (next == ~FaceRef(0)) break;
    t = next >> 2;
    entry = next & 3u;
    if (is_ghost(t)) break;
  }
  return t;
}

bool Triangulation::preview_insertion(const double* p, CavityPreview& out, TetId hint) const {
  out.faces.clear();
  out.tets.clear();
  out.existing = GHOST;
  for (int c = 0; c < 3; ++c)
    if (!coordinate_in_exact_range(p[c]))
      throw Error("delaunay: preview_insertion: coordinate " + std::to_string(c) + " (" + std::to_string(p[c]) +
                  ") is outside the exact range (0 or 2^-100 <= |c| <= 2^100)");
  TetId t = locate(p, hint);
  if (t == NO_TET) throw Error("delaunay: preview_insertion: the triangulation has no tet");
  // p's place in the perturbation order: after every existing vertex, as for a new batch
  // (only the order of the ids matters, and ids stay below DEAD).
  constexpr std::uint32_t kNewId = ~std::uint32_t(0);
  auto conflict_p = [&](TetId u) {
    const VertexId* tv = &tet_v[4 * std::size_t(u)];
    if (tv[3] == GHOST) {  // the rule of Triangulation::conflict (insert.cpp)
      const double o = orient3d(point(tv[0]), point(tv[1]), point(tv[2]), p);
      if (o != 0) return o > 0;
      u = tet_adj[4 * std::size_t(u) + 3] >> 2;
      tv = &tet_v[4 * std::size_t(u)];
    }
    return insphere_sos(point(tv[0]), point(tv[1]), point(tv[2]), point(tv[3]), p, sos(tv[0]), sos(tv[1]),
                        sos(tv[2]), sos(tv[3]), kNewId) > 0;
  };
  // A duplicate is a corner of the closed tet holding p (insert_vertex's test).
  if (!is_ghost(t))
    for (int k = 0; k < 4; ++k) {
      const VertexId c = tet_v[4 * std::size_t(t) + k];
      const double* q = point(c);
      if (q[0] == p[0] && q[1] == p[1] && q[2] == p[2]) {
        out.existing = c;
        return false;
      }
    }
  // 2. The breadth-first search of find_cavity, from the tet holding p (in conflict).
  SeenSet seen(out.seen);
  auto& queue = out.queue;
  queue.clear();
  seen.put(t, true);
  queue.push_back(t);
  for (std::size_t i = 0; i < queue.size(); ++i) {
    const TetId u = queue[i];
    for (std::uint32_t f = 0; f < 4; ++f) {
      const TetId n = tet_adj[4 * std::size_t(u) + f] >> 2;
      int state = seen.find(n);
      if (state == 0) {
        const bool in = conflict_p(n);
        seen.put(n, in);
        if (in) queue.push_back(n);
        state = in ? 2 : 1;
      }
      if (state == 2) continue;
      const VertexId* tv = &tet_v[4 * std::size_t(u)];
      const std::uint8_t* c = kPreviewFace[f];
      std::array<VertexId, 3> face = {tv[c[0]], tv[c[1]], tv[c[2]]};
      const int m = face[1] < face[0] ? (face[2] < face[1] ? 2 : 1) : (face[2] < face[0] ? 2 : 0);
      std::rotate(face.begin(), face.begin() + m, face.end());
      out.faces.push_back(face);
    }
  }
  out.tets.assign(queue.begin(), queue.end());
  std::sort(out.tets.begin(), out.tets.end());
  std::sort(out.faces.begin(), out.faces.end());
  return true;
}

}  // namespace vseg
