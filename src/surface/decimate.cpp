#include "surface/decimate.hpp"

#include "surface/mesh_topology.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

namespace vseg {
namespace {

// Symmetric 4x4 quadric, upper triangle: a2 ab ac ad b2 bc bd c2 cd d2.
struct Quadric {
  double q[10] = {};
  void add_plane(double a, double b, double c, double d, double w) {
    q[0] += w * a * a, q[1] += w * a * b, q[2] += w * a * c, q[3] += w * a * d;
    q[4] += w * b * b, q[5] += w * b * c, q[6] += w * b * d;
    q[7] += w * c * c, q[8] += w * c * d, q[9] += w * d * d;
  }
  // w * |p - v|^2 = w (p.p - 2 v.p + v.v)
  void add_point(Vec3 v, double w) {
    q[0] += w, q[4] += w, q[7] += w;
    q[3] -= w * v.x, q[6] -= w * v.y, q[8] -= w * v.z;
    q[9] += w * dot(v, v);
  }
  Quadric operator+(const Quadric& o) const {
    Quadric r;
    for (int i = 0; i < 10; ++i) r.q[i] = q[i] + o.q[i];
    return r;
  }
  double eval(Vec3 p) const {
    double x = p.x, y = p.y, z = p.z;
    return q[0] * x * x + 2 * q[1] * x * y + 2 * q[2] * x * z + 2 * q[3] * x + q[4] * y * y + 2 * q[5] * y * z +
           2 * q[6] * y + q[7] * z * z + 2 * q[8] * z + q[9];
  }
  // Minimiser of eval: solve [a2 ab ac; ab b2 bc; ac bc c2] p = -[ad bd cd].
  bool minimizer(Vec3* p) const {
    Mat3 A;
    A.m = {q[0], q[1], q[2], q[1], q[4], q[5], q[2], q[5], q[7]};
    double det = determinant(A);
    double scale = std::abs(q[0] * q[4] * q[7]) + 1e-300;
    if (std::abs(det) < 1e-9 * scale) return false;
    *p = inverse(A) * Vec3{-q[3], -q[6], -q[8]};
    return std::isfinite(p->x) && std::isfinite(p->y) && std::isfinite(p->z);
  }
};

// A collapse choice: cost, the edge, and the position it collapses to.
struct Candidate {
  double cost;
  std::uint32_t u, v;
  Vec3 p;
};

// Heap entry (12 bytes: the heap is the hot, cache-missing structure). The cost is stored as
// a float rounded down, so it stays a lower bound of the true cost; the position is
// recomputed when the entry is popped.
struct HeapEntry {
  float cost;
  std::uint32_t u, v;
  static float lower(double c) {
    float f = float(c);
    if (double(f) > c) f = std::nextafter(f, -std::numeric_limits<float>::infinity());
    return f;
  }
  bool operator<(const HeapEntry& o) const {  // min-heap on cost, ties by vertex ids
    if (cost != o.cost) return cost > o.cost;
    if (u != o.u) return u > o.u;
    return v > o.v;
  }
};

constexpr int kRetryRounds = 4;

// Monotone priority queue (a radix heap) of HeapEntry. Lazy decimation only ever pushes
// costs >= the last cost popped (quadric costs only grow), which is what a radix heap needs:
// entries sit in 33 buckets by the highest bit in which their key differs from the last
// popped key, so a push is an append and a pop redistributes one bucket into lower ones —
// no sift through a heap far larger than the caches. (Binary and 4-ary heaps spent a large
// share of the decimation time in sift-down cache misses at a million faces; figures:
// paper/measurements_from_code_comments.md.) Keys are the
// float costs' bit patterns, ordered like the costs since costs are >= 0. Within equal keys
// the order is last-in first-out: deterministic, as the whole decimation is sequential.
class RadixHeap {
 public:
  bool empty() const { return size_ == 0; }
  std::size_t size() const { return size_; }
  void push(const HeapEntry& e) {
    std::uint32_t k = key(e.cost);
    // keys below the last pop cannot come from lazy re-evaluation; count them as "now"
    if (k < last_) k = last_;
    bucket_[index(k)].push_back(e);
    ++size_;
  }
  HeapEntry pop() {
    if (bucket_[0].empty()) {
      int b = 1;
      while (bucket_[b].empty()) ++b;
      std::uint32_t lo = ~0u;
      for (const HeapEntry& e : bucket_[b]) lo = std::min(lo, std::max(key(e.cost), last_));
      last_ = lo;
      for (const HeapEntry& e : bucket_[b]) bucket_[index(std::max(key(e.cost), last_))].push_back(e);
      bucket_[b].clear();
    }
    HeapEntry e = bucket_[0].back();
    bucket_[0].pop_back();
    --size_;
    return e;
  }
  // Forget the last key: allowed when empty (a new round of pushes starts from zero).
  void reset() { last_ = 0; }

 private:
  static std::uint32_t key(float f) {
    if (!(f > 0)) return 0;  // +0, -0 (and NaN, which costs never are)
    std::uint32_t k;
    std::memcpy(&k, &f, sizeof k);
    return k;
  }
  int index(std::uint32_t k) const { return k == last_ ? 0 : 32 - __builtin_clz(k ^ last_); }
  std::vector<HeapEntry> bucket_[33];
  std::uint32_t last_ = 0;
  std::size_t size_ = 0;
};

struct Decimator {
  TriMesh& m;
  const DecimateParams& prm;
  DecimateStats st;
  std::vector<std::vector<std::uint32_t>> vfaces;  // live and dead faces, cleaned lazily
  std::vector<char> face_dead, vert_dead, boundary;
  std::vector<Vec3> P;  // positions, packed: one cache line per vertex in the hot loops
  std::vector<std::uint32_t> merged_into;  // union-find: v -> the vertex it collapsed into
  std::vector<Quadric> Q;
  RadixHeap heap;
  std::vector<HeapEntry> deferred;  // refused collapses, retried when the heap runs dry
  std::size_t live_faces = 0;
  double cos_limit = 0;
  // scratch
  std::vector<std::uint32_t> nu, nv;

  Decimator(TriMesh& mesh, const DecimateParams& p) : m(mesh), prm(p) {
    const std::size_t nvtx = m.num_points(), nf = m.num_faces();
    P.resize(nvtx);
    for (std::size_t v = 0; v < nvtx; ++v) P[v] = m.points[v];
    vfaces.resize(nvtx);
    {
      std::vector<std::uint32_t> degree(nvtx, 0);
      for (std::uint32_t x : m.tri) ++degree[x];
      for (std::size_t v = 0; v < nvtx; ++v) vfaces[v].reserve(degree[v] + 2);  // one allocation each
    }
    face_dead.assign(nf, 0);
    vert_dead.assign(nvtx, 0);
    merged_into.resize(nvtx);
    for (std::size_t v = 0; v < nvtx; ++v) merged_into[v] = std::uint32_t(v);
    Q.resize(nvtx);
    live_faces = nf;
    cos_limit = std::cos(prm.max_normal_angle_deg * M_PI / 180.0);
    double area_sum = 0;
    for (std::uint32_t f = 0; f < nf; ++f) {
      const std::uint32_t* t = &m.tri[3 * std::size_t(f)];
      Vec3 a = m.points[t[0]], b = m.points[t[1]], c = m.points[t[2]];
      Vec3 n = cross(b - a, c - a);
      double len = norm(n);
      double area = 0.5 * len;
      area_sum += area;
      if (len > 0) {
        n = n / len;
        for (int k = 0; k < 3; ++k) Q[t[k]].add_plane(n.x, n.y, n.z, -dot(n, a), area);
      }
      for (int k = 0; k < 3; ++k) vfaces[t[k]].push_back(f);
    }
    double mean_area = nf ? area_sum / double(nf) : 0;
    if (prm.planar_weight > 0)
      for (std::size_t v = 0; v < nvtx; ++v) Q[v].add_point(m.points[v], prm.planar_weight * mean_area);
    // one candidate per edge
    // one sort of the half-edges gives both the boundary (keys seen once) and the edge list
    std::vector<std::uint64_t> edges = sorted_edge_keys(m);
    boundary = boundary_vertices(edges, nvtx);
    edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
    std::vector<HeapEntry> init(edges.size());
#pragma omp parallel for schedule(static)
    for (std::int64_t i = 0; i < std::int64_t(edges.size()); ++i) {
      std::uint32_t a = std::uint32_t(edges[std::size_t(i)] >> 32), b = std::uint32_t(edges[std::size_t(i)]);
      init[std::size_t(i)] = {HeapEntry::lower(candidate(a, b).cost), a, b};
    }
    for (const HeapEntry& e : init) heap.push(e);
  }

  Candidate candidate(std::uint32_t u, std::uint32_t v) const {
    Quadric q = Q[u] + Q[v];
    Vec3 pu = P[u], pv = P[v];
    Vec3 best = 0.5 * (pu + pv);
    double cost = q.eval(best);
    Vec3 opt;
    if (prm.optimal_placement && q.minimizer(&opt)) {
      // keep the optimum only when it stays near the edge (a far optimum means an
      // ill-conditioned quadric, e.g. on a cylinder)
      double len = norm(pv - pu);
      if (norm(opt - best) <= 2 * len) {
        double c = q.eval(opt);
        if (c <= cost) best = opt, cost = c;
      }
    }
    for (Vec3 p : {pu, pv}) {
      double c = q.eval(p);
      if (c < cost) best = p, cost = c;
    }
    if (prm.preserve_boundary) {
      if (boundary[u] && boundary[v]) cost = 1e300;  // never move the boundary
      else if (boundary[u]) best = pu, cost = q.eval(pu);
      else if (boundary[v]) best = pv, cost = q.eval(pv);
    }
    return {std::max(cost, 0.0), u, v, best};
  }

  void live_neighbours(std::uint32_t x, std::vector<std::uint32_t>& out) {
    out.clear();
    auto& fs = vfaces[x];
    std::size_t w = 0;
    for (std::uint32_t f : fs) {
      if (face_dead[f]) continue;
      fs[w++] = f;  // drop dead faces while here
      for (int k = 0; k < 3; ++k) {
        std::uint32_t y = m.tri[3 * std::size_t(f) + k];
        if (y != x) out.push_back(y);
      }
    }
    fs.resize(w);
    std::sort(out.begin(), out.end());
    out.erase(std::unique(out.begin(), out.end()), out.end());
  }

  // Faces of x not containing y keep their orientation (within the angle limit) and area
  // when x moves to p.
  bool moves_ok(std::uint32_t x, std::uint32_t y, Vec3 p) const {
    for (std::uint32_t f : vfaces[x]) {
      if (face_dead[f]) continue;
      const std::uint32_t* t = &m.tri[3 * std::size_t(f)];
      if (t[0] == y || t[1] == y || t[2] == y) continue;
      Vec3 a = P[t[0]], b = P[t[1]], c = P[t[2]];
      Vec3 n0 = cross(b - a, c - a);
      Vec3 q[3] = {a, b, c};
      for (int k = 0; k < 3; ++k)
        if (t[k] == x) q[k] = p;
      Vec3 n1 = cross(q[1] - q[0], q[2] - q[0]);
      double l0 = norm(n0), l1 = norm(n1);
      if (!(l1 > 1e-12 * (norm2(q[1] - q[0]) + norm2(q[2] - q[0])))) return false;  // degenerate
      if (prm.preserve_normals && dot(n0, n1) < cos_limit * l0 * l1) return false;
    }
    return true;
  }

  bool try_collapse(const Candidate& c) {
    const std::uint32_t u = c.u, v = c.v;
    if (prm.preserve_boundary && boundary[u] && boundary[v]) {
      ++st.rejected_boundary;
      return false;
    }
    live_neighbours(u, nu);
    live_neighbours(v, nv);
    // faces on the edge, and the link condition
    std::size_t edge_faces = 0;
    for (std::uint32_t f : vfaces[u]) {
      const std::uint32_t* t = &m.tri[3 * std::size_t(f)];
      if (t[0] == v || t[1] == v || t[2] == v) ++edge_faces;
    }
    if (edge_faces == 0) return false;  // the edge no longer exists
    if (prm.preserve_topology) {
      std::size_t common = 0;
      for (std::size_t i = 0, j = 0; i < nu.size() && j < nv.size();) {
        if (nu[i] == nv[j]) ++common, ++i, ++j;
        else if (nu[i] < nv[j]) ++i;
        else ++j;
      }
      // The vertex part of the link condition, Lk(u) ∩ Lk(v) = Lk(uv). Its edge part can only
      // fail on a closed tetrahedron (both ends of degree 3), which must not collapse flat.
      bool tetrahedron = nu.size() == 3 && nv.size() == 3 && common == 2;
      if (common != edge_faces || tetrahedron) {
        ++st.rejected_topology;
        return false;
      }
    }
    if (!moves_ok(u, v, c.p) || !moves_ok(v, u, c.p)) {
      ++st.rejected_flip;
      return false;
    }
    // collapse v into u at c.p
    for (std::uint32_t f : vfaces[v]) {
      if (face_dead[f]) continue;
      std::uint32_t* t = &m.tri[3 * std::size_t(f)];
      if (t[0] == u || t[1] == u || t[2] == u) {
        face_dead[f] = 1;
        --live_faces;
        continue;
      }
      for (int k = 0; k < 3; ++k)
        if (t[k] == v) t[k] = u;
      vfaces[u].push_back(f);
    }
    vfaces[v].clear();
    vert_dead[v] = 1;
    P[u] = c.p;
    Q[u] = Q[u] + Q[v];
    boundary[u] = boundary[u] || boundary[v];
    merged_into[v] = u;
    ++st.collapses;
    return true;
  }

  std::uint32_t find(std::uint32_t x) {
    while (merged_into[x] != x) x = merged_into[x] = merged_into[merged_into[x]];
    return x;
  }

  // Lazy re-evaluation: quadrics only grow when vertices merge (sums of positive
  // semi-definite forms), so an entry's stored cost is a lower bound of its current cost.
  // A popped entry whose cost went up is pushed back with the new cost; an entry of a
  // collapsed vertex stands for the edge of the vertex it merged into. Collapses refused by
  // the topology or flip tests are retried once the heap runs dry, since later collapses
  // around them may have made them legal.
  void run() {
    // A few retry rounds suffice: later rounds almost never unlock anything, and each round
    // re-evaluates every deferred edge.
    for (int round = 0; round < kRetryRounds; ++round) {
      std::size_t before = st.collapses;
      while (live_faces > prm.target_faces && !heap.empty()) {
        const HeapEntry e = heap.pop();
        std::uint32_t a = find(e.u), b = find(e.v);
        if (a == b) continue;
        if (a > b) std::swap(a, b);
        Candidate c = candidate(a, b);
        if (c.cost >= 1e300) continue;
        ++st.heap_pops;
        // stale: grown by more than the float rounding of the stored cost
        if (c.cost > double(e.cost) * (1 + 0x1p-20) + 1e-300) {
          ++st.heap_repushes;
          heap.push({HeapEntry::lower(c.cost), a, b});
          continue;
        }
        if (!try_collapse(c)) deferred.push_back({HeapEntry::lower(c.cost), a, b});
      }
      if (live_faces <= prm.target_faces || deferred.empty() || st.collapses == before) break;
      heap.reset();
      for (const HeapEntry& e : deferred) heap.push(e);
      deferred.clear();
    }
  }

  void compact() {
    std::vector<std::uint32_t> remap(m.num_points(), ~0u);
    TriMesh out;
    for (std::size_t f = 0; f < m.num_faces(); ++f) {
      if (face_dead[f]) continue;
      for (int k = 0; k < 3; ++k) {
        std::uint32_t& r = remap[m.tri[3 * f + k]];
        if (r == ~0u) {
          r = std::uint32_t(out.points.size());
          out.points.push_back(P[m.tri[3 * f + k]]);
        }
        out.tri.push_back(r);
      }
      if (!m.face_label.empty()) out.face_label.push_back(m.face_label[f]);
    }
    m = std::move(out);
  }
};

}  // namespace

void decimate_qem(TriMesh& mesh, const DecimateParams& params, DecimateStats* stats) {
  if (mesh.num_faces() <= params.target_faces) return;
  Decimator d(mesh, params);
  d.run();
  d.compact();
  if (stats) *stats = d.st;
}

}  // namespace vseg
