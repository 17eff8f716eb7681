// Boykov–Kolmogorov max-flow: growth, augmentation, adoption; tree reuse. See maxflow.hpp.
//
// Legend: u, v, j nodes; a arc (a ^ 1 its reverse); S the source tree, T the sink tree;
// tr(u) the signed terminal residual; parent(u) the arc u -> parent; ts / dist the time
// and distance-to-root caches of the adoption heuristic (valid when ts == time_).
#include "cluster/maxflow.hpp"

#include <algorithm>
#include <limits>
#include <stdexcept>
#include <string>

#include "core/error.hpp"

namespace vseg::cluster {

template <class T, NodeLayout L>
MaxFlow<T, L>::MaxFlow(std::uint32_t num_nodes, std::size_t edge_hint) {
  arcs_.reserve(2 * edge_hint);
  add_nodes(num_nodes);
}

template <class T, NodeLayout L>
std::uint32_t MaxFlow<T, L>::add_nodes(std::uint32_t k) {
  if (std::uint64_t(n_) + k >= std::uint64_t(ORPHAN))
    throw Error("MaxFlow: too many nodes (" + std::to_string(std::uint64_t(n_) + k) + ", limit 2^32-3)");
  std::uint32_t first = n_;
  n_ += k;
  nodes_.resize(n_);
  csr_valid_ = false;
  return first;
}

template <class T, NodeLayout L>
std::uint32_t MaxFlow<T, L>::add_edge(std::uint32_t u, std::uint32_t v, T cap, T rev_cap) {
  if (u >= n_ || v >= n_)
    throw Error("MaxFlow::add_edge: node " + std::to_string(u >= n_ ? u : v) + " out of range (" +
                std::to_string(n_) + " nodes)");
  if (!(cap >= T(0)) || !(rev_cap >= T(0)))
    throw Error("MaxFlow::add_edge: negative or NaN capacity on edge " + std::to_string(u) + "-" +
                std::to_string(v));
  if (arcs_.size() + 2 > std::size_t(1) << 31) throw Error("MaxFlow::add_edge: more than 2^31 arcs");
  std::uint32_t a = std::uint32_t(arcs_.size());
  arcs_.push_back(Arc{v, cap});
  arcs_.push_back(Arc{u, rev_cap});
  csr_valid_ = false;
  if (solved_) {
    mark(u);
    mark(v);
  }
  return a;
}

template <class T, NodeLayout L>
void MaxFlow<T, L>::add_tweights(std::uint32_t u, T cap_source, T cap_sink) {
  // Residuals: s->u = max(tr, 0) + cs, u->t = max(-tr, 0) + ct; the common part flows now.
  T tr = nodes_.tr(u);
  T cs = cap_source + (tr > 0 ? tr : T(0));
  T ct = cap_sink + (tr < 0 ? T(-tr) : T(0));
  flow_ += Flow(std::min(cs, ct));
  nodes_.tr(u) = cs - ct;
  if (solved_) mark(u);
}

template <class T, NodeLayout L>
void MaxFlow<T, L>::add_arc_capacity(std::uint32_t a, T delta) {
  if (a >= arcs_.size()) throw Error("MaxFlow::add_arc_capacity: arc " + std::to_string(a) + " out of range");
  Arc& f = arcs_[a];
  Arc& r = arcs_[a ^ 1];
  if (!(f.rcap + r.rcap + delta >= T(0)))
    throw Error("MaxFlow::add_arc_capacity: capacity of arc " + std::to_string(a) + " would become negative");
  T nr = f.rcap + delta;
  if (nr < T(0) && !solved_)
    throw Error("MaxFlow::add_arc_capacity: capacity of arc " + std::to_string(a) + " would become negative");
  if (nr < T(0)) {
    // The flow e on a = tail -> head exceeds the new capacity: cancel e on the arc and hand
    // it back to the terminals. For every cut, cap'(cut) = flow' + residual'(cut) holds with
    //   r(a) = 0, r(a^1) -= e, s->tail += e, head->t += e, flow -= e.
    T e = T(-nr);
    f.rcap = T(0);
    r.rcap -= e;
    flow_ -= Flow(e);
    add_tweights(arc_tail(a), e, T(0));
    add_tweights(f.head, T(0), e);
  } else {
    f.rcap = nr;
  }
  if (solved_) {
    mark(arc_tail(a));
    mark(f.head);
  }
}

template <class T, NodeLayout L>
void MaxFlow<T, L>::check_topology(std::span<const std::uint32_t> first, std::span<const std::uint32_t> out,
                                   std::span<const std::uint32_t> head) const {
  if (first.empty()) throw Error("MaxFlow::assign_graph: first needs #N + 1 entries");
  const std::size_t n = first.size() - 1, m = head.size();
  if (n >= std::size_t(ORPHAN)) throw Error("MaxFlow::assign_graph: too many nodes");
  if (m % 2 != 0 || m >= std::size_t(1) << 31) throw Error("MaxFlow::assign_graph: bad number of arcs");
  if (out.size() != m || first[0] != 0 || first[n] != m)
    throw Error("MaxFlow::assign_graph: first / out do not cover the arcs");
  // out lists every arc exactly once, under its tail, if (a) every entry of node u's list
  // is an arc with tail u (head[a ^ 1] == u) and (b) no list names an arc twice: lists of
  // different nodes then hold different arcs (different tails), so the m entries are m
  // distinct arcs. Both checks are local to a node, so the loop is parallel.
  bool ascending = true, listed = true;
#pragma omp parallel for schedule(dynamic, 4096) reduction(&& : ascending, listed)
  for (std::size_t u = 0; u < n; ++u) {
    const std::uint32_t b = first[u], e = first[u + 1];
    if (b > e || e > m) {
      ascending = false;
      continue;
    }
    for (std::uint32_t k = b; k < e; ++k) {
      const std::uint32_t a = out[k];
      listed = listed && a < m && head[a ^ 1] == u;
    }
    if (e - b <= 16) {  // the usual case (a tet has 4 faces): compare the pairs
      for (std::uint32_t k = b + 1; k < e; ++k)
        for (std::uint32_t j = b; j < k; ++j) listed = listed && out[j] != out[k];
    } else {
      std::vector<std::uint32_t> ids(out.begin() + b, out.begin() + e);
      std::sort(ids.begin(), ids.end());
      listed = listed && std::adjacent_find(ids.begin(), ids.end()) == ids.end();
    }
  }
  if (!ascending) throw Error("MaxFlow::assign_graph: first is not ascending");
  if (!listed) throw Error("MaxFlow::assign_graph: out is not every arc once, under its tail");
  std::size_t bad_head = m;
#pragma omp parallel for schedule(static) reduction(min : bad_head)
  for (std::size_t a = 0; a < m; ++a)
    if (head[a] >= n) bad_head = std::min(bad_head, a);
  if (bad_head < m)
    throw Error("MaxFlow::assign_graph: arc " + std::to_string(bad_head) + " has a head out of range");
}

// The checked topology replaces the graph: nodes with their first arc, arcs with zero
// residual, every other state reset (out_ is set by the caller).
template <class T, NodeLayout L>
void MaxFlow<T, L>::adopt_topology(std::span<const std::uint32_t> first, std::span<const std::uint32_t> head) {
  const std::size_t m = head.size();
  n_ = std::uint32_t(first.size() - 1);
  nodes_.assign(first);
  arcs_ = UninitVector<Arc>();
  arcs_.resize(m);
#pragma omp parallel for schedule(static)
  for (std::size_t a = 0; a < m; ++a) arcs_[a] = Arc{head[a], T(0)};
  orphans_.clear();
  changed_.clear();
  q_head_ = q_tail_ = NONE;
  time_ = 0;
  csr_valid_ = true;
  solved_ = false;
  flow_ = 0;
  stats_ = Stats{};
}

template <class T, NodeLayout L>
void MaxFlow<T, L>::assign_graph(std::span<const std::uint32_t> first, std::span<const std::uint32_t> out,
                                 std::span<const std::uint32_t> head) {
  check_topology(first, out, head);
  adopt_topology(first, head);
  out_ = UninitVector<std::uint32_t>();
  out_.resize(out.size());
#pragma omp parallel for schedule(static)
  for (std::size_t k = 0; k < out.size(); ++k) out_[k] = out[k];
}

template <class T, NodeLayout L>
void MaxFlow<T, L>::assign_graph(std::span<const std::uint32_t> first, UninitVector<std::uint32_t>&& out,
                                 std::span<const std::uint32_t> head) {
  check_topology(first, out, head);
  adopt_topology(first, head);
  out_ = std::move(out);
}

template <class T, NodeLayout L>
void MaxFlow<T, L>::set_edge_capacity(std::uint32_t e, T cap, T rev_cap) {
  if (std::size_t(2) * e + 1 >= arcs_.size()) throw Error("MaxFlow::set_edge_capacity: edge out of range");
  if (solved_) throw Error("MaxFlow::set_edge_capacity: the graph was solved (reset_capacities first)");
  if (!(cap >= T(0)) || !(rev_cap >= T(0))) throw Error("MaxFlow::set_edge_capacity: negative or NaN capacity");
  arcs_[2 * std::size_t(e)].rcap = cap;
  arcs_[2 * std::size_t(e) + 1].rcap = rev_cap;
}

template <class T, NodeLayout L>
void MaxFlow<T, L>::reset_capacities() {
  for (Arc& a : arcs_) a.rcap = T(0);
  for (std::uint32_t u = 0; u < n_; ++u) {
    nodes_.tr(u) = T(0);
    nodes_.parent(u) = NONE;
    nodes_.next(u) = NONE;
    nodes_.ts(u) = 0;
    nodes_.dist(u) = 0;
    nodes_.sink(u) = 0;
    nodes_.marked(u) = 0;
  }
  orphans_.clear();
  changed_.clear();
  q_head_ = q_tail_ = NONE;
  time_ = 0;
  solved_ = false;
  flow_ = 0;
}

template <class T, NodeLayout L>
void MaxFlow<T, L>::mark(std::uint32_t u) {
  if (!nodes_.marked(u)) {
    nodes_.marked(u) = 1;
    changed_.push_back(u);
  }
}

template <class T, NodeLayout L>
void MaxFlow<T, L>::build_csr() {
  // Counting sort of arc ids by tail; tail(a) = head(a ^ 1).
  for (std::uint32_t u = 0; u <= n_; ++u) nodes_.first(u) = 0;
  const std::uint32_t m = std::uint32_t(arcs_.size());
  for (std::uint32_t a = 0; a < m; ++a) ++nodes_.first(arcs_[a ^ 1].head + 1);
  for (std::uint32_t u = 0; u < n_; ++u) nodes_.first(u + 1) += nodes_.first(u);
  out_.resize(m);
  // Fill with `next` as the per-node cursor (every next is reset to NONE afterwards; the
  // active queue is rebuilt by init_trees, and init_reuse re-activates what it needs).
  for (std::uint32_t u = 0; u < n_; ++u) nodes_.next(u) = nodes_.first(u);
  for (std::uint32_t a = 0; a < m; ++a) out_[nodes_.next(arcs_[a ^ 1].head)++] = a;
  for (std::uint32_t u = 0; u < n_; ++u) nodes_.next(u) = NONE;
  q_head_ = q_tail_ = NONE;
  csr_valid_ = true;
}

// ---- active queue: FIFO threaded through next(); next == u marks the tail ----

template <class T, NodeLayout L>
inline void MaxFlow<T, L>::set_active(std::uint32_t u) {
  if (nodes_.next(u) != NONE) return;
  if (q_tail_ != NONE)
    nodes_.next(q_tail_) = u;
  else
    q_head_ = u;
  q_tail_ = u;
  nodes_.next(u) = u;
}

template <class T, NodeLayout L>
inline std::uint32_t MaxFlow<T, L>::next_active() {
  while (q_head_ != NONE) {
    std::uint32_t u = q_head_;
    std::uint32_t nx = nodes_.next(u);
    q_head_ = nx == u ? NONE : nx;
    if (q_head_ == NONE) q_tail_ = NONE;
    nodes_.next(u) = NONE;
    if (nodes_.parent(u) != NONE) return u;  // free nodes left the queue lazily
  }
  return NONE;
}

template <class T, NodeLayout L>
inline void MaxFlow<T, L>::push_orphan(std::uint32_t u) {
  nodes_.parent(u) = ORPHAN;
  orphans_.push_back(u);
}

template <class T, NodeLayout L>
void MaxFlow<T, L>::init_trees() {
  q_head_ = q_tail_ = NONE;
  time_ = 0;
  for (std::uint32_t u = 0; u < n_; ++u) {
    nodes_.next(u) = NONE;
    nodes_.marked(u) = 0;
    T tr = nodes_.tr(u);
    if (tr != T(0)) {
      nodes_.parent(u) = TERMINAL;
      nodes_.sink(u) = tr < T(0);
      nodes_.ts(u) = 0;
      nodes_.dist(u) = 1;
      set_active(u);
    } else {
      nodes_.parent(u) = NONE;
    }
  }
  changed_.clear();
}

template <class T, NodeLayout L>
void MaxFlow<T, L>::detach_subtree(std::uint32_t u) {
  const std::uint8_t tree = nodes_.sink(u);
  for (std::uint32_t k = nodes_.first(u), e = nodes_.first(u + 1); k < e; ++k) {
    std::uint32_t j = arcs_[out_[k]].head;
    std::uint32_t pj = nodes_.parent(j);
    if (pj == NONE || nodes_.sink(j) != tree) continue;
    // u is leaving this tree for the other one: a neighbour with residual towards u may
    // now close a path, so it must scan again (passive nodes of a tree are assumed to
    // have all their residual heads in the same tree).
    set_active(j);
    if (pj < ORPHAN && arcs_[pj].head == u) push_orphan(j);
  }
}

template <class T, NodeLayout L>
void MaxFlow<T, L>::init_reuse() {
  // Repair the trees of the previous solve at the nodes whose capacities changed.
  ++time_;
  for (std::uint32_t u : changed_) {
    nodes_.marked(u) = 0;
    T tr = nodes_.tr(u);
    std::uint32_t p = nodes_.parent(u);
    if (tr != T(0)) {
      const std::uint8_t want = tr < T(0);
      // In the wrong tree (or free): detach the old subtree, then hang u from its terminal.
      if (p != NONE && nodes_.sink(u) != want) detach_subtree(u);
      nodes_.parent(u) = TERMINAL;
      nodes_.sink(u) = want;
      nodes_.ts(u) = time_;
      nodes_.dist(u) = 1;
      set_active(u);
    } else if (p != NONE) {
      if (p == TERMINAL) {
        push_orphan(u);
      } else if (p != ORPHAN) {
        T res = nodes_.sink(u) ? arcs_[p].rcap : arcs_[p ^ 1].rcap;
        if (!(res > T(0))) push_orphan(u);
      }
      set_active(u);
    }
  }
  changed_.clear();
  adopt_orphans();
}

// ---- augmentation ----

template <class T, NodeLayout L>
void MaxFlow<T, L>::augment(std::uint32_t mid) {
  // mid: arc x -> y with x in S, y in T.
  T f = arcs_[mid].rcap;
  std::uint32_t x = arcs_[mid ^ 1].head, y = arcs_[mid].head;
  std::uint32_t u = x, p;
  while ((p = nodes_.parent(u)) != TERMINAL) {  // S side: flow runs parent -> child (p ^ 1)
    f = std::min(f, arcs_[p ^ 1].rcap);
    u = arcs_[p].head;
  }
  f = std::min(f, nodes_.tr(u));
  u = y;
  while ((p = nodes_.parent(u)) != TERMINAL) {  // T side: flow runs child -> parent (p)
    f = std::min(f, arcs_[p].rcap);
    u = arcs_[p].head;
  }
  f = std::min(f, T(-nodes_.tr(u)));

  arcs_[mid].rcap -= f;
  arcs_[mid ^ 1].rcap += f;
  u = x;
  for (;;) {
    p = nodes_.parent(u);
    if (p == TERMINAL) {
      nodes_.tr(u) -= f;
      if (nodes_.tr(u) == T(0)) push_orphan(u);
      break;
    }
    arcs_[p].rcap += f;
    arcs_[p ^ 1].rcap -= f;
    if (arcs_[p ^ 1].rcap == T(0)) push_orphan(u);
    u = arcs_[p].head;
  }
  u = y;
  for (;;) {
    p = nodes_.parent(u);
    if (p == TERMINAL) {
      nodes_.tr(u) += f;
      if (nodes_.tr(u) == T(0)) push_orphan(u);
      break;
    }
    arcs_[p ^ 1].rcap += f;
    arcs_[p].rcap -= f;
    if (arcs_[p].rcap == T(0)) push_orphan(u);
    u = arcs_[p].head;
  }
  flow_ += Flow(f);
  ++stats_.augmentations;
}

// ---- adoption ----

template <class T, NodeLayout L>
void MaxFlow<T, L>::process_orphan(std::uint32_t u) {
  const std::uint8_t tree = nodes_.sink(u);
  constexpr std::uint32_t INF = std::numeric_limits<std::uint32_t>::max();
  std::uint32_t best = NONE, dmin = INF;
  const std::uint32_t b = nodes_.first(u), e = nodes_.first(u + 1);
  for (std::uint32_t k = b; k < e; ++k) {
    std::uint32_t a = out_[k];
    // S: candidate parent j needs residual j -> u (arc a ^ 1); T: residual u -> j (arc a).
    if (!(tree ? arcs_[a].rcap > T(0) : arcs_[a ^ 1].rcap > T(0))) continue;
    std::uint32_t j = arcs_[a].head;
    if (nodes_.parent(j) == NONE || nodes_.sink(j) != tree) continue;
    // Distance from j to its root; INF when the chain ends in an orphan.
    std::uint32_t d = 0, w = j;
    for (;;) {
      if (nodes_.ts(w) == time_) {
        d += nodes_.dist(w);
        break;
      }
      std::uint32_t pw = nodes_.parent(w);
      ++d;
      if (pw == TERMINAL) {
        nodes_.ts(w) = time_;
        nodes_.dist(w) = 1;
        break;
      }
      if (pw == ORPHAN) {
        d = INF;
        break;
      }
      w = arcs_[pw].head;
    }
    if (d == INF) continue;
    if (d < dmin) {
      dmin = d;
      best = a;
    }
    // Stamp the chain so later walks stop early.
    for (w = j; nodes_.ts(w) != time_; w = arcs_[nodes_.parent(w)].head) {
      nodes_.ts(w) = time_;
      nodes_.dist(w) = d--;
    }
  }
  if (best != NONE) {
    nodes_.parent(u) = best;
    nodes_.ts(u) = time_;
    nodes_.dist(u) = dmin + 1;
    return;
  }
  // No parent: u becomes free; neighbours that could regrow into u become active and
  // the children of u become orphans.
  for (std::uint32_t k = b; k < e; ++k) {
    std::uint32_t a = out_[k];
    std::uint32_t j = arcs_[a].head;
    std::uint32_t pj = nodes_.parent(j);
    if (pj == NONE || nodes_.sink(j) != tree) continue;
    if (tree ? arcs_[a].rcap > T(0) : arcs_[a ^ 1].rcap > T(0)) set_active(j);
    if (pj < ORPHAN && arcs_[pj].head == u) push_orphan(j);
  }
  nodes_.parent(u) = NONE;
}

template <class T, NodeLayout L>
void MaxFlow<T, L>::adopt_orphans() {
  for (std::size_t k = 0; k < orphans_.size(); ++k) {
    std::uint32_t u = orphans_[k];
    if (nodes_.parent(u) != ORPHAN) continue;  // re-hung meanwhile (tree reuse)
    ++stats_.orphans;
    process_orphan(u);
  }
  orphans_.clear();
}

// ---- main loop ----

template <class T, NodeLayout L>
typename MaxFlow<T, L>::Flow MaxFlow<T, L>::solve(bool reuse_trees) {
  if (!csr_valid_) build_csr();
  if (reuse_trees && solved_)
    init_reuse();
  else
    init_trees();

  std::uint32_t cur = NONE;  // node kept across an augmentation to resume its scan
  for (;;) {
    std::uint32_t u = cur;
    if (u == NONE || nodes_.parent(u) == NONE) {
      u = next_active();
      if (u == NONE) break;
    }
    cur = NONE;
    std::uint32_t mid = NONE;
    const std::uint32_t b = nodes_.first(u), e = nodes_.first(u + 1);
    const std::uint32_t tsu = nodes_.ts(u), du = nodes_.dist(u);
    if (!nodes_.sink(u)) {
      for (std::uint32_t k = b; k < e; ++k) {
        std::uint32_t a = out_[k];
        if (!(arcs_[a].rcap > T(0))) continue;
        std::uint32_t j = arcs_[a].head;
        std::uint32_t pj = nodes_.parent(j);
        if (pj == NONE) {
          nodes_.parent(j) = a ^ 1;
          nodes_.sink(j) = 0;
          nodes_.ts(j) = tsu;
          nodes_.dist(j) = du + 1;
          set_active(j);
          ++stats_.grown;
        } else if (nodes_.sink(j)) {
          mid = a;
          break;
        } else if (nodes_.ts(j) <= tsu && nodes_.dist(j) > du) {
          // j is in S too and u offers a shorter route to the root: re-hang j.
          nodes_.parent(j) = a ^ 1;
          nodes_.ts(j) = tsu;
          nodes_.dist(j) = du + 1;
        }
      }
    } else {
      for (std::uint32_t k = b; k < e; ++k) {
        std::uint32_t a = out_[k];
        if (!(arcs_[a ^ 1].rcap > T(0))) continue;
        std::uint32_t j = arcs_[a].head;
        std::uint32_t pj = nodes_.parent(j);
        if (pj == NONE) {
          nodes_.parent(j) = a ^ 1;
          nodes_.sink(j) = 1;
          nodes_.ts(j) = tsu;
          nodes_.dist(j) = du + 1;
          set_active(j);
          ++stats_.grown;
        } else if (!nodes_.sink(j)) {
          mid = a ^ 1;
          break;
        } else if (nodes_.ts(j) <= tsu && nodes_.dist(j) > du) {
          nodes_.parent(j) = a ^ 1;
          nodes_.ts(j) = tsu;
          nodes_.dist(j) = du + 1;
        }
      }
    }
    if (mid == NONE) continue;  // u exhausted: it stays passive (left the queue)
    cur = u;                    // u may have more paths: resume it after the repair
    ++time_;
    augment(mid);
    adopt_orphans();
  }
  solved_ = true;
  return flow_;
}

template <class T, NodeLayout L>
bool MaxFlow<T, L>::source_side(std::uint32_t u) const {
  return nodes_.parent(u) != NONE && !nodes_.sink(u);
}

template <class T, NodeLayout L>
std::size_t MaxFlow<T, L>::memory_bytes() const {
  return nodes_.bytes() + arcs_.capacity() * sizeof(Arc) + out_.capacity() * 4 +
         (orphans_.capacity() + changed_.capacity()) * 4;
}

template <class T, NodeLayout L>
bool MaxFlow<T, L>::check_trees(const char** why) const {
  auto bad = [&](const char* w) {
    if (why) *why = w;
    return false;
  };
  for (std::uint32_t u = 0; u < n_; ++u) {
    std::uint32_t p = nodes_.parent(u);
    if (p == NONE) continue;
    if (p == ORPHAN) return bad("orphan left after solve");
    bool snk = nodes_.sink(u);
    if (p == TERMINAL) {
      if (snk ? !(nodes_.tr(u) < T(0)) : !(nodes_.tr(u) > T(0))) return bad("terminal child without residual");
      continue;
    }
    if (p >= arcs_.size() || arcs_[p ^ 1].head != u) return bad("parent arc does not leave the node");
    std::uint32_t q = arcs_[p].head;
    if (nodes_.parent(q) == NONE || bool(nodes_.sink(q)) != snk) return bad("parent in another tree or free");
    if (!(snk ? arcs_[p].rcap > T(0) : arcs_[p ^ 1].rcap > T(0))) return bad("saturated tree arc");
  }
  // At the end no residual arc may lead from S to a node outside S (else flow not max).
  if (solved_ && csr_valid_)
    for (std::uint32_t u = 0; u < n_; ++u) {
      if (!source_side(u)) continue;
      for (std::uint32_t k = nodes_.first(u); k < nodes_.first(u + 1); ++k) {
        std::uint32_t a = out_[k];
        if (arcs_[a].rcap > T(0) && !source_side(arcs_[a].head)) return bad("residual arc leaves S");
      }
      if (nodes_.tr(u) < T(0)) return bad("S node with residual to t");
    }
  return true;
}

template class MaxFlow<std::int32_t, NodeLayout::packed>;
template class MaxFlow<std::int64_t, NodeLayout::packed>;
template class MaxFlow<float, NodeLayout::packed>;
template class MaxFlow<double, NodeLayout::packed>;
template class MaxFlow<std::int32_t, NodeLayout::split>;
template class MaxFlow<std::int64_t, NodeLayout::split>;
template class MaxFlow<float, NodeLayout::split>;
template class MaxFlow<double, NodeLayout::split>;

}  // namespace vseg::cluster
