// Triangulation: the 3-D Delaunay triangulation of a point set, over flat arrays.
//
// Layout (docs/tet_mesh.md has the pictures):
//   xyz[3v + 0..2]     #V vertex coordinates (mm), packed per vertex: every predicate reads
//                      all three coordinates of a vertex together, so one cache line serves
//                      a vertex instead of three (STYLE: "SoA is not dogma").
//   tet_v[4t + i]      #T slots x 4 vertex ids. A finite tet is positively oriented:
//                      orient3d(v0, v1, v2, v3) > 0. The ghost vertex GHOST closes the
//                      convex hull: every hull triangle (a, b, c), counter-clockwise seen from
//                      outside, is face 3 of a ghost tet (a, b, c, GHOST); GHOST is always
//                      at corner 3. A free slot has tet_v[4t] == DEAD.
//   tet_adj[4t + f]    FaceRef 4t' + f' of the same triangle seen from the neighbour t'
//                      (face f is the triangle opposite corner f), so the neighbour's
//                      opposite corner is known without search: tet_adj[tet_adj[r]] == r.
//   stamp[t]           cavity marks; an insertion uses two fresh values, so marks are never
//                      cleared (stamp == base: in the cavity, base + 1: tested, outside).
//   vertex_tet[v]      one live tet incident to v; NO_TET if v is not in the triangulation
//                      (a duplicate, or not inserted yet). Rebuilt in one pass at the end
//                      of every batch (O(#T)), not maintained point by point.
//   free_tets          slots freed by cavities that shrank, reused first.
//   input_id[v]        the index of vertex v in the caller's input (all batches concatenated);
//   vertex_of_input[i] the vertex holding input point i (for a duplicate: the vertex at the
//                      same position that was inserted: of a group of equal points in one
//                      batch the one with the smallest input id, whatever the insertion
//                      order; a vertex of an earlier batch before any of a later one).
// Vertex ids are given in insertion order (BRIO/Hilbert order within each batch), so
// vertices close in space are close in memory: the walk and the cavity touch few cache
// lines (with ids in input order, consecutive insertions read coordinates scattered over
// the whole array).
// A duplicate keeps its vertex id but is never inserted (is_inserted() is false).
// The simulation of simplicity orders points by input_id, so the triangulation is the
// same for every insertion order and batching.
// Limits: FaceRef = 4t + f caps the triangulation at 2^30 - 1 tet slots.
//
// Construction is Bowyer-Watson insertion in BRIO/Hilbert order (spatial_sort.hpp):
//   locate_point  visibility walk from the last created tet, random first face per step
//                 (the stochastic walk, which cannot cycle);
//   find_cavity   breadth-first search of the tets whose circumsphere contains the point
//                 (insphere with simulation of simplicity by vertex id); a ghost tet
//                 (a,b,c,G) conflicts iff the point is strictly above a b c, or on its plane
//                 and in conflict with the finite tet behind a b c;
//   fill_cavity   one new tet per cavity boundary face, neighbours across the new faces
//                 matched through a dense table indexed by directed boundary edge (local
//                 vertex indices; all new faces contain the point).
// The result is the Delaunay triangulation of the symbolically perturbed point set: unique,
// independent of insertion order and batching, never a flat tet (predicates.hpp).
// insert_vertex (insert.cpp) is these three steps; bowyer_watson_reference.hpp builds the
// same tets the textbook way (the tests' oracle).
//
// Threading: one Triangulation is used by one thread at a time; const queries may run
// concurrently with each other. Construction itself can use several threads
// (set_threads): the large BRIO rounds are split into slabs along one axis, one per thread,
// and each thread inserts the points of its slab into the shared triangulation, touching
// only tets whose finite corners all lie in its slab (parallel_insert.cpp explains why two
// threads then never read what the other writes). A point whose walk or cavity reaches
// another slab's tet is deferred: the deferred points get a second parallel pass with slabs
// across another axis, and what is left is inserted by one thread.
// The Delaunay triangulation being unique, the tet *set* is the same for every thread count;
// the slot numbering depends on scheduling unless the reproducible option canonicalises it
// (canonicalize()), which makes tet_v / tet_adj identical for any thread count.
#pragma once
#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "core/mesh.hpp"
#include "core/uninit_vector.hpp"
#include "delaunay/spatial_sort.hpp"

namespace vseg {

using VertexId = std::uint32_t;  // index into xyz / 3
using TetId = std::uint32_t;     // index into tet_v / 4
using FaceRef = std::uint32_t;   // 4 t + f: face f of tet t (opposite corner f)
inline constexpr VertexId GHOST = ~VertexId(0);  // the infinite vertex, always at corner 3
inline constexpr VertexId DEAD = ~VertexId(0) - 1;  // tet_v[4t] of a free slot
inline constexpr TetId NO_TET = ~TetId(0);

// Accumulated cost of the insertion phases. Cycle counts per phase are apportioned to the
// wall time of each batch, so the four numbers add up to the insertion time.
struct DelaunayTimes {
  double sort = 0, locate = 0, cavity = 0, fill = 0;  // seconds (sort: with duplicate detection)
  double canonical = 0;            // seconds in canonicalize() (reproducible mode)
  std::uint64_t inserted = 0;      // vertices inserted
  std::uint64_t walk_steps = 0;    // tets visited by locate_point
  std::uint64_t cavity_tets = 0;   // tets removed by cavities
  std::uint64_t large_cavities = 0;  // cavities with too many corners for fill_cavity's dense table
  std::uint64_t deferred = 0;      // parallel rounds: points left to the sequential pass (after a
                                   // second parallel pass across another axis)
  double parallel_setup = 0;       // parallel rounds: wall seconds partitioning, sizing, giving back
  double parallel_insert = 0;      //   ... inside the threads' insertion loop
  double parallel_deferred = 0;    //   ... inserting the deferred points
};

struct Duplicate {
  std::uint32_t input;  // index of the point in the caller's input (batches concatenated)
  VertexId vertex;      // its vertex id, not inserted
  VertexId existing;    // the inserted vertex with exactly the same coordinates
};

enum class RelocateMethod { Auto, Rebuild, Local };
struct RelocateResult {
  RelocateMethod used = RelocateMethod::Rebuild;
  std::vector<Duplicate> duplicates;  // moved vertices that landed on another vertex
};

// What inserting a point would do to a triangulation, found without changing it
// (Triangulation::preview_insertion): the Bowyer-Watson cavity of the point (the tets whose
// circumsphere contains it, with the triangulation's own conflict rule and simulation of
// simplicity) and its boundary faces; the insertion replaces the cavity by one new tet per
// boundary face, (face, point). Also the caller's scratch: one object per thread, reused.
struct CavityPreview {
  // The boundary faces (a, b, c): (a, b, c, p) is, up to an even permutation, the new tet as
  // the triangulation would store it, so it is positively oriented when a, b, c are finite;
  // a face on the hull side holds GHOST (its new tet is a ghost tet). Each face is rotated
  // (an even permutation) to put its smallest id first, and the list is sorted.
  std::vector<std::array<VertexId, 3>> faces;
  std::vector<TetId> tets;   // the cavity (finite and ghost tets), sorted
  VertexId existing = GHOST;  // p has this vertex's coordinates: no insertion, faces and tets empty
  // scratch of the walk and the search
  std::vector<std::uint64_t> seen;  // open-addressing set of visited tets: (t + 1) << 1 | in cavity
  std::vector<TetId> queue;
};

class Triangulation {
 public:
  Triangulation() = default;
  // Bulk construction; throws vseg::Error when the points are all coplanar (no 3-D tet).
  explicit Triangulation(const Points& points);

  // Appends the batch (input ids vertex_of_input.size() ..., vertex ids num_vertices() ...)
  // and inserts it. Returns the duplicates found
  // in this batch (also appended to duplicates()). On an empty triangulation this is the
  // bulk construction.
  std::vector<Duplicate> insert_points(const Points& batch);
  // Same, from packed coordinates (3 per point).
  std::vector<Duplicate> insert_points(const std::vector<double>& batch_xyz);

  // Moves vertices ids[i] to new_xyz[3i .. 3i+2] and restores the Delaunay property:
  // Rebuild constructs from scratch; Local removes each moved vertex (re-triangulating its
  // ball by the Delaunay triangulation of its link) and re-inserts it; Auto picks Local when
  // fewer than local_fraction of the vertices move (the default is the crossover measured by
  // bench_delaunay "relocate": paper/delaunay_measurements.md). Throws vseg::Error on bad ids.
  RelocateResult relocate(const std::vector<VertexId>& ids, const std::vector<double>& new_xyz,
                          RelocateMethod method = RelocateMethod::Auto, double local_fraction = 0.05);

  // Threads used by later insertions (1: sequential, the default; <= 0: the OpenMP
  // maximum). With reproducible set, every insert_points / relocate ends with
  // canonicalize(), so the arrays do not depend on the thread count or the schedule.
  void set_threads(int threads, bool reproducible = true);
  int threads() const { return threads_; }
  int resolved_threads() const;  // threads() with <= 0 replaced by the OpenMP maximum, capped at 64
  // Renumbers the tets into a canonical order that depends only on the tet set: each tet's
  // corners rotated by an even permutation so that the largest vertex id comes first and
  // the largest of the others second (ghost tets keep GHOST at corner 3 and rotate the
  // other three), tets sorted by their corner lists, free slots dropped (canonical.cpp).
  void canonicalize();

  // ---- sizes and state ------------------------------------------------------------
  std::size_t num_vertices() const { return xyz.size() / 3; }  // all ids, duplicates included
  std::size_t num_inserted() const;                             // vertices in the triangulation
  std::size_t num_slots() const { return tet_v.size() / 4; }
  std::size_t num_tets() const;        // live finite tets
  std::size_t num_ghost_tets() const;  // = number of hull triangles
  bool is_live(TetId t) const { return tet_v[4 * std::size_t(t)] != DEAD; }
  bool is_ghost(TetId t) const { return tet_v[4 * std::size_t(t) + 3] == GHOST; }
  const double* point(VertexId v) const { return &xyz[3 * std::size_t(v)]; }
  bool is_inserted(VertexId v) const { return vertex_tet[v] != NO_TET; }
  const std::vector<Duplicate>& duplicates() const { return duplicates_; }

  // ---- queries -----------------------------------------------------------------------
  // Every live tet (finite and ghost) with v as a corner; empty if v is not inserted.
  void incident_tets(VertexId v, std::vector<TetId>& out) const;
  std::vector<TetId> incident_tets(VertexId v) const;
  // The finite vertices sharing an edge with v, sorted by id.
  std::vector<VertexId> vertex_ring(VertexId v) const;
  // Every finite edge once as (a, b) with a < b, sorted.
  std::vector<std::pair<VertexId, VertexId>> edges() const;
  // Hull triangles, 3 vertex ids each, counter-clockwise seen from outside (#H x 3).
  std::vector<VertexId> hull_faces() const;
  // The finite tets as a TetMesh over the inserted vertices (in id order). If
  // vertex_of_point is given it receives, for each mesh point, its vertex id.
  TetMesh to_tet_mesh(std::vector<VertexId>* vertex_of_point = nullptr) const;

  // True iff vertex q is in conflict with live tet t (the Bowyer-Watson criterion above).
  bool in_conflict(TetId t, VertexId q) const;
  // The tet whose closure holds p, by the visibility walk of the insertion (exact
  // orientation tests) from `hint` (any live tet; NO_TET or a dead slot: some live finite
  // tet): a finite tet, or a ghost tet when p is outside the hull. The same tet for any hint
  // when p is strictly inside one; on a shared face, edge or corner, one of the tets around
  // it. Reads only (a generator of its own for the walk's random first face): any number of
  // threads may locate at once while no thread modifies the triangulation. NO_TET when there
  // is no tet; p must be in the predicates' exact range (preview_insertion checks it).
  TetId locate(const double* p, TetId hint = NO_TET) const;
  // The insertion of a point p that is not a vertex yet, previewed (CavityPreview): the
  // cavity and its boundary faces that insert_points({p}) would find, with p given an input
  // id after every existing one (the order of the perturbation, as a new batch gets). Walk
  // from `hint` (any live tet; NO_TET or a dead slot: some live finite tet), then the
  // breadth-first conflict search, with marks in out's scratch instead of `stamp`: reads
  // only, so any number of threads may preview at once (one CavityPreview each) while no
  // thread modifies the triangulation. Returns false when p equals a vertex (out.existing).
  // Throws vseg::Error when p is outside the predicates' exact range or there is no tet.
  bool preview_insertion(const double* p, CavityPreview& out, TetId hint = NO_TET) const;

  // ---- data (read freely; modify only through the methods) ---------------------------
  // Big arrays are on 2 MiB pages (core/uninit_vector.hpp); tet_v and tet_adj resize()
  // without writing the new slots.
  PagedVector<double> xyz;
  UninitVector<VertexId> tet_v;
  UninitVector<FaceRef> tet_adj;
  PagedVector<std::uint32_t> stamp;
  PagedVector<TetId> vertex_tet;
  std::vector<TetId> free_tets;
  PagedVector<std::uint32_t> input_id;    // #V; also the order of the symbolic perturbation
  PagedVector<VertexId> vertex_of_input;  // #inputs
  DelaunayTimes times;

 private:
  struct BoundaryFace {
    VertexId v[4];  // the cavity tet's corners; the new tet is face f of it and the new vertex
    FaceRef outside;
    std::uint32_t f;
  };
  // A new face through the new vertex and the edge_face entry of the face across its
  // boundary edge (fill_cavity).
  struct HalfEdge {
    FaceRef face;
    std::uint16_t reverse;
  };
  // The state of one inserting thread: scratch, walk and stamp state, phase counters, and
  // in a parallel round its slab [lo, hi) along `axis` and its own slot supply.
  struct alignas(64) Inserter {  // own cache lines: two threads update theirs per insertion
    std::vector<TetId> cavity;  // find_cavity: 4 t + entry face; fill_cavity: the new tets' slots
    std::vector<BoundaryFace> boundary;
    std::vector<HalfEdge> half_edges;
    std::vector<FaceRef> edge_face;       // kLocal x kLocal: [from * kLocal + to] -> face
    std::vector<VertexId> local_vertex;   // local index -> vertex (to clear the marks)
    std::uint32_t rng = 0x9e3779b9u;
    std::uint32_t stamp_base = 0, stamp_step = 2;
    TetId last_tet = NO_TET;
    std::uint64_t cycles[3] = {0, 0, 0};  // locate, cavity, fill (tick() units)
    std::uint64_t walk_steps = 0, cavity_tets = 0, inserted = 0, large_cavities = 0;
    // parallel round only
    bool owns_all = true;
    int axis = 0;
    double lo = 0, hi = 0;
    std::vector<TetId> free;     // slots this thread freed
    TetId chunk_next = 0, chunk_end = 0;  // slots taken from the shared supply, not yet used
    std::atomic<TetId>* supply = nullptr;  // the round's next unclaimed slot; nullptr: sequential
    TetId supply_end = 0;
    bool exhausted = false;      // the shared supply ran out: defer the rest
  };
  // What insert_vertex did with a vertex.
  enum class InsertOutcome : std::uint8_t {
    inserted,   // it is a vertex of the triangulation now
    duplicate,  // it has the coordinates of the vertex `existing`; nothing was changed
    deferred,   // parallel rounds: the insertion needs tets the thread does not own;
                // nothing was changed but stamps
  };
  struct InsertResult {
    InsertOutcome outcome;
    VertexId existing;  // duplicate only
  };

  void clear_tets();
  void update_vertex_tets();  // vertex_tet for every vertex of a live tet
  // ids in brio_sort order; rounds: its rounds and twins (ranks: input_id) in vertex ids.
  void insert_ids(std::vector<VertexId>& ids, const BrioRounds& rounds, std::vector<Duplicate>& dups);
  bool build_initial_tet(std::vector<VertexId>& ids);
  TetId new_tet();
  // One Bowyer-Watson step, locate -> cavity -> fill (insert.cpp).
  InsertResult insert_vertex(Inserter& w, VertexId v);
  // Sequential insertion of v (seq_, never deferred); a duplicate is appended to dups.
  void insert_one(VertexId v, std::vector<Duplicate>& dups);
  // The parallel ownership rule: w may modify tet t only if every finite corner c of t
  // lies in w's slab, w.lo <= c[w.axis] < w.hi (parallel_insert.cpp says why). Sequential
  // insertion owns every tet.
  bool owns(const Inserter& w, TetId t) const;
  bool conflict(TetId t, VertexId q) const;  // in_conflict, inline for find_cavity
  // The walk from w's last tet to the tet containing p (locate_point); NO_TET when w has no
  // start tet or the walk left w's tets.
  TetId locate(Inserter& w, const double* p);
  TetId locate_point(Inserter& w, const double* p, TetId start);
  bool corner_at(TetId t, const double* p, VertexId& u) const;  // p equals corner u of finite t
  void fresh_marks(Inserter& w);  // w.stamp_base (in) and + 1 (out): two unused stamp values
  void prefetch_neighbours(FaceRef entry) const;  // for the cavity search's next tet
  bool find_cavity(Inserter& w, VertexId v, TetId start);  // false: left w's tets
  // The slot supply. reserve_fill_slots: before fill_cavity in a parallel round, makes sure
  // w holds the slots it needs beyond the cavity's own (reserve_slots: n more), false when
  // the round's range is used up. take_fill_slots: fill_cavity's slots in w.cavity.
  bool reserve_fill_slots(Inserter& w);
  bool reserve_slots(Inserter& w, std::size_t n);
  void take_fill_slots(Inserter& w);
  TetId fill_cavity(Inserter& w, VertexId v);  // v: the vertex being inserted
  void link_sorted(Inserter& w);               // fill_cavity's fallback for large cavities
  // Parallel rounds (parallel_insert.cpp): a start tet for a thread, one thread's share
  // of the points, the round's end (unused slots given back).
  TetId slab_start(const Inserter& w, const std::vector<VertexId>& mine, double mid);
  void insert_slab(Inserter& w, const std::vector<VertexId>& mine, std::vector<VertexId>& deferred,
                   std::vector<Duplicate>& found);
  void close_slot_supply(TetId base, TetId top, TetId supply_end);
  // skip_axis >= 0: a second pass over deferred points, slabs across another axis.
  void insert_round_parallel(const VertexId* ids, std::size_t n, int threads, std::vector<Duplicate>& dups,
                             int skip_axis = -1);
  void remove_vertex(VertexId v);
  VertexId sos(VertexId v) const { return input_id[v]; }
  // Appends a batch; input ids are given (sub-triangulations) or continue the sequence.
  std::vector<Duplicate> insert_batch(const PointView& batch, std::size_t n, const std::uint32_t* ids);
  TetId live_finite_tet(TetId hint) const;  // a live finite tet, near hint if possible

  std::vector<Duplicate> duplicates_;
  // #V, fill_cavity scratch: 0xff between insertions, a cavity corner's local index during one.
  PagedVector<std::uint8_t> vertex_local;
  int threads_ = 1;
  bool reproducible_ = false;
  // The sequential inserter (its scratch is reused by every insertion: no allocation per
  // point once warm); parallel rounds add one per thread.
  Inserter seq_;
  std::vector<Inserter> workers_;
};

inline bool Triangulation::owns(const Inserter& w, TetId t) const {
  if (w.owns_all) return true;
  const VertexId* tv = &tet_v[4 * std::size_t(t)];
  for (int k = 0; k < 4; ++k) {
    if (tv[k] == GHOST) continue;
    const double c = xyz[3 * std::size_t(tv[k]) + w.axis];
    if (!(c >= w.lo && c < w.hi)) return false;
  }
  return true;
}

}  // namespace vseg
