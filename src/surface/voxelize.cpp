// Scanline voxeliser of closed triangle meshes (see voxelize.hpp for the method).
//
// Legend: (u, v) = (y, z) continuous index coordinates of the projection plane; a "line" is
// one x-directed sample line, global line ids ly = j*n + sj, lz = k*n + sk; E(A, B, P) is the
// 2-D edge function cross(B - A, P - A), > 0 when P lies to the left of A -> B.
#include "surface/voxelize.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "core/error.hpp"

namespace vseg {

namespace {

struct P2 {
  double u, v;
};

inline bool lex_less(P2 a, P2 b) { return a.u < b.u || (a.u == b.u && a.v < b.v); }

// E(A, B, P) evaluated with the endpoints in canonical order, so E(B, A, P) == -E(A, B, P)
// exactly: the two triangles of a shared edge compute the same product terms.
inline double edge_fn(P2 a, P2 b, P2 p) {
  if (lex_less(b, a)) {
    return -((a.u - b.u) * (p.v - b.v) - (a.v - b.v) * (p.u - b.u));
  }
  return (b.u - a.u) * (p.v - a.v) - (b.v - a.v) * (p.u - a.u);
}

// Top-left tie rule for a counter-clockwise triangle: a point exactly on edge A -> B belongs
// to this triangle iff the edge runs "down" in (v, u) lexicographic order. The reversed edge
// of the neighbour runs "up", so exactly one of the two claims the point.
inline bool edge_owns(P2 a, P2 b) { return b.v < a.v || (b.v == a.v && b.u < a.u); }

inline bool covers(double e, P2 a, P2 b) { return e > 0 || (e == 0 && edge_owns(a, b)); }

struct Crossing {
  std::uint32_t line;  // local line id within the slab: sk * (ny*n) + ly
  float sign;          // +1 entering (normal -x), -1 leaving (normal +x)
  double x;            // crossing position along x (index units)
};

}  // namespace

std::size_t count_open_edges(const TriMesh& mesh) {
  const std::size_t nv = mesh.num_points();
  // Weld points with identical coordinates: canonical id = smallest index with that point.
  std::vector<std::uint32_t> order(nv), canon(nv);
  std::iota(order.begin(), order.end(), 0u);
  const auto& X = mesh.points.x;
  const auto& Y = mesh.points.y;
  const auto& Z = mesh.points.z;
  std::sort(order.begin(), order.end(), [&](std::uint32_t a, std::uint32_t b) {
    if (X[a] != X[b]) return X[a] < X[b];
    if (Y[a] != Y[b]) return Y[a] < Y[b];
    if (Z[a] != Z[b]) return Z[a] < Z[b];
    return a < b;
  });
  for (std::size_t r = 0; r < nv; ++r) {
    std::uint32_t a = order[r];
    if (r > 0) {
      std::uint32_t b = order[r - 1];
      if (X[a] == X[b] && Y[a] == Y[b] && Z[a] == Z[b]) {
        canon[a] = canon[b];
        continue;
      }
    }
    canon[a] = a;
  }
  std::vector<std::uint64_t> edges;
  edges.reserve(mesh.tri.size());
  for (std::size_t f = 0; f < mesh.num_faces(); ++f)
    for (int e = 0; e < 3; ++e) {
      std::uint64_t a = canon[mesh.tri[3 * f + e]], b = canon[mesh.tri[3 * f + (e + 1) % 3]];
      if (a == b) continue;
      if (a > b) std::swap(a, b);
      edges.push_back((a << 32) | b);
    }
  std::sort(edges.begin(), edges.end());
  std::size_t open = 0;
  for (std::size_t r = 0; r < edges.size();) {
    std::size_t s = r;
    while (s < edges.size() && edges[s] == edges[r]) ++s;
    if ((s - r) % 2) ++open;
    r = s;
  }
  return open;
}

Volume<float> voxelize_mesh_fraction(const TriMesh& mesh, const Grid& grid, int supersample, const std::string& what) {
  validate_grid(grid, what + ": voxel grid");
  if (supersample < 1 || supersample > 64) throw Error(what + ": supersample must be in 1..64");
  if (mesh.num_faces() == 0) throw Error(what + ": mesh has no triangles");
  const std::size_t nv = mesh.num_points();
  for (std::uint32_t id : mesh.tri)
    if (id >= nv) throw Error(what + ": triangle refers to point " + std::to_string(id) + " of " + std::to_string(nv));
  for (std::size_t v = 0; v < nv; ++v)
    if (!std::isfinite(mesh.points.x[v]) || !std::isfinite(mesh.points.y[v]) || !std::isfinite(mesh.points.z[v]))
      throw Error(what + ": point " + std::to_string(v) + " is not finite");
  if (std::size_t open = count_open_edges(mesh))
    throw Error(what + ": mesh is not closed (" + std::to_string(open) + " edges used by an odd number of triangles)");

  const int n = supersample;
  const std::int64_t nx = grid.nx(), ny = grid.ny(), nz = grid.nz();
  if (ny * n > (std::int64_t(1) << 24)) throw Error(what + ": grid too large for voxelisation");

  // Points in continuous index coordinates.
  std::vector<double> px(nv), py(nv), pz(nv);
  const Mat3 inv = inverse(grid.index_to_world_matrix());
#pragma omp parallel for schedule(static)
  for (std::int64_t v = 0; v < std::int64_t(nv); ++v) {
    Vec3 q = inv * (mesh.points[std::size_t(v)] - grid.origin);
    px[v] = q.x;
    py[v] = q.y;
    pz[v] = q.z;
  }

  // Bin triangles by the z slabs (voxel layers k) whose sample lines their z range can meet.
  const std::size_t nf = mesh.num_faces();
  std::vector<std::uint32_t> slab_start(std::size_t(nz) + 1, 0);
  std::vector<std::int64_t> f_k0(nf), f_k1(nf);
  for (std::size_t f = 0; f < nf; ++f) {
    const std::uint32_t* t = &mesh.tri[3 * f];
    double zmin = std::min(pz[t[0]], std::min(pz[t[1]], pz[t[2]]));
    double zmax = std::max(pz[t[0]], std::max(pz[t[1]], pz[t[2]]));
    std::int64_t k0 = std::max<std::int64_t>(0, std::int64_t(std::floor(zmin + 0.5)));
    std::int64_t k1 = std::min<std::int64_t>(nz - 1, std::int64_t(std::floor(zmax + 0.5)));
    f_k0[f] = k0;
    f_k1[f] = k1;
    for (std::int64_t k = k0; k <= k1; ++k) ++slab_start[std::size_t(k) + 1];
  }
  for (std::int64_t k = 0; k < nz; ++k) slab_start[std::size_t(k) + 1] += slab_start[std::size_t(k)];
  std::vector<std::uint32_t> slab_tris(slab_start[std::size_t(nz)]);
  {
    std::vector<std::uint32_t> fill(slab_start.begin(), slab_start.end() - 1);
    for (std::size_t f = 0; f < nf; ++f)
      for (std::int64_t k = f_k0[f]; k <= f_k1[f]; ++k) slab_tris[fill[std::size_t(k)]++] = std::uint32_t(f);
  }

  Volume<float> out(grid, 0.0f);
  const double weight = 1.0 / (double(n) * n);
  const std::int64_t lines_y = ny * n;

#pragma omp parallel
  {
    std::vector<Crossing> cross;
#pragma omp for schedule(dynamic, 1)
    for (std::int64_t k = 0; k < nz; ++k) {
      cross.clear();
      for (std::uint32_t r = slab_start[std::size_t(k)]; r < slab_start[std::size_t(k) + 1]; ++r) {
        const std::uint32_t* t = &mesh.tri[3 * std::size_t(slab_tris[r])];
        P2 a{py[t[0]], pz[t[0]]}, b{py[t[1]], pz[t[1]]}, c{py[t[2]], pz[t[2]]};
        double xa = px[t[0]], xb = px[t[1]], xc = px[t[2]];
        // Signed projected area = x component of the (index-space) normal, times 2.
        double area = (b.u - a.u) * (c.v - a.v) - (b.v - a.v) * (c.u - a.u);
        if (area == 0) continue;  // edge-on to the lines: its neighbours carry the crossing
        float sign = area > 0 ? -1.0f : 1.0f;
        if (area < 0) {  // make it counter-clockwise in (u, v)
          std::swap(b, c);
          std::swap(xb, xc);
        }
        const double umin = std::min(a.u, std::min(b.u, c.u)), umax = std::max(a.u, std::max(b.u, c.u));
        const double vmin = std::min(a.v, std::min(b.v, c.v)), vmax = std::max(a.v, std::max(b.v, c.v));
        // Lines with (l + 1/2)/n - 1/2 in [min, max]  <=>  l in [ceil(n(min + 1/2) - 1/2), ...].
        std::int64_t ly0 = std::max<std::int64_t>(0, std::int64_t(std::ceil(n * (umin + 0.5) - 0.5)));
        std::int64_t ly1 = std::min<std::int64_t>(lines_y - 1, std::int64_t(std::floor(n * (umax + 0.5) - 0.5)));
        std::int64_t sk0 = std::max<std::int64_t>(0, std::int64_t(std::ceil(n * (vmin + 0.5) - 0.5)) - k * n);
        std::int64_t sk1 = std::min<std::int64_t>(n - 1, std::int64_t(std::floor(n * (vmax + 0.5) - 0.5)) - k * n);
        for (std::int64_t sk = sk0; sk <= sk1; ++sk) {
          const double pv = double(k * n + sk) + 0.5;
          for (std::int64_t ly = ly0; ly <= ly1; ++ly) {
            P2 p{(double(ly) + 0.5) / n - 0.5, pv / n - 0.5};
            double e0 = edge_fn(b, c, p), e1 = edge_fn(c, a, p), e2 = edge_fn(a, b, p);
            if (!covers(e0, b, c) || !covers(e1, c, a) || !covers(e2, a, b)) continue;
            double s = e0 + e1 + e2;
            double x = s > 0 ? (e0 * xa + e1 * xb + e2 * xc) / s : (xa + xb + xc) / 3;
            cross.push_back({std::uint32_t(sk * lines_y + ly), sign, x});
          }
        }
      }
      std::sort(cross.begin(), cross.end(), [](const Crossing& p, const Crossing& q) {
        return p.line < q.line || (p.line == q.line && p.x < q.x);
      });
      // Walk each line: inside where the running winding number is non-zero.
      for (std::size_t r = 0; r < cross.size();) {
        std::size_t e = r;
        const std::uint32_t line = cross[r].line;
        while (e < cross.size() && cross[e].line == line) ++e;
        const std::int64_t j = std::int64_t(line % std::uint32_t(lines_y)) / n;
        float* row = &out.data[grid.index(0, j, k)];
        const Crossing* cl = cross.data() + r;
        const std::size_t m = e - r;
        double wind = 0;
        for (std::size_t q = 1; q < m; ++q) {
          wind += cl[q - 1].sign;
          if (wind == 0) continue;
          double x0 = std::max(cl[q - 1].x, -0.5), x1 = std::min(cl[q].x, double(nx) - 0.5);
          if (!(x1 > x0)) continue;
          std::int64_t i0 = std::int64_t(std::floor(x0 + 0.5)), i1 = std::min(nx - 1, std::int64_t(std::floor(x1 + 0.5)));
          for (std::int64_t i = i0; i <= i1; ++i) {
            double lo = std::max(x0, double(i) - 0.5), hi = std::min(x1, double(i) + 0.5);
            if (hi > lo) row[i] += float(weight * (hi - lo));
          }
        }
        r = e;
      }
    }
  }
  for (float& v : out.data) v = std::min(v, 1.0f);
  return out;
}

}  // namespace vseg
