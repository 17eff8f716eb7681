// Marching cubes with a case table generated at start-up from first principles (no
// hand-typed table): for each of the 256 corner patterns and each choice for its ambiguous
// faces, the surface/cube-boundary intersection is traced as loops of face segments.
//
// Cube corners c = dx + 2 dy + 4 dz. Edges 0-3 run along x at (dy, dz) = (0,0) (1,0) (0,1)
// (1,1); edges 4-7 along y at (dx, dz) in the same order; edges 8-11 along z at (dx, dy).
// On each face, seen from outside the cube, the corners are taken counter-clockwise. Walking
// that way, an edge is "in->out" or "out->in". The segment of a face starts at an in->out
// crossing and ends at an out->in crossing, so the inside region is on its left: with two
// crossings there is one segment; with four (ambiguous) the in->out crossing at edge i pairs
// with the out->in crossing at i+1 (inside corners joined) or i-1 (inside corners separated).
// Every crossing edge is in->out on one of its two faces and out->in on the other, so the
// segments form closed loops.
#include "surface/marching_cubes.hpp"

#include "core/report.hpp"

#include <omp.h>
#ifdef __SSE2__
#include <emmintrin.h>
#endif

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>

namespace vseg {
namespace {

constexpr int kCentroid = 12;  // triangle codes >= 12 name a centroid vertex
constexpr std::uint32_t kExtraFlag = 0x80000000u;  // layer-local id of a centroid vertex
constexpr int kEdgeCorners[12][2] = {{0, 1}, {2, 3}, {4, 5}, {6, 7}, {0, 2}, {1, 3},
                                     {4, 6}, {5, 7}, {0, 4}, {1, 5}, {2, 6}, {3, 7}};

struct CaseTable {
  std::array<std::array<std::uint8_t, 4>, 6> face_corners{};  // ccw seen from outside
  std::array<std::array<std::uint8_t, 4>, 6> face_edges{};    // edge between corner q and q+1
  std::array<std::uint8_t, 256> ambiguous{};                  // bit f: face f is ambiguous
  // triangles for (case, face-decision mask): edges, 3 per triangle
  std::array<std::uint32_t, 256 * 64 + 1> offset{};
  std::vector<std::uint8_t> tri_edges;
  // loops fanned around a centroid vertex: [n, e_0 .. e_{n-1}] per loop, per entry
  std::array<std::uint32_t, 256 * 64 + 1> centroid_offset{};
  std::vector<std::uint8_t> centroid_loop_edges;
  int centroid_loops_in_entry = 0;
  bool share_face[12][12] = {};

  CaseTable() {
    build_faces();
    for (int c = 0; c < 256; ++c) ambiguous[c] = ambiguous_faces(c);
    for (int c = 0; c < 256; ++c)
      for (int mask = 0; mask < 64; ++mask) {
        offset[c * 64 + mask] = std::uint32_t(tri_edges.size());
        centroid_offset[c * 64 + mask] = std::uint32_t(centroid_loop_edges.size());
        centroid_loops_in_entry = 0;
        if ((mask & ~ambiguous[c]) != 0) continue;  // only masks over ambiguous faces are used
        trace(c, mask);
      }
    offset[256 * 64] = std::uint32_t(tri_edges.size());
    centroid_offset[256 * 64] = std::uint32_t(centroid_loop_edges.size());
  }

  static int corner_coord(int corner, int axis) { return (corner >> axis) & 1; }

  void build_faces() {
    for (int axis = 0; axis < 3; ++axis)
      for (int side = 0; side < 2; ++side) {
        int f = 2 * axis + side;
        int u = (axis + 1) % 3, v = (axis + 2) % 3;  // e_u x e_v = e_axis
        // counter-clockwise around +e_axis in the (u, v) plane: (0,0) (1,0) (1,1) (0,1)
        const int uv[4][2] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
        std::array<std::uint8_t, 4> corners{};
        for (int q = 0; q < 4; ++q)
          corners[q] = std::uint8_t((side << axis) | (uv[q][0] << u) | (uv[q][1] << v));
        if (side == 0) std::swap(corners[1], corners[3]);  // outward normal is -e_axis
        face_corners[f] = corners;
        for (int q = 0; q < 4; ++q) {
          int a = corners[q], b = corners[(q + 1) % 4];
          for (int e = 0; e < 12; ++e)
            if ((kEdgeCorners[e][0] == a && kEdgeCorners[e][1] == b) ||
                (kEdgeCorners[e][0] == b && kEdgeCorners[e][1] == a))
              face_edges[f][q] = std::uint8_t(e);
        }
        for (int q = 0; q < 4; ++q)
          for (int r = 0; r < 4; ++r) share_face[face_edges[f][q]][face_edges[f][r]] = true;
      }
  }

  std::uint8_t ambiguous_faces(int c) const {
    std::uint8_t m = 0;
    for (int f = 0; f < 6; ++f) {
      int in[4];
      for (int q = 0; q < 4; ++q) in[q] = (c >> face_corners[f][q]) & 1;
      if (in[0] == in[2] && in[1] == in[3] && in[0] != in[1]) m |= std::uint8_t(1 << f);
    }
    return m;
  }

  void trace(int c, int mask) {
    int next[12];
    std::fill(next, next + 12, -1);
    for (int f = 0; f < 6; ++f) {
      int in[4];
      for (int q = 0; q < 4; ++q) in[q] = (c >> face_corners[f][q]) & 1;
      bool join = (mask >> f) & 1;
      int crossings = 0;
      for (int q = 0; q < 4; ++q) crossings += in[q] != in[(q + 1) % 4];
      for (int q = 0; q < 4; ++q) {
        if (!(in[q] && !in[(q + 1) % 4])) continue;  // not an in->out crossing
        int partner = -1;
        if (crossings == 2) {
          for (int r = 1; r < 4; ++r) {
            int p = (q + r) % 4;
            if (!in[p] && in[(p + 1) % 4]) partner = p;
          }
        } else {
          partner = join ? (q + 1) % 4 : (q + 3) % 4;
        }
        next[face_edges[f][q]] = face_edges[f][partner];
      }
    }
    bool seen[12] = {};
    for (int e = 0; e < 12; ++e) {
      if (next[e] < 0 || seen[e]) continue;
      int loop[12], n = 0;
      for (int x = e; !seen[x]; x = next[x]) {
        seen[x] = true;
        loop[n++] = x;
      }
      // The loop runs with the inside on its left seen from outside the cube, i.e. it turns
      // clockwise around the outward surface normal; triangles are emitted reversed so they
      // are counter-clockwise seen from outside the object.
      int apex = fan_apex(loop, n);
      if (apex >= 0) {
        for (int t = 1; t + 1 < n; ++t) {
          tri_edges.push_back(std::uint8_t(loop[apex]));
          tri_edges.push_back(std::uint8_t(loop[(apex + t + 1) % n]));
          tri_edges.push_back(std::uint8_t(loop[(apex + t) % n]));
        }
      } else {
        // No diagonal-safe apex: fan around a new vertex at the loop's centroid (code
        // kCentroid + index of the loop among this entry's centroid loops).
        int which = centroid_loops_in_entry++;
        centroid_loop_edges.push_back(std::uint8_t(n));
        for (int t = 0; t < n; ++t) centroid_loop_edges.push_back(std::uint8_t(loop[t]));
        for (int t = 0; t < n; ++t) {
          tri_edges.push_back(std::uint8_t(kCentroid + which));
          tri_edges.push_back(std::uint8_t(loop[(t + 1) % n]));
          tri_edges.push_back(std::uint8_t(loop[t]));
        }
      }
    }
  }

  // Two cube edges "share a face" when some face of the cube contains both. A fan diagonal
  // between such edges would lie in that face, where the neighbouring cube may use the same
  // diagonal: the edge would get four triangles. A fan apex is usable when none of its
  // diagonals joins two such edges; -1 when no vertex of the loop qualifies.
  int fan_apex(const int* loop, int n) const {
    if (n == 3) return 0;
    for (int a = 0; a < n; ++a) {
      bool ok = true;
      for (int t = 2; t + 1 < n && ok; ++t) ok = !share_face[loop[a]][loop[(a + t) % n]];
      if (ok) return a;
    }
    return -1;
  }
};

const CaseTable& case_table() {
  static const CaseTable table;
  return table;
}

inline bool inside(float v, float iso) { return v > iso; }

// Position of a crossing along its edge, kept kTEdge away from the grid points. A value
// exactly at iso (common in partial-volume images) would otherwise put the vertices of
// several edges on the same grid point: distinct vertices at one position, which every
// format without connectivity (STL) merges into a non-manifold vertex. 1e-3 voxel is far
// below the method's accuracy and far above float32 resolution of world coordinates.
constexpr double kTEdge = 1e-3;
inline double clamp_edge_parameter(double t) {
  if (!(t >= kTEdge)) return kTEdge;  // also NaN
  return t > 1 - kTEdge ? 1 - kTEdge : t;
}

// Inside bits, one bit per grid point, rows of W = ceil(nx / 64) words (padding bits 0).
// Every pass works on whole words: crossing x-edges of a row are B ^ (B >> 1), y- and
// z-edges B ^ B', and a cube row can only hold active cubes where the four rows it spans are
// neither all inside nor all outside — so empty and filled stretches cost a few word
// operations per 64 voxels, and only crossings and active cubes are visited one by one.
struct Bits {
  std::int64_t nx = 0, W = 0;
  std::vector<std::uint64_t> w;
  const std::uint64_t* row(std::int64_t r) const { return &w[std::size_t(r * W)]; }
  // bits i of (row >> 1): bit i+1 of the row
  static std::uint64_t shr1(const std::uint64_t* b, std::int64_t q, std::int64_t W) {
    return (b[q] >> 1) | (q + 1 < W ? b[q + 1] << 63 : 0);
  }
  // mask of the valid bits [0, n) in word q
  static std::uint64_t valid(std::int64_t q, std::int64_t n) {
    std::int64_t lo = q * 64;
    if (n >= lo + 64) return ~std::uint64_t(0);
    if (n <= lo) return 0;
    return (std::uint64_t(1) << (n - lo)) - 1;
  }
};

inline int bit_at(const std::uint64_t* b, std::int64_t i) { return int((b[i >> 6] >> (i & 63)) & 1); }

// Vertex ids of the crossing edges owned by plane s: x- and y-edges lying in the plane and
// z-edges from plane s to s + 1.
struct PlaneIds {
  std::vector<std::uint32_t> ex, ey, ez;  // nx * ny each
};

}  // namespace

TriMesh marching_cubes(const Volume<float>& vol, float iso, MarchingCubesStats* stats) {
  const CaseTable& T = case_table();
  TriMesh mesh;
  const std::int64_t nx = vol.nx(), ny = vol.ny(), nz = vol.nz();
  if (nx < 2 || ny < 2 || nz < 2) return mesh;
  const float* v = vol.data.data();
  const std::size_t plane = std::size_t(nx * ny);
  auto at = [&](std::int64_t i, std::int64_t j, std::int64_t k) { return v[i + nx * (j + ny * k)]; };

  // Pass 0: inside bits. The only pass that reads every voxel.
  Bits B;
  B.nx = nx;
  B.W = (nx + 63) / 64;
  const std::int64_t W = B.W;
  B.w.assign(std::size_t(ny * nz * W), 0);
#pragma omp parallel for schedule(static)
  for (std::int64_t r = 0; r < ny * nz; ++r) {
    const float* row = v + r * nx;
    std::uint64_t* b = &B.w[std::size_t(r * W)];
    for (std::int64_t q = 0; q < W; ++q) {
      std::uint64_t word = 0;
      const std::int64_t n = std::min<std::int64_t>(64, nx - 64 * q);
      std::int64_t t = 0;
#ifdef __SSE2__
      // four comparisons and one movemask per step (v > iso is false for NaN, as inside())
      const __m128 isov = _mm_set1_ps(iso);
      for (; t + 4 <= n; t += 4)
        word |= std::uint64_t(_mm_movemask_ps(_mm_cmpgt_ps(_mm_loadu_ps(row + 64 * q + t), isov))) << t;
#endif
      for (; t < n; ++t) word |= std::uint64_t(inside(row[64 * q + t], iso)) << t;
      b[q] = word;
    }
  }
  auto row_bits = [&](std::int64_t j, std::int64_t s) { return B.row(j + ny * s); };

  // Crossing masks of the edges owned by row (j, s), word q: x-, y- and z-edges.
  auto edge_masks = [&](std::int64_t j, std::int64_t s, std::int64_t q, std::uint64_t& mx, std::uint64_t& my,
                        std::uint64_t& mz) {
    const std::uint64_t* b = row_bits(j, s);
    mx = (b[q] ^ Bits::shr1(b, q, W)) & Bits::valid(q, nx - 1);
    my = j + 1 < ny ? b[q] ^ row_bits(j + 1, s)[q] : 0;
    mz = s + 1 < nz ? b[q] ^ row_bits(j, s + 1)[q] : 0;
  };

  // Pass 1: count the crossing edges owned by each row (j, s); numbering inside a row goes by
  // i, and per grid point the x-, y-, z-edge in that order.
  std::vector<std::uint32_t> row_base(std::size_t(nz * ny) + 1, 0);
#pragma omp parallel for schedule(static)
  for (std::int64_t s = 0; s < nz; ++s)
    for (std::int64_t j = 0; j < ny; ++j) {
      std::uint32_t count = 0;
      for (std::int64_t q = 0; q < W; ++q) {
        std::uint64_t mx, my, mz;
        edge_masks(j, s, q, mx, my, mz);
        count += std::uint32_t(__builtin_popcountll(mx) + __builtin_popcountll(my) + __builtin_popcountll(mz));
      }
      row_base[std::size_t(s * ny + j) + 1] = count;
    }
  for (std::size_t r = 1; r < row_base.size(); ++r) row_base[r] += row_base[r - 1];
  const std::size_t num_vertices = row_base.back();
  mesh.points.resize(num_vertices);
  const Mat3 A = vol.index_to_world_matrix();
  const Vec3 origin = vol.origin;

  // Crossing of the iso-surface with the grid edge from point 0 to point 1, index coordinates.
  auto crossing = [&](std::int64_t i0, std::int64_t j0, std::int64_t k0, std::int64_t i1, std::int64_t j1,
                      std::int64_t k1) {
    const float a = at(i0, j0, k0), b = at(i1, j1, k1);
    const double t = clamp_edge_parameter(double(iso - a) / double(b - a));
    return Vec3{i0 + t * double(i1 - i0), j0 + t * double(j1 - j0), k0 + t * double(k1 - k0)};
  };

  // Numbers (and, when `write` is set, places) the vertices owned by plane s.
  auto scan_plane = [&](std::int64_t s, PlaneIds& ids, bool write) {
    for (std::int64_t j = 0; j < ny; ++j) {
      std::uint32_t id = row_base[std::size_t(s * ny + j)];
      for (std::int64_t q = 0; q < W; ++q) {
        std::uint64_t mx, my, mz;
        edge_masks(j, s, q, mx, my, mz);
        for (std::uint64_t u = mx | my | mz; u; u &= u - 1) {
          const int t = __builtin_ctzll(u);
          const std::int64_t i = 64 * q + t;
          const std::size_t p = std::size_t(i + nx * j);
          auto place = [&](std::int64_t i2, std::int64_t j2, std::int64_t s2) {
            if (write) mesh.points.set(id, A * crossing(i, j, s, i2, j2, s2) + origin);
            return id++;
          };
          if ((mx >> t) & 1) ids.ex[p] = place(i + 1, j, s);
          if ((my >> t) & 1) ids.ey[p] = place(i, j + 1, s);
          if ((mz >> t) & 1) ids.ez[p] = place(i, j, s + 1);
        }
      }
    }
  };

  std::vector<std::vector<std::uint32_t>> layer_tris(std::size_t(nz - 1));
  std::vector<std::vector<Vec3>> layer_extra(std::size_t(nz - 1));  // centroid vertices
  // Crossing point on edge e of cube (i, j, k), in index coordinates.
  auto edge_point = [&](std::int64_t i, std::int64_t j, std::int64_t k, int e) {
    int c0 = kEdgeCorners[e][0], c1 = kEdgeCorners[e][1];
    return crossing(i + (c0 & 1), j + ((c0 >> 1) & 1), k + ((c0 >> 2) & 1), i + (c1 & 1), j + ((c1 >> 1) & 1),
                    k + ((c1 >> 2) & 1));
  };
  std::size_t active_total = 0, ambiguous_total = 0;

  Progress progress("marching cubes", std::uint64_t(nz - 1));
#pragma omp parallel reduction(+ : active_total, ambiguous_total)
  {
    PlaneIds lo, hi;
    for (PlaneIds* p : {&lo, &hi}) {
      p->ex.assign(plane, 0);
      p->ey.assign(plane, 0);
      p->ez.assign(plane, 0);
    }
    std::int64_t have_hi = -1;  // plane held in `hi` from the previous layer of this thread
#pragma omp for schedule(static)
    for (std::int64_t k = 0; k < nz - 1; ++k) {
      // Plane 0 is placed by layer 0, plane s >= 1 by layer s - 1, so each vertex is written
      // by exactly one thread.
      if (have_hi == k) std::swap(lo, hi);
      else scan_plane(k, lo, k == 0);
      scan_plane(k + 1, hi, true);
      have_hi = k + 1;
      progress.advance();
      std::vector<std::uint32_t>& out = layer_tris[std::size_t(k)];
      for (std::int64_t j = 0; j + 1 < ny; ++j) {
        const std::uint64_t* r00 = row_bits(j, k);
        const std::uint64_t* r10 = row_bits(j + 1, k);
        const std::uint64_t* r01 = row_bits(j, k + 1);
        const std::uint64_t* r11 = row_bits(j + 1, k + 1);
        for (std::int64_t q = 0; q < W; ++q) {
          // cube i is inactive when both of its x-columns are all inside or all outside
          const std::uint64_t all = r00[q] & r10[q] & r01[q] & r11[q];
          const std::uint64_t any = r00[q] | r10[q] | r01[q] | r11[q];
          const std::uint64_t all1 = Bits::shr1(r00, q, W) & Bits::shr1(r10, q, W) & Bits::shr1(r01, q, W) &
                                     Bits::shr1(r11, q, W);
          const std::uint64_t any1 = Bits::shr1(r00, q, W) | Bits::shr1(r10, q, W) | Bits::shr1(r01, q, W) |
                                     Bits::shr1(r11, q, W);
          std::uint64_t active = ~((all & all1) | (~any & ~any1)) & Bits::valid(q, nx - 1);
          for (; active; active &= active - 1) {
            const std::int64_t i = 64 * q + __builtin_ctzll(active);
            const std::size_t p = std::size_t(i + nx * j);
            const int c = bit_at(r00, i) | bit_at(r00, i + 1) << 1 | bit_at(r10, i) << 2 | bit_at(r10, i + 1) << 3 |
                          bit_at(r01, i) << 4 | bit_at(r01, i + 1) << 5 | bit_at(r11, i) << 6 | bit_at(r11, i + 1) << 7;
            ++active_total;
            int mask = 0;
            if (std::uint8_t amb = T.ambiguous[c]) {
              float val[8];
              for (int qq = 0; qq < 8; ++qq) val[qq] = at(i + (qq & 1), j + ((qq >> 1) & 1), k + ((qq >> 2) & 1)) - iso;
              for (int f = 0; f < 6; ++f) {
                if (!((amb >> f) & 1)) continue;
                ++ambiguous_total;
                const auto& fc = T.face_corners[f];
                double d02 = double(val[fc[0]]) * double(val[fc[2]]);
                double d13 = double(val[fc[1]]) * double(val[fc[3]]);
                bool corner0_in = (c >> fc[0]) & 1;
                double in_prod = corner0_in ? d02 : d13, out_prod = corner0_in ? d13 : d02;
                if (in_prod > out_prod) mask |= 1 << f;
              }
            }
            auto vertex = [&](int e) -> std::uint32_t {
              if (e < 4) return ((e >> 1) ? hi : lo).ex[p + std::size_t(nx * (e & 1))];
              if (e < 8) return ((e >> 1 & 1) ? hi : lo).ey[p + std::size_t(e & 1)];
              int dx = e & 1, dy = (e >> 1) & 1;
              return lo.ez[p + std::size_t(dx + nx * dy)];
            };
            const int entry = c * 64 + mask;
            const std::uint32_t extra_base = std::uint32_t(layer_extra[std::size_t(k)].size());
            for (std::uint32_t qq = T.centroid_offset[entry]; qq < T.centroid_offset[entry + 1];) {
              int n = T.centroid_loop_edges[qq];
              Vec3 sum{0, 0, 0};
              for (int e = 0; e < n; ++e) sum += edge_point(i, j, k, T.centroid_loop_edges[qq + 1 + std::uint32_t(e)]);
              layer_extra[std::size_t(k)].push_back(A * (sum / double(n)) + origin);
              qq += std::uint32_t(n) + 1;
            }
            for (std::uint32_t t = T.offset[entry]; t < T.offset[entry + 1]; ++t) {
              int code = T.tri_edges[t];
              out.push_back(code < kCentroid ? vertex(code)
                                             : (kExtraFlag | (extra_base + std::uint32_t(code - kCentroid))));
            }
          }
        }
      }
    }
  }
  // Centroid vertices go after the edge vertices, layer by layer.
  std::size_t total = 0, next_extra = num_vertices;
  for (std::size_t l = 0; l < layer_tris.size(); ++l) {
    for (std::uint32_t& id : layer_tris[l])
      if (id & kExtraFlag) id = std::uint32_t(next_extra + (id & ~kExtraFlag));
    for (Vec3 p : layer_extra[l]) mesh.points.push_back(p);
    next_extra += layer_extra[l].size();
    total += layer_tris[l].size();
  }
  mesh.tri.reserve(total);
  for (auto& l : layer_tris) mesh.tri.insert(mesh.tri.end(), l.begin(), l.end());
  if (stats) {
    stats->active_cubes = active_total;
    stats->ambiguous_faces = ambiguous_total;
  }
  return mesh;
}

}  // namespace vseg

namespace vseg {

TriMesh marching_cubes_closed(const Volume<float>& vol, float iso, MarchingCubesStats* stats) {
  Volume<float> padded;
  static_cast<Grid&>(padded) = vol.grid();
  padded.dims = {vol.nx() + 2, vol.ny() + 2, vol.nz() + 2};
  padded.origin = vol.index_to_world({-1, -1, -1});
  // The lowest float is outside and so far below iso that the interpolated crossing lands on
  // the border voxel centre (t = 0).
  padded.data.assign(padded.num_voxels(), std::numeric_limits<float>::lowest());
#pragma omp parallel for schedule(static)
  for (std::int64_t k = 0; k < vol.nz(); ++k)
    for (std::int64_t j = 0; j < vol.ny(); ++j) {
      const float* src = &vol.data[vol.index(0, j, k)];
      std::copy(src, src + vol.nx(), &padded.data[padded.index(1, j + 1, k + 1)]);
    }
  return marching_cubes(padded, iso, stats);
}

}  // namespace vseg
