// Lab 09, your file (labs/09-maxflow/README.md). Not allowed: the engine's cluster/maxflow.hpp.
#include <cstdint>
#include <vector>

#include "common/lab.hpp"
#include "lab.hpp"

namespace lab09 {

// Suggested residual graph: arcs in pairs (edge e: arc 2e u -> v, arc 2e + 1 v -> u, so the
// reverse of arc a is a ^ 1), residual capacities per arc, out-arc lists per node, and one
// signed terminal residual per node, tr[u] = source_cap - sink_cap after pushing
// min(source_cap, sink_cap) straight through s -> u -> t (tr > 0: s -> u has tr left;
// tr < 0: u -> t has -tr left). BFS from s over s -> u (tr > 0) and residual arcs until a
// node with tr < 0 is reached; push the bottleneck; repeat. Finally the BFS set is the cut.
Cut edmonds_karp(const Graph& g) {
  (void)g;
  throw lab::NotImplemented("edmonds_karp");
}

// Per node: tree (free / S / T), parent arc (the arc from the node to its parent, or
// "terminal" for a child of s or t), a FIFO of active nodes.
//  growth: an active S node u offers every arc u -> v with residual to a free v (v joins S);
//          an arc into a T node closes a path. (T nodes: arcs v -> u, mirrored.)
//  augment: bottleneck along s -> ... -> u -> v -> ... -> t, push it; tree arcs (and terminal
//          arcs) that saturate make their child an orphan.
//  adoption: an orphan looks for a new parent in its own tree through a residual arc, whose
//          root chain reaches the terminal (walk up: an orphan on the way disqualifies it);
//          an S orphan with tr > 0 (T: tr < 0) reattaches to the terminal. Without a parent it
//          becomes free: its children become orphans, its tree neighbours with a residual arc
//          to it become active.
Cut boykov_kolmogorov(const Graph& g, BkStats* stats) {
  (void)g, (void)stats;
  throw lab::NotImplemented("boykov_kolmogorov");
}

}  // namespace lab09
