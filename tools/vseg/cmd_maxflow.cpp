// vseg maxflow GRAPH.max: Boykov–Kolmogorov max-flow of a DIMACS max-flow file.
//
// Output:
//   flow:              15
//   source-side nodes: 3        (including s; the minimal min-cut side)
//   nodes: 6  arcs: 8
//   time: read 0.001 s, build 0.000 s, flow 0.000 s
// Integral capacities are solved with 64-bit integers (when their total fits 2^62), others
// in double; capacities leaving s (or entering t) beyond the double range are refused.
#include <algorithm>
#include <cinttypes>
#include <cmath>
#include <cstdio>

#include "cli.hpp"
#include "cluster/dimacs.hpp"
#include "cluster/maxflow.hpp"
#include "core/error.hpp"
#include "core/report.hpp"

namespace vseg {
namespace {

template <class T>
void solve_and_print(const cluster::DimacsGraph& d, double t_read) {
  double t0 = wall_seconds();
  cluster::MaxFlow<T> g;
  std::vector<std::uint32_t> node_of;
  cluster::load_dimacs(d, g, node_of);
  double t1 = wall_seconds();
  auto flow = g.solve();
  double t2 = wall_seconds();
  std::size_t side = 1;  // s
  for (std::uint32_t v = 0; v < d.num_nodes; ++v)
    if (node_of[v] != cluster::MaxFlow<T>::NONE && g.source_side(node_of[v])) ++side;
  if constexpr (std::is_integral_v<T>)
    std::printf("flow:              %" PRId64 "\n", std::int64_t(flow));
  else
    std::printf("flow:              %.17g\n", double(flow));
  std::printf("source-side nodes: %zu\n", side);
  std::printf("nodes: %u  arcs: %zu\n", d.num_nodes, d.tail.size());
  std::printf("time: read %.3f s, build %.3f s, flow %.3f s\n", t_read, t1 - t0, t2 - t1);
}

int run_maxflow(cli::Args& a) {
  std::string path = a.positional("GRAPH.max");
  a.finish();
  double t0 = wall_seconds();
  cluster::DimacsGraph d = cluster::read_dimacs_max(path);
  double t_read = wall_seconds() - t0;
  // The flow is at most the capacity leaving s (and the capacity entering t); every sum the
  // solver forms stays below the total capacity. Integral graphs whose total fits 2^62 are
  // solved in int64 (beyond, int64 sums could overflow: solved in double instead); a flow
  // bound beyond the double range is an error, not an "inf" flow.
  double total = 0, out_s = 0, in_t = 0;
  for (std::size_t e = 0; e < d.cap.size(); ++e) {
    total += d.cap[e];
    if (d.tail[e] == d.source && d.head[e] != d.source) out_s += d.cap[e];
    if (d.head[e] == d.sink && d.tail[e] != d.sink) in_t += d.cap[e];
  }
  if (!std::isfinite(std::min(out_s, in_t))) {
    char b[160];
    std::snprintf(b, sizeof b, "the capacities %s add up to more than the double range: the flow would overflow",
                  std::isfinite(out_s) ? "entering the sink" : "leaving the source");
    fail(path, b);
  }
  if (d.integral && total < 0x1p62)
    solve_and_print<std::int64_t>(d, t_read);
  else
    solve_and_print<double>(d, t_read);
  return 0;
}

cli::Registrar reg{{
    .name = "maxflow",
    .stage = cli::Stage::baselines,
    .rank = 6,
    .usage = "GRAPH.max",
    .summary = "min-cut/max-flow of a DIMACS graph (Boykov-Kolmogorov)",
    .run = run_maxflow,
}};

}  // namespace
}  // namespace vseg
