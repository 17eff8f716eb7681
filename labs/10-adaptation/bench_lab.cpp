// Lab 10, performance part: three adaptation rounds in a 64^3 mm box with a graded control
// space, your kernels beside the engine's (one thread each), and the slice z = 32 mm after
// every round written as lab10_round<R>.svg in the current directory (labs/run:
// build-labs/labs/), each tet's cut coloured by the mean control length of the tet's six edges
// (blue short, white 1, red long).
// --quick: two rounds.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "common/lab.hpp"
#include "lab.hpp"
#include "mesh/edge_split.hpp"
#include "mesh/variational.hpp"

int main(int argc, char** argv) {
  const bool quick = argc > 1 && std::strcmp(argv[1], "--quick") == 0;
  vseg::Volume<float> hv(65, 65, 65, 0.0f);
  for (int k = 0; k < 65; ++k)
    for (int j = 0; j < 65; ++j)
      for (int i = 0; i < 65; ++i)
        hv(i, j, k) = float(1.5 + 0.25 * std::fabs(std::sqrt((i - 32.0) * (i - 32.0) + (j - 32.0) * (j - 32.0)) - 18));
  const vseg::SizingSampler h(hv);
  vseg::Points p;
  for (int c = 0; c < 8; ++c) p.push_back({64.0 * (c & 1), 64.0 * ((c >> 1) & 1), 64.0 * ((c >> 2) & 1)});
  lab::Rng rng{3};
  auto uni = [&] { return rng.uniform(); };
  for (int i = 0; i < 200; ++i) p.push_back({1 + 62 * uni(), 1 + 62 * uni(), 1 + 62 * uni()});
  vseg::Triangulation tri(p);
  const int rounds = quick ? 2 : 3;
  std::printf("%-6s %9s %9s %14s %14s %14s %14s\n", "round", "vertices", "edges", "split yours", "split engine",
              "odt yours", "odt engine");
  for (int r = 0; r <= rounds; ++r) {
    // the picture of the current mesh
    std::vector<vseg::TetId> cut;
    const auto polys = lab10::slice_polygons(tri, 32.0, &cut);
    std::vector<double> value;  // the mean control length of the tet's six edges
    for (const vseg::TetId t : cut) {
      double s = 0;
      for (int a = 0; a < 4; ++a)
        for (int b = a + 1; b < 4; ++b) {
          const double* u = tri.point(tri.tet_v[4 * std::size_t(t) + std::size_t(a)]);
          const double* q = tri.point(tri.tet_v[4 * std::size_t(t) + std::size_t(b)]);
          s += lab10::control_length(h, {u[0], u[1], u[2]}, {q[0], q[1], q[2]});
        }
      value.push_back(s / 6);
    }
    const std::string path = "lab10_round" + std::to_string(r) + ".svg";
    lab10::write_slice_svg(path, polys, value, 0.1);
    if (r == rounds) {
      std::printf("%-6d %9zu   (slices: lab10_round0.svg .. %s)\n", r, tri.num_inserted(), path.c_str());
      break;
    }
    const auto edges = tri.edges();
    lab::Stopwatch w1;
    std::size_t n1 = 0;
    for (const auto& [a, b] : edges) n1 += lab10::split_edge(h, {tri.point(a)[0], tri.point(a)[1], tri.point(a)[2]},
                                                             {tri.point(b)[0], tri.point(b)[1], tri.point(b)[2]}).size();
    const double t1 = w1.seconds();
    lab::Stopwatch w2;
    const auto sp = vseg::split_mesh_edges(tri.xyz.data(), edges, h, nullptr, {}, 1);
    const double t2 = w2.seconds();
    lab::Stopwatch w3;
    lab10::odt_targets(tri, h);
    const double t3 = w3.seconds();
    lab::Stopwatch w4;
    vseg::odt_targets(tri, h, 1);
    const double t4 = w4.seconds();
    if (n1 != sp.points.size()) std::printf("(your split gave %zu points, the engine's %zu)\n", n1, sp.points.size());
    std::printf("%-6d %9zu %9zu %11.1f ms %11.1f ms %11.1f ms %11.1f ms\n", r, tri.num_inserted(), edges.size(), 1e3 * t1,
                1e3 * t2, 1e3 * t3, 1e3 * t4);
    lab10::adaptation_round(tri, h);
  }
  return 0;
}
