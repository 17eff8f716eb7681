#include "surface/smoothing.hpp"

#include <algorithm>

#include "surface/mesh_topology.hpp"

namespace vseg {
namespace {

struct Smoother {
  TriMesh& m;
  VertexAdjacency A;
  std::vector<char> fixed;
  Points tmp;

  Smoother(TriMesh& mesh, bool keep_boundary) : m(mesh), A(vertex_adjacency(mesh)) {
    fixed = keep_boundary ? boundary_vertices(mesh) : std::vector<char>(mesh.num_points(), 0);
    tmp.resize(mesh.num_points());
  }

  // out_i = mean of the neighbours of i in `in`; isolated vertices keep their position.
  void neighbour_mean(const Points& in, Points& out) const {
    const std::int64_t n = std::int64_t(in.size());
#pragma omp parallel for schedule(static)
    for (std::int64_t v = 0; v < n; ++v) {
      std::uint32_t b = A.offset[std::size_t(v)], e = A.offset[std::size_t(v) + 1];
      if (b == e) {
        out.x[v] = in.x[v], out.y[v] = in.y[v], out.z[v] = in.z[v];
        continue;
      }
      double sx = 0, sy = 0, sz = 0;
      for (std::uint32_t q = b; q < e; ++q) {
        std::uint32_t u = A.adj[q];
        sx += in.x[u], sy += in.y[u], sz += in.z[u];
      }
      double w = 1.0 / double(e - b);
      out.x[v] = sx * w, out.y[v] = sy * w, out.z[v] = sz * w;
    }
  }

  // p += factor * (mean - p) for every free vertex.
  void umbrella_pass(double factor) {
    neighbour_mean(m.points, tmp);
    const std::int64_t n = std::int64_t(m.num_points());
#pragma omp parallel for schedule(static)
    for (std::int64_t v = 0; v < n; ++v) {
      if (fixed[v]) continue;
      m.points.x[v] += factor * (tmp.x[v] - m.points.x[v]);
      m.points.y[v] += factor * (tmp.y[v] - m.points.y[v]);
      m.points.z[v] += factor * (tmp.z[v] - m.points.z[v]);
    }
  }
};

}  // namespace

void laplacian_smooth(TriMesh& mesh, double factor, int iterations, bool keep_boundary) {
  Smoother s(mesh, keep_boundary);
  for (int it = 0; it < iterations; ++it) s.umbrella_pass(factor);
}

void taubin_smooth(TriMesh& mesh, const TaubinParams& p) {
  Smoother s(mesh, p.keep_boundary);
  for (int it = 0; it < p.steps; ++it) {
    s.umbrella_pass(p.lambda);
    s.umbrella_pass(p.mu);
  }
}

void hc_smooth(TriMesh& mesh, const HcParams& p) {
  Smoother s(mesh, p.keep_boundary);
  const Points original = mesh.points;
  const std::int64_t n = std::int64_t(mesh.num_points());
  Points lap, b, bmean;
  lap.resize(mesh.num_points());
  b.resize(mesh.num_points());
  bmean.resize(mesh.num_points());
  for (int it = 0; it < p.iterations; ++it) {
    s.neighbour_mean(mesh.points, lap);
#pragma omp parallel for schedule(static)
    for (std::int64_t v = 0; v < n; ++v) {
      const Points& q = mesh.points;
      b.x[v] = lap.x[v] - (p.alpha * original.x[v] + (1 - p.alpha) * q.x[v]);
      b.y[v] = lap.y[v] - (p.alpha * original.y[v] + (1 - p.alpha) * q.y[v]);
      b.z[v] = lap.z[v] - (p.alpha * original.z[v] + (1 - p.alpha) * q.z[v]);
    }
    s.neighbour_mean(b, bmean);
#pragma omp parallel for schedule(static)
    for (std::int64_t v = 0; v < n; ++v) {
      if (s.fixed[v]) continue;
      mesh.points.x[v] = lap.x[v] - (p.beta * b.x[v] + (1 - p.beta) * bmean.x[v]);
      mesh.points.y[v] = lap.y[v] - (p.beta * b.y[v] + (1 - p.beta) * bmean.y[v]);
      mesh.points.z[v] = lap.z[v] - (p.beta * b.z[v] + (1 - p.beta) * bmean.z[v]);
    }
  }
}

}  // namespace vseg
