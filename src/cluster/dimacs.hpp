// DIMACS max-flow format reader (the 1st DIMACS Implementation Challenge, 1991):
//
//   c comment
//   p max N M          N nodes numbered 1..N, M arcs
//   n ID s             the source
//   n ID t             the sink
//   a U V CAP          arc U -> V with capacity CAP >= 0 (integers in the standard; reals accepted)
//
// Errors name the file and line ("g.max:12: arc 17 -> 3 references node 17 > N = 10").
#pragma once
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "cluster/maxflow.hpp"

namespace vseg::cluster {

struct DimacsGraph {
  std::uint32_t num_nodes = 0;           // N
  std::uint32_t source = 0, sink = 0;    // 0-based ids
  std::vector<std::uint32_t> tail, head; // #M arcs, 0-based, file order
  std::vector<double> cap;               // #M
  bool integral = true;                  // every capacity is an integer below 2^53
};

DimacsGraph read_dimacs_max(const std::string& path);
// Parses text; `name` is used in error messages in place of a path.
DimacsGraph parse_dimacs_max(std::string_view text, const std::string& name);

// Loads the graph into g (which must be empty): every node except s and t becomes a
// MaxFlow node; s -> v and v -> t arcs become terminal weights, s -> t arcs constant flow,
// arcs into s or out of t are dropped (they never carry flow). node_of[id] is the MaxFlow
// node of DIMACS node id (0-based), or MaxFlow::NONE for s and t. T = int64_t or double
// (capacities of int64_t graphs must be integral).
template <class T>
void load_dimacs(const DimacsGraph& in, MaxFlow<T>& g, std::vector<std::uint32_t>& node_of);

}  // namespace vseg::cluster
