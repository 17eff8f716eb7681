// bench_cluster: max-flow and GMM-EM against their peers, same inputs side by side.
//
//   bench_cluster [--runs 5] [--grid 100] [--tets both|delaunay|kuhn] [--dt-points 155000]
//                 [--cubes 55] [--gmm-n 1000000] [--gmm-iter 50] [--sklearn-runs 5]
//                 [--skip-maxflow] [--skip-gmm] [--no-tet-graph] [--only-tet-graph] [--csv FILE]
//
// Max-flow inputs (double capacities, identical for every solver):
//   grid  : N^3 6-connected segmentation grid of a noisy two-region image (a ball of
//           intensity 1 in 0, Gaussian noise sd 0.35); t-links from the two class
//           likelihoods, n-links 1.5 exp(-dI^2 / 2 0.5^2) / dist (graph_builders.hpp);
//   tets  : face-adjacency graph of (i) the Delaunay triangulation (delaunay module) of
//           155 k uniform random points in a 55 mm cube (~1 M tets) and (ii) a perturbed-grid
//           Kuhn tetrahedralisation (6 C^3 tets, ~1 M for C = 55), both with spatially
//           coherent features (ball + slab, noise sd 0.35), t-links from likelihoods,
//           n-links 1.5 exp(-df^2 / 2 0.5^2).
// Solvers: ours (MaxFlow<double>, packed and split node layouts), Kolmogorov's maxflow 3.0
// (VSEG_HAVE_BK_REFERENCE, Graph<double,double,double> from libmaxflow), Boost's
// boykov_kolmogorov_max_flow on a compressed_sparse_row_graph (VSEG_HAVE_BOOST_GRAPH;
// needs explicit s/t vertices and reverse edges). Phases: build (from the edge lists to a
// solvable graph) and flow; memory = resident-set growth while the graph is alive.
// Tet graph: the Delaunay mesh's max-flow problem built from the mesh (bench_tet_graph).
// GMM: n two-feature samples from 3 overlapping Gaussians, 3 components, full covariance,
// fixed iterations, same initial weights/means/covariances for us and scikit-learn
// (/usr/bin/python3, GaussianMixture(tol=0), data through a temporary file); time per
// iteration and the final average log-likelihood per sample of both.
//
// Median of --runs runs after one warm-up; table on stdout, CSV rows (git sha, date, CPU,
// compiler, flags, threads, seed, input, n, phase, seconds, rss) on stdout or --csv.
#include <malloc.h>
#include <omp.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "classify/tet_graph.hpp"
#include "cluster/gmm_em.hpp"
#include "cluster/graph_builders.hpp"
#include "cluster/maxflow.hpp"
#include "cluster/samples.hpp"
#include "core/error.hpp"
#include "core/report.hpp"
#include "delaunay/triangulation.hpp"
#include "mesh/tet_adjacency.hpp"

#ifdef VSEG_HAVE_BK_REFERENCE
#include <maxflow/graph.h>
#endif
#ifdef VSEG_HAVE_BOOST_GRAPH
#include <boost/graph/boykov_kolmogorov_max_flow.hpp>
#include <boost/graph/compressed_sparse_row_graph.hpp>
#endif

using namespace vseg;
using namespace vseg::cluster;

namespace {

constexpr std::uint64_t kSeed = 20261212;

std::string shell(const std::string& cmd) {
  std::string out;
  if (FILE* p = popen(cmd.c_str(), "r")) {
    char b[512];
    while (fgets(b, sizeof b, p)) out += b;
    pclose(p);
  }
  while (!out.empty() && (out.back() == '\n' || out.back() == '\r')) out.pop_back();
  return out;
}

double rss_mb() {  // current resident set, MiB
  long pages = 0, resident = 0;
  if (FILE* f = std::fopen("/proc/self/statm", "r")) {
    if (std::fscanf(f, "%ld %ld", &pages, &resident) != 2) resident = 0;
    std::fclose(f);
  }
  return double(resident) * double(sysconf(_SC_PAGESIZE)) / (1024.0 * 1024.0);
}

// Peak resident set since the last reset_peak(), MiB (VmHWM; reset through clear_refs).
void reset_peak() {
  if (FILE* f = std::fopen("/proc/self/clear_refs", "w")) {
    std::fputs("5", f);
    std::fclose(f);
  }
}
double peak_mb() {
  double kb = 0;
  if (FILE* f = std::fopen("/proc/self/status", "r")) {
    char line[256];
    while (std::fgets(line, sizeof line, f))
      if (!std::strncmp(line, "VmHWM:", 6)) kb = std::atof(line + 6);
    std::fclose(f);
  }
  return kb / 1024.0;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0 : v[v.size() / 2];
}

double gauss(SplitMix64& r) {
  return std::sqrt(-2 * std::log(1 - r.uniform())) * std::cos(6.283185307179586 * r.uniform());
}

struct Csv {
  std::string sha, date, cpu, compiler, flags;
  int threads = 1;
  std::vector<std::string> rows;
  void add(const std::string& input, std::size_t n, const std::string& phase, double sec, double rss) {
    char b[1024];
    std::snprintf(b, sizeof b, "%s,%s,\"%s\",\"%s\",\"%s\",%d,%llu,%s,%zu,%s,%.6f,%.1f", sha.c_str(), date.c_str(),
                  cpu.c_str(), compiler.c_str(), flags.c_str(), threads, (unsigned long long)kSeed, input.c_str(), n,
                  phase.c_str(), sec, rss);
    rows.push_back(b);
  }
};

// ---------------------------------------------------------------- max-flow inputs

BinaryCut grid_problem(int N) {
  std::vector<float> I(std::size_t(N) * N * N);
  std::vector<double> D(2 * I.size());
  SplitMix64 rng(kSeed);
  const double c = (N - 1) / 2.0, R = 0.3 * N, sd = 0.35;
  for (int k = 0; k < N; ++k)
    for (int j = 0; j < N; ++j)
      for (int i = 0; i < N; ++i) {
        std::size_t p = i + std::size_t(N) * (j + std::size_t(N) * k);
        double r = std::sqrt((i - c) * (i - c) + (j - c) * (j - c) + (k - c) * (k - c));
        I[p] = float((r < R ? 1.0 : 0.0) + sd * gauss(rng));
        D[2 * p] = (I[p] - 1.0) * (I[p] - 1.0) / (2 * sd * sd);  // label 0 = object (source)
        D[2 * p + 1] = double(I[p]) * I[p] / (2 * sd * sd);
      }
  return grid_binary_cut({N, N, N}, {1, 1, 1}, I.data(), D.data(), GridConnectivity::six, 0.5, 1.5);
}

// Features and terms on a tet mesh (xyz 3 * #V, tets 4 * #T) inside the box [0, C]^3: a
// ball of radius 0.3 C plus a slab z < 0.15 C have value 1, the rest 0, noise sd 0.35;
// t-links from the two likelihoods, n-links 1.5 exp(-df^2 / 2 0.5^2) over shared faces.
BinaryCut tet_cut(const std::vector<double>& xyz, const std::vector<std::uint32_t>& tets, double C) {
  const std::uint32_t nt = std::uint32_t(tets.size() / 4);
  std::vector<std::uint32_t> adj = tet_face_adjacency(tets.data(), nt), off, nb;
  face_adjacency_csr(adj.data(), nt, off, nb);
  SplitMix64 rng(kSeed + 1);
  std::vector<double> f(nt);
  const double c = C / 2.0, sd = 0.35;
  BinaryCut b;
  b.n = nt;
  b.cap_source.resize(nt);
  b.cap_sink.resize(nt);
  for (std::uint32_t t = 0; t < nt; ++t) {
    double g[3] = {0, 0, 0};
    for (int i = 0; i < 4; ++i)
      for (int k = 0; k < 3; ++k) g[k] += xyz[3 * std::size_t(tets[4 * t + i]) + k] / 4;
    double r = std::sqrt((g[0] - c) * (g[0] - c) + (g[1] - c) * (g[1] - c) + (g[2] - c) * (g[2] - c));
    bool obj = r < 0.3 * C || g[2] < 0.15 * C;
    f[t] = (obj ? 1.0 : 0.0) + sd * gauss(rng);
    double d0 = (f[t] - 1) * (f[t] - 1) / (2 * sd * sd), d1 = f[t] * f[t] / (2 * sd * sd), m = std::min(d0, d1);
    b.cap_source[t] = d1 - m;
    b.cap_sink[t] = d0 - m;
  }
  b.nlinks = adjacency_nlinks(nt, off.data(), nb.data(), f.data(), 1, 0.5, 1.5);
  return b;
}

// Perturbed-grid Kuhn tetrahedralisation, 6 C^3 tets.
BinaryCut kuhn_problem(int C) {
  std::vector<double> xyz;
  std::vector<std::uint32_t> tets;
  kuhn_tet_mesh(C, C, C, 0.15, kSeed, xyz, tets);
  return tet_cut(xyz, tets, C);
}

// Delaunay triangulation (delaunay module) of np uniform random points in [0, C]^3.
TetMesh delaunay_mesh(std::size_t np, double C) {
  SplitMix64 rng(kSeed + 3);
  Points pts;
  pts.reserve(np);
  for (std::size_t i = 0; i < np; ++i) pts.push_back({C * rng.uniform(), C * rng.uniform(), C * rng.uniform()});
  Triangulation dt(pts);
  return dt.to_tet_mesh();
}
BinaryCut delaunay_problem(std::size_t np, double C) {
  TetMesh m = delaunay_mesh(np, C);
  std::vector<double> xyz(3 * m.num_points());
  for (std::size_t v = 0; v < m.num_points(); ++v) {
    Vec3 p = m.points[v];
    xyz[3 * v] = p.x, xyz[3 * v + 1] = p.y, xyz[3 * v + 2] = p.z;
  }
  return tet_cut(xyz, m.tet, C);
}

// ---------------------------------------------------------------- solvers

struct FlowRun {
  double build = 0, flow_time = 0, rss = 0, flow = 0;
  std::size_t source_side = 0;
  std::size_t bytes = 0;  // own accounting where available
};

template <NodeLayout L>
FlowRun run_ours(const BinaryCut& b) {
  FlowRun r;
  reset_peak();
  double m0 = rss_mb(), t0 = wall_seconds();
  auto g = std::make_unique<MaxFlow<double, L>>(b.n, b.nlinks.size());
  for (std::uint32_t p = 0; p < b.n; ++p)
    if (b.cap_source[p] != 0 || b.cap_sink[p] != 0) g->add_tweights(p, b.cap_source[p], b.cap_sink[p]);
  for (std::size_t e = 0; e < b.nlinks.size(); ++e) g->add_edge(b.nlinks.u[e], b.nlinks.v[e], b.nlinks.w[e], b.nlinks.w[e]);
  g->prepare();
  double t1 = wall_seconds();
  r.flow = g->solve();
  double t2 = wall_seconds();
  r.build = t1 - t0;
  r.flow_time = t2 - t1;
  r.rss = std::max(rss_mb(), peak_mb()) - m0;
  r.bytes = g->memory_bytes();
  for (std::uint32_t p = 0; p < b.n; ++p) r.source_side += g->source_side(p);
  return r;
}

#ifdef VSEG_HAVE_BK_REFERENCE
FlowRun run_reference(const BinaryCut& b) {
  using G = maxflow::Graph<double, double, double>;
  FlowRun r;
  reset_peak();
  double m0 = rss_mb(), t0 = wall_seconds();
  auto g = std::make_unique<G>(int(b.n), int(b.nlinks.size()));
  g->add_node(int(b.n));
  for (std::uint32_t p = 0; p < b.n; ++p)
    if (b.cap_source[p] != 0 || b.cap_sink[p] != 0) g->add_tweights(int(p), b.cap_source[p], b.cap_sink[p]);
  for (std::size_t e = 0; e < b.nlinks.size(); ++e)
    g->add_edge(int(b.nlinks.u[e]), int(b.nlinks.v[e]), b.nlinks.w[e], b.nlinks.w[e]);
  double t1 = wall_seconds();
  r.flow = g->maxflow();
  double t2 = wall_seconds();
  r.build = t1 - t0;
  r.flow_time = t2 - t1;
  r.rss = std::max(rss_mb(), peak_mb()) - m0;
  for (std::uint32_t p = 0; p < b.n; ++p) r.source_side += g->what_segment(int(p), G::SINK) == G::SOURCE;
  return r;
}
#endif

#ifdef VSEG_HAVE_BOOST_GRAPH
struct BEdge {
  double cap = 0, res = 0;
};
using BGraph = boost::compressed_sparse_row_graph<boost::directedS, boost::no_property, BEdge>;

FlowRun run_boost(const BinaryCut& b) {
  using E = boost::graph_traits<BGraph>::edge_descriptor;
  using V = boost::graph_traits<BGraph>::vertex_descriptor;
  FlowRun r;
  reset_peak();
  double m0 = rss_mb(), t0 = wall_seconds();
  const std::size_t n = b.n, s = n, t = n + 1;
  // Arc list in pairs (2i, 2i+1 reverse of each other), then a CSR graph keeping the order
  // per source; the pair partner of each CSR edge gives the reverse map.
  std::vector<std::pair<std::size_t, std::size_t>> ends;
  std::vector<BEdge> props;
  std::size_t tl = 0;
  for (std::size_t p = 0; p < n; ++p) tl += (b.cap_source[p] != 0) + (b.cap_sink[p] != 0);
  ends.reserve(2 * (b.nlinks.size() + tl));
  props.reserve(ends.capacity());
  auto pair_arc = [&](std::size_t u, std::size_t v, double c, double rc) {
    ends.emplace_back(u, v);
    props.push_back({c, 0});
    ends.emplace_back(v, u);
    props.push_back({rc, 0});
  };
  for (std::size_t e = 0; e < b.nlinks.size(); ++e) pair_arc(b.nlinks.u[e], b.nlinks.v[e], b.nlinks.w[e], b.nlinks.w[e]);
  for (std::size_t p = 0; p < n; ++p) {
    if (b.cap_source[p] != 0) pair_arc(s, p, b.cap_source[p], 0);
    if (b.cap_sink[p] != 0) pair_arc(p, t, b.cap_sink[p], 0);
  }
  // Counting sort by source so original arc i lands at CSR index pos[i].
  const std::size_t m = ends.size();
  std::vector<std::size_t> start(n + 3, 0), pos(m);
  for (auto& uv : ends) ++start[uv.first + 1];
  for (std::size_t v = 0; v < n + 2; ++v) start[v + 1] += start[v];
  {
    std::vector<std::size_t> cur(start.begin(), start.end() - 1);
    for (std::size_t i = 0; i < m; ++i) pos[i] = cur[ends[i].first]++;
  }
  std::vector<std::pair<std::size_t, std::size_t>> sends(m);
  std::vector<BEdge> sprops(m);
  for (std::size_t i = 0; i < m; ++i) sends[pos[i]] = ends[i], sprops[pos[i]] = props[i];
  std::vector<std::pair<std::size_t, std::size_t>>().swap(ends);
  std::vector<BEdge>().swap(props);
  BGraph g(boost::edges_are_sorted, sends.begin(), sends.end(), sprops.begin(), n + 2);
  std::vector<std::pair<std::size_t, std::size_t>>().swap(sends);
  std::vector<BEdge>().swap(sprops);
  auto eidx = get(boost::edge_index, g);
  std::vector<E> by_index(m), rev(m);
  for (auto [ei, ee] = edges(g); ei != ee; ++ei) by_index[get(eidx, *ei)] = *ei;
  for (std::size_t i = 0; i < m; ++i) rev[pos[i]] = by_index[pos[i ^ 1]];
  std::vector<E> pred(n + 2);
  std::vector<boost::default_color_type> color(n + 2);
  std::vector<long> dist(n + 2);
  auto vidx = get(boost::vertex_index, g);
  double t1 = wall_seconds();
  r.flow = boost::boykov_kolmogorov_max_flow(
      g, get(&BEdge::cap, g), get(&BEdge::res, g), boost::make_iterator_property_map(rev.begin(), eidx),
      boost::make_iterator_property_map(pred.begin(), vidx), boost::make_iterator_property_map(color.begin(), vidx),
      boost::make_iterator_property_map(dist.begin(), vidx), vidx, V(s), V(t));
  double t2 = wall_seconds();
  r.build = t1 - t0;
  r.flow_time = t2 - t1;
  r.rss = std::max(rss_mb(), peak_mb()) - m0;
  for (std::size_t p = 0; p < n; ++p) r.source_side += color[p] == boost::black_color;
  return r;
}
#endif

void bench_maxflow(const std::string& name, const BinaryCut& b, int runs, Csv& csv) {
  struct Solver {
    std::string name;
    std::function<FlowRun(const BinaryCut&)> run;
    std::vector<double> build, flow, rss;
    FlowRun last;
  };
  std::vector<Solver> solvers;
  solvers.push_back({"ours (packed)", run_ours<NodeLayout::packed>, {}, {}, {}, {}});  // the default
  solvers.push_back({"ours (split)", run_ours<NodeLayout::split>, {}, {}, {}, {}});
#ifdef VSEG_HAVE_BK_REFERENCE
  solvers.push_back({"kolmogorov 3.0", run_reference, {}, {}, {}, {}});
#endif
#ifdef VSEG_HAVE_BOOST_GRAPH
  solvers.push_back({"boost bk (csr)", run_boost, {}, {}, {}, {}});
#endif
  for (int it = -1; it < runs; ++it)  // interleaved so machine load hits all alike
    for (auto& s : solvers) {
      FlowRun r = s.run(b);
      s.last = r;
      if (it < 0) continue;
      s.build.push_back(r.build);
      s.flow.push_back(r.flow_time);
      s.rss.push_back(r.rss);
    }
  std::printf("\n%s: %u nodes, %zu edges, %d runs (median)\n", name.c_str(), b.n, b.nlinks.size(), runs);
  std::printf("  %-16s %9s %9s %9s %11s %22s %10s\n", "solver", "build s", "flow s", "RSS MiB", "flow/ours", "flow value", "src side");
  const double ours = median(solvers[0].flow);
  for (auto& s : solvers) {
    double bt = median(s.build), ft = median(s.flow), mem = median(s.rss);
    std::printf("  %-16s %9.3f %9.3f %9.1f %11.3f %22.12g %10zu\n", s.name.c_str(), bt, ft, mem, ft / ours, s.last.flow,
                s.last.source_side);
    csv.add(name + "/" + s.name, b.n, "build", bt, mem);
    csv.add(name + "/" + s.name, b.n, "flow", ft, mem);
  }
  std::printf("  ours: %.1f MiB by own accounting; ratios ours(packed)/peer: ", solvers[0].last.bytes / 1048576.0);
  for (std::size_t k = 1; k < solvers.size(); ++k)
    std::printf("%s flow %.2fx mem %.2fx; ", solvers[k].name.c_str(), ours / median(solvers[k].flow),
                median(solvers[0].rss) / std::max(1e-9, median(solvers[k].rss)));
  std::printf("\n");
  for (auto& s : solvers)
    if (std::abs(s.last.flow - solvers[0].last.flow) > 1e-9 * std::abs(solvers[0].last.flow))
      std::printf("  WARNING: %s flow differs from ours\n", s.name.c_str());
  std::fflush(stdout);
}

// ---------------------------------------------------------------- tet graph from a mesh

// The max-flow problem of the mesh segmentation built from the mesh itself (issue 14): both
// solvers start from the mesh and its face adjacency (computed once, not timed) and build the
// graph of the interior faces with the same capacities (features and terms as tet_cut):
// ours through classify/tet_graph.hpp's direct construction of the max-flow layout
// (tet_face_graph, MaxFlow::assign_graph, set_edge_capacity), Kolmogorov's by add_edge per
// face, its weights computed inline (computing them first in a parallel pass, as ours are,
// made its build slower: 0.48 -> 0.57 s at 1M tets, the extra array's page faults).
// Timed: build (graph with capacities, ready to solve) and flow.
void bench_tet_graph(const TetMesh& mesh, int runs, Csv& csv) {
  const TetAdjacency adj = tet_adjacency(mesh);
  const std::uint32_t nt = std::uint32_t(mesh.num_tets());
  SplitMix64 rng(kSeed + 1);
  std::vector<double> f(nt), cs(nt), ct(nt);
  double C = 0;
  for (std::size_t v = 0; v < mesh.num_points(); ++v) C = std::max(C, mesh.points[v].x);
  const double c = C / 2.0, sd = 0.35;
  for (std::uint32_t t = 0; t < nt; ++t) {
    Vec3 g{0, 0, 0};
    for (int i = 0; i < 4; ++i) g = g + mesh.points[mesh.tet[4 * t + std::size_t(i)]] * 0.25;
    const double r = norm(g - Vec3{c, c, c});
    const bool obj = r < 0.3 * C || g.z < 0.15 * C;
    f[t] = (obj ? 1.0 : 0.0) + sd * gauss(rng);
    const double d0 = (f[t] - 1) * (f[t] - 1) / (2 * sd * sd), d1 = f[t] * f[t] / (2 * sd * sd), m = std::min(d0, d1);
    cs[t] = d1 - m;
    ct[t] = d0 - m;
  }
  auto weight = [&](std::uint32_t a, std::uint32_t b) {
    const double d = f[a] - f[b];
    return 1.5 * std::exp(-d * d / (2 * 0.5 * 0.5));
  };
  std::vector<double> ob, of, rb, rf;
  double oflow = 0, rflow = 0;
  std::size_t edges = 0;
  for (int it = -1; it < runs; ++it) {
    {
      const double t0 = wall_seconds();
      TetGraph tg = tet_face_graph(mesh, adj, false, false);
      MaxFlow<double> g;
      g.assign_graph(tg.graph.first, std::move(tg.graph.out), tg.graph.head);
      const std::size_t E = tg.graph.head.size() / 2;
#pragma omp parallel for schedule(static)  // as the classifier sets its weights
      for (std::size_t e = 0; e < E; ++e) {
        const double w = weight(tg.graph.edge_u(e), tg.graph.edge_v(e));
        g.set_edge_capacity(std::uint32_t(e), w, w);
      }
      for (std::uint32_t t = 0; t < nt; ++t)
        if (cs[t] != 0 || ct[t] != 0) g.add_tweights(t, cs[t], ct[t]);
      const double t1 = wall_seconds();
      oflow = g.solve();
      const double t2 = wall_seconds();
      edges = E;
      if (it >= 0) ob.push_back(t1 - t0), of.push_back(t2 - t1);
    }
#ifdef VSEG_HAVE_BK_REFERENCE
    {
      using G = maxflow::Graph<double, double, double>;
      const double t0 = wall_seconds();
      auto g = std::make_unique<G>(int(nt), int(adj.interior_faces));
      g->add_node(int(nt));
      for (std::uint32_t t = 0; t < nt; ++t) {
        for (int i = 0; i < 4; ++i) {
          const std::int32_t o = adj.neighbor[4 * std::size_t(t) + std::size_t(i)];
          if (o > std::int32_t(t)) {
            const double w = weight(t, std::uint32_t(o));
            g->add_edge(int(t), o, w, w);
          }
        }
        if (cs[t] != 0 || ct[t] != 0) g->add_tweights(int(t), cs[t], ct[t]);
      }
      const double t1 = wall_seconds();
      rflow = g->maxflow();
      const double t2 = wall_seconds();
      if (it >= 0) rb.push_back(t1 - t0), rf.push_back(t2 - t1);
    }
#endif
  }
  const double b = median(ob), fl = median(of);
  std::printf("\ntet graph from the mesh: %u tets, %zu interior faces, %d runs (median; adjacency shared, not timed)\n",
              nt, edges, runs);
  std::printf("  %-16s %9s %9s %9s %14s\n", "solver", "build s", "flow s", "total s", "build s / M tets");
  std::printf("  %-16s %9.3f %9.3f %9.3f %14.3f\n", "ours", b, fl, b + fl, b / (nt / 1e6));
  csv.add("tet-graph-" + std::to_string(nt) + "/ours", nt, "build", b, 0);
  csv.add("tet-graph-" + std::to_string(nt) + "/ours", nt, "flow", fl, 0);
  if (!rb.empty()) {
    const double b2 = median(rb), f2 = median(rf);
    std::printf("  %-16s %9.3f %9.3f %9.3f %14.3f\n", "kolmogorov 3.0", b2, f2, b2 + f2, b2 / (nt / 1e6));
    std::printf("  goal (issue 14): ours build + flow <= 1.0x Kolmogorov's: %.2fx %s; build <= 0.1 s per M tets: %.3f %s\n",
                (b + fl) / (b2 + f2), (b + fl) <= (b2 + f2) ? "pass" : "MISS", b / (nt / 1e6),
                b / (nt / 1e6) <= 0.1 ? "pass" : "MISS");
    if (std::abs(oflow - rflow) > 1e-9 * std::abs(rflow)) std::printf("  WARNING: flow values differ (%.12g vs %.12g)\n", oflow, rflow);
    csv.add("tet-graph-" + std::to_string(nt) + "/kolmogorov 3.0", nt, "build", b2, 0);
    csv.add("tet-graph-" + std::to_string(nt) + "/kolmogorov 3.0", nt, "flow", f2, 0);
  } else {
    std::printf("  kolmogorov 3.0: not found at configure time (libmaxflow-dev), skipped\n");
  }
  std::fflush(stdout);
}

// ---------------------------------------------------------------- GMM

const char* kSklearnScript = R"PY(
import sys, time, json, numpy as np
from sklearn.mixture import GaussianMixture
X = np.fromfile(sys.argv[1], dtype='<f8').reshape(-1, 2)
init = json.load(open(sys.argv[2]))
runs, iters = int(sys.argv[3]), int(sys.argv[4])
w = np.array(init['weights']); mu = np.array(init['means']).reshape(3, 2); cov = np.array(init['covs']).reshape(3, 2, 2)
prec = np.linalg.inv(cov)
times = []
for r in range(runs + 1):
    gm = GaussianMixture(n_components=3, covariance_type='full', tol=0.0, reg_covar=1e-6, max_iter=iters,
                         n_init=1, init_params='random', weights_init=w, means_init=mu, precisions_init=prec,
                         random_state=0)
    t = time.perf_counter(); gm.fit(X); t = time.perf_counter() - t
    if r > 0: times.append(t / gm.n_iter_)
times.sort()
print(json.dumps({'per_iter': times[len(times)//2], 'n_iter': int(gm.n_iter_), 'score': float(gm.score(X)),
                  'means': gm.means_.ravel().tolist()}))
)PY";

void bench_gmm(std::size_t n, int iters, int runs, int sk_runs, Csv& csv) {
  // 3 overlapping correlated Gaussians in 2-D.
  const double mu[3][2] = {{0, 0}, {3, 1}, {1, 4}};
  const double L[3][3] = {{1.0, 0.0, 0.8}, {0.8, 0.6, 0.9}, {1.2, -0.5, 0.7}};  // l11, l21, l22
  const double wts[3] = {0.5, 0.3, 0.2};
  std::vector<double> x(2 * n);
  SplitMix64 rng(kSeed + 7);
  for (std::size_t i = 0; i < n; ++i) {
    double u = rng.uniform();
    int c = u < wts[0] ? 0 : (u < wts[0] + wts[1] ? 1 : 2);
    double a = gauss(rng), b2 = gauss(rng);
    x[2 * i] = mu[c][0] + L[c][0] * a;
    x[2 * i + 1] = mu[c][1] + L[c][1] * a + L[c][2] * b2;
  }
  SampleView s{x.data(), nullptr, n, 2};
  GmmOptions o;
  o.tol = 0;
  o.max_iter = iters;
  o.seed = kSeed;
  Gmm init = gmm_init_kmeans(s, 3, o);
  // Ours with one thread and with all threads (same result bit for bit, samples.hpp).
  const int nthreads = omp_get_max_threads();
  std::vector<double> per, per1;
  GmmResult res;
  for (int it = -1; it < runs; ++it) {
    for (int th : {1, nthreads}) {
      omp_set_num_threads(th);
      double t0 = wall_seconds();
      res = gmm_fit_from(s, init, o);
      double t = (wall_seconds() - t0) / res.iterations;
      if (it >= 0) (th == 1 ? per1 : per).push_back(t);
      if (nthreads == 1) break;
    }
  }
  omp_set_num_threads(nthreads);
  if (per.empty()) per = per1;
  const double ours = median(per);
  std::printf("\ngmm (ours): %.2f ms/iteration (%d threads), %.2f ms (1 thread); scikit-learn running...\n", ours * 1e3,
              nthreads, median(per1) * 1e3);
  std::fflush(stdout);
  // scikit-learn on the same data and initial model.
  namespace fs = std::filesystem;
  fs::path dir = fs::temp_directory_path() / ("vseg_bench_cluster_" + std::to_string(getpid()));
  fs::create_directories(dir);
  {
    std::ofstream(dir / "x.bin", std::ios::binary).write(reinterpret_cast<const char*>(x.data()), std::streamsize(x.size() * 8));
    std::ofstream j(dir / "init.json");
    auto arr = [&](const std::vector<double>& v) {
      std::ostringstream os;
      os.precision(17);
      os << "[";
      for (std::size_t q = 0; q < v.size(); ++q) os << (q ? "," : "") << v[q];
      return os.str() + "]";
    };
    j << "{\"weights\":" << arr(init.weights) << ",\"means\":" << arr(init.means) << ",\"covs\":" << arr(init.covs) << "}";
    std::ofstream(dir / "sk.py") << kSklearnScript;
  }
  std::string out = shell("OMP_NUM_THREADS=" + std::to_string(omp_get_max_threads()) + " /usr/bin/python3 " +
                          (dir / "sk.py").string() + " " + (dir / "x.bin").string() + " " + (dir / "init.json").string() +
                          " " + std::to_string(sk_runs) + " " + std::to_string(iters) + " 2>&1");
  fs::remove_all(dir);
  double sk_per = NAN, sk_score = NAN;
  auto grab = [&](const char* key) {
    std::size_t p = out.find(key);
    return p == std::string::npos ? NAN : std::atof(out.c_str() + p + std::strlen(key) + 2);
  };
  sk_per = grab("\"per_iter\"");
  sk_score = grab("\"score\"");
  std::printf("\ngmm: %zu samples, d = 2, K = 3 full covariance, %d iterations; ours median of %d, sklearn of %d\n", n,
              iters, runs, sk_runs);
  std::printf("  %-14s %14s %12s %24s\n", "solver", "ms/iteration", "ratio", "final avg log-lik");
  const double ours1 = median(per1);
  std::printf("  %-14s %14.2f %12.3f %24.12f\n", ("ours " + std::to_string(nthreads) + " thr").c_str(), ours * 1e3, 1.0, res.avg_loglik);
  std::printf("  %-14s %14.2f %12.3f %24.12f\n", "ours 1 thr", ours1 * 1e3, ours1 / ours, res.avg_loglik);
  if (std::isnan(sk_per)) {
    std::printf("  scikit-learn: failed: %s\n", out.c_str());
  } else {
    std::printf("  %-14s %14.2f %12.3f %24.12f\n", "scikit-learn", sk_per * 1e3, sk_per / ours, sk_score);
    std::printf("  ours / sklearn per iteration: %.3fx (%d threads), %.3fx (1 thread); |delta log-lik| = %.3g\n", ours / sk_per,
                nthreads, ours1 / sk_per, std::abs(sk_score - res.avg_loglik));
    csv.add("gmm/scikit-learn", n, "iteration", sk_per, 0);
  }
  csv.add("gmm/ours", n, "iteration", ours, 0);
  csv.add("gmm/ours-1thread", n, "iteration", ours1, 0);
}

}  // namespace

int main(int argc, char** argv) {
  // Fixed mmap threshold: every large array is its own mapping, returned to the system on
  // free, so the resident-set growth of one solver is not hidden by a previous one's heap.
  mallopt(M_MMAP_THRESHOLD, 256 * 1024);
  mallopt(M_TRIM_THRESHOLD, 256 * 1024);
  try {
    int runs = 5, N = 100, C = 55, iters = 50, sk_runs = 5;
    std::size_t gn = 1000000;
    bool skip_mf = false, skip_gmm = false, tet_graph = true, only_tet_graph = false;
    std::string tets = "both";
    std::size_t dt_points = 155000;
    std::string csv_path;
    for (int i = 1; i < argc; ++i) {
      std::string a = argv[i];
      auto val = [&]() {
        if (i + 1 >= argc) throw Error("bench_cluster: " + a + " needs a value");
        return std::string(argv[++i]);
      };
      if (a == "--runs") runs = std::stoi(val());
      else if (a == "--grid") N = std::stoi(val());
      else if (a == "--cubes") C = std::stoi(val());
      else if (a == "--gmm-n") gn = std::stoull(val());
      else if (a == "--gmm-iter") iters = std::stoi(val());
      else if (a == "--sklearn-runs") sk_runs = std::stoi(val());
      else if (a == "--skip-maxflow") skip_mf = true;
      else if (a == "--tets") tets = val();
      else if (a == "--dt-points") dt_points = std::stoull(val());
      else if (a == "--skip-gmm") skip_gmm = true;
      else if (a == "--no-tet-graph") tet_graph = false;
      else if (a == "--only-tet-graph") skip_gmm = true, only_tet_graph = true;
      else if (a == "--csv") csv_path = val();
      else throw Error("bench_cluster: unknown option " + a);
    }
    set_quiet(true);
    Csv csv;
    csv.sha = shell("git -C " VSEG_SOURCE_DIR " rev-parse --short HEAD 2>/dev/null");
    {
      std::time_t t = std::time(nullptr);
      char b[32];
      std::strftime(b, sizeof b, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&t));
      csv.date = b;
    }
    csv.cpu = shell("grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //'");
    csv.compiler = "g++ " __VERSION__;
    csv.flags = "-O3 -DNDEBUG -ffp-contract=off";
    csv.threads = omp_get_max_threads();
    std::printf("bench_cluster  sha %s  %s  %s  %s  threads %d  load %s\n", csv.sha.c_str(), csv.date.c_str(),
                csv.cpu.c_str(), csv.compiler.c_str(), csv.threads, shell("cut -d' ' -f1-3 /proc/loadavg").c_str());
    if (only_tet_graph) bench_tet_graph(delaunay_mesh(dt_points, 55.0), runs, csv);
    if (!skip_mf && !only_tet_graph) {
      BinaryCut g = grid_problem(N);
      bench_maxflow("grid" + std::to_string(N) + "^3", g, runs, csv);
      g = BinaryCut{};
      if (tets != "both" && tets != "kuhn" && tets != "delaunay") throw Error("bench_cluster: --tets kuhn|delaunay|both");
      if (tets != "kuhn") {
        BinaryCut t = delaunay_problem(dt_points, 55.0);
        bench_maxflow("delaunay-tets-" + std::to_string(t.n), t, runs, csv);
      }
      if (tet_graph) bench_tet_graph(delaunay_mesh(dt_points, 55.0), runs, csv);
      if (tets != "delaunay") {
        BinaryCut t = kuhn_problem(C);
        bench_maxflow("kuhn-tets-" + std::to_string(t.n), t, runs, csv);
      }
    }
    if (!skip_gmm) bench_gmm(gn, iters, runs, sk_runs, csv);
    std::string header = "sha,date,cpu,compiler,flags,threads,seed,input,n,phase,seconds,rss_mib";
    if (csv_path.empty()) {
      std::printf("\n%s\n", header.c_str());
      for (auto& r : csv.rows) std::printf("%s\n", r.c_str());
    } else {
      std::ofstream f(csv_path);
      f << header << "\n";
      for (auto& r : csv.rows) f << r << "\n";
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_cluster: %s\n", e.what());
    return 2;
  }
  return 0;
}
