// Lab 09, reference solution: one residual graph, two algorithms. The BK implementation is
// the plain algorithm (no distance or timestamp heuristics in the adoption's origin test).
#include <algorithm>
#include <deque>
#include <limits>
#include <stdexcept>
#include <vector>

#include "common/lab.hpp"
#include "lab.hpp"

namespace lab09 {
namespace {

constexpr std::uint32_t NONE = ~std::uint32_t(0);
constexpr std::uint32_t TERMINAL = NONE - 1;
constexpr std::uint32_t ORPHAN = NONE - 2;

struct Residual {
  std::uint32_t n;
  std::vector<std::uint32_t> head;     // arc -> head node
  std::vector<std::int64_t> cap;       // arc -> residual capacity
  std::vector<std::vector<std::uint32_t>> out;  // node -> out arcs
  std::vector<std::int64_t> tr;        // signed terminal residual
  std::int64_t flow = 0;

  explicit Residual(const Graph& g) : n(g.n), out(g.n), tr(g.n) {
    if (g.source_cap.size() != g.n || g.sink_cap.size() != g.n) throw std::invalid_argument("maxflow: terminal capacities");
    for (const auto& e : g.edges) {
      if (e.u >= g.n || e.v >= g.n || e.cap < 0 || e.rev_cap < 0) throw std::invalid_argument("maxflow: bad edge");
      out[e.u].push_back(std::uint32_t(head.size()));
      head.push_back(e.v), cap.push_back(e.cap);
      out[e.v].push_back(std::uint32_t(head.size()));
      head.push_back(e.u), cap.push_back(e.rev_cap);
    }
    for (std::uint32_t u = 0; u < n; ++u) {
      const std::int64_t cs = g.source_cap[u], ct = g.sink_cap[u];
      if (cs < 0 || ct < 0) throw std::invalid_argument("maxflow: negative terminal capacity");
      flow += std::min(cs, ct);  // s -> u -> t directly
      tr[u] = cs - ct;
    }
  }
  std::uint32_t tail(std::uint32_t a) const { return head[a ^ 1]; }

  // nodes reachable from s in the residual graph
  std::vector<std::uint8_t> source_set() const {
    std::vector<std::uint8_t> seen(n, 0);
    std::deque<std::uint32_t> q;
    for (std::uint32_t u = 0; u < n; ++u)
      if (tr[u] > 0) seen[u] = 1, q.push_back(u);
    while (!q.empty()) {
      const std::uint32_t u = q.front();
      q.pop_front();
      for (std::uint32_t a : out[u])
        if (cap[a] > 0 && !seen[head[a]]) seen[head[a]] = 1, q.push_back(head[a]);
    }
    return seen;
  }
};

}  // namespace

Cut edmonds_karp(const Graph& g) {
  Residual r(g);
  std::vector<std::uint32_t> pred(g.n);  // arc into the node on the BFS tree; TERMINAL: from s
  for (;;) {
    std::fill(pred.begin(), pred.end(), NONE);
    std::deque<std::uint32_t> q;
    for (std::uint32_t u = 0; u < g.n; ++u)
      if (r.tr[u] > 0) pred[u] = TERMINAL, q.push_back(u);
    std::uint32_t last = NONE;  // a node with residual to t
    while (!q.empty() && last == NONE) {
      const std::uint32_t u = q.front();
      q.pop_front();
      if (r.tr[u] < 0) {
        last = u;
        break;
      }
      for (std::uint32_t a : r.out[u])
        if (r.cap[a] > 0 && pred[r.head[a]] == NONE) pred[r.head[a]] = a, q.push_back(r.head[a]);
    }
    if (last == NONE) break;
    std::int64_t b = -r.tr[last];
    std::uint32_t x = last;
    for (; pred[x] != TERMINAL; x = r.tail(pred[x])) b = std::min(b, r.cap[pred[x]]);
    b = std::min(b, r.tr[x]);
    r.tr[last] += b;
    for (x = last; pred[x] != TERMINAL; x = r.tail(pred[x])) r.cap[pred[x]] -= b, r.cap[pred[x] ^ 1] += b;
    r.tr[x] -= b;
    r.flow += b;
  }
  return {r.flow, r.source_set()};
}

Cut boykov_kolmogorov(const Graph& g, BkStats* stats) {
  Residual r(g);
  enum : std::uint8_t { FREE, S, T };
  const std::uint32_t n = g.n;
  std::vector<std::uint8_t> tree(n, FREE), active(n, 0);
  std::vector<std::uint32_t> parent(n, NONE);  // arc from the node to its parent, or TERMINAL / ORPHAN
  std::deque<std::uint32_t> act, orphans;
  BkStats st;
  auto activate = [&](std::uint32_t u) {
    if (!active[u]) active[u] = 1, act.push_back(u);
  };
  for (std::uint32_t u = 0; u < n; ++u) {
    if (r.tr[u] > 0) tree[u] = S, parent[u] = TERMINAL, activate(u);
    if (r.tr[u] < 0) tree[u] = T, parent[u] = TERMINAL, activate(u);
  }
  // does x's chain of parents reach the terminal (no orphan on the way)?
  auto rooted = [&](std::uint32_t x) {
    for (;;) {
      if (parent[x] == TERMINAL) return true;
      if (parent[x] == ORPHAN || parent[x] == NONE) return false;
      x = r.head[parent[x]];
    }
  };
  for (;;) {
    // growth
    std::uint32_t meet = NONE;  // an arc from an S node to a T node with residual
    while (!act.empty() && meet == NONE) {
      const std::uint32_t u = act.front();
      if (tree[u] == FREE) {
        act.pop_front();
        active[u] = 0;
        continue;
      }
      for (std::uint32_t a : r.out[u]) {
        const std::uint32_t v = r.head[a];
        const std::int64_t res = tree[u] == S ? r.cap[a] : r.cap[a ^ 1];  // u -> v for S, v -> u for T
        if (res <= 0) continue;
        if (tree[v] == FREE) {
          tree[v] = tree[u];
          parent[v] = a ^ 1;  // v -> u
          activate(v);
        } else if (tree[v] != tree[u]) {
          meet = tree[u] == S ? a : a ^ 1;
          break;
        }
      }
      if (meet == NONE) {
        act.pop_front();
        active[u] = 0;
      }
    }
    if (meet == NONE) break;
    // augmentation
    std::int64_t b = r.cap[meet];
    std::uint32_t x = r.tail(meet);
    for (; parent[x] != TERMINAL; x = r.head[parent[x]]) b = std::min(b, r.cap[parent[x] ^ 1]);
    b = std::min(b, r.tr[x]);
    x = r.head[meet];
    for (; parent[x] != TERMINAL; x = r.head[parent[x]]) b = std::min(b, r.cap[parent[x]]);
    b = std::min(b, -r.tr[x]);
    r.cap[meet] -= b, r.cap[meet ^ 1] += b;
    for (x = r.tail(meet);;) {
      if (parent[x] == TERMINAL) {
        r.tr[x] -= b;
        if (r.tr[x] == 0) parent[x] = ORPHAN, orphans.push_back(x);
        break;
      }
      const std::uint32_t a = parent[x], p = r.head[a];
      r.cap[a ^ 1] -= b, r.cap[a] += b;
      if (r.cap[a ^ 1] == 0) parent[x] = ORPHAN, orphans.push_back(x);
      x = p;
    }
    for (x = r.head[meet];;) {
      if (parent[x] == TERMINAL) {
        r.tr[x] += b;
        if (r.tr[x] == 0) parent[x] = ORPHAN, orphans.push_back(x);
        break;
      }
      const std::uint32_t a = parent[x], p = r.head[a];
      r.cap[a] -= b, r.cap[a ^ 1] += b;
      if (r.cap[a] == 0) parent[x] = ORPHAN, orphans.push_back(x);
      x = p;
    }
    r.flow += b;
    ++st.augmentations;
    // adoption
    while (!orphans.empty()) {
      const std::uint32_t o = orphans.front();
      orphans.pop_front();
      ++st.orphans;
      const std::uint8_t t = tree[o];
      if ((t == S && r.tr[o] > 0) || (t == T && r.tr[o] < 0)) {
        parent[o] = TERMINAL;
        continue;
      }
      std::uint32_t found = NONE;
      for (std::uint32_t a : r.out[o]) {
        const std::uint32_t y = r.head[a];
        const std::int64_t res = t == S ? r.cap[a ^ 1] : r.cap[a];  // y -> o for S, o -> y for T
        if (tree[y] == t && res > 0 && rooted(y)) {
          found = a;
          break;
        }
      }
      if (found != NONE) {
        parent[o] = found;
        continue;
      }
      for (std::uint32_t a : r.out[o]) {
        const std::uint32_t y = r.head[a];
        if (tree[y] != t) continue;
        const std::int64_t res = t == S ? r.cap[a ^ 1] : r.cap[a];
        if (res > 0) activate(y);
        if (parent[y] == (a ^ 1)) parent[y] = ORPHAN, orphans.push_back(y);  // y's parent was o
      }
      tree[o] = FREE;
      parent[o] = NONE;
    }
  }
  if (stats) *stats = st;
  return {r.flow, r.source_set()};
}

}  // namespace lab09
