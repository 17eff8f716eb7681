// Lab 02, reference solution: a super tetrahedron, exact predicates from the engine, and two
// ways of finding the cavity (every tet tested / a walk and a breadth-first search).
#include <algorithm>
#include <cmath>
#include <map>
#include <unordered_map>
#include <vector>

#include "common/lab.hpp"
#include "delaunay/predicates.hpp"
#include "lab.hpp"

namespace lab02 {
namespace {

constexpr std::uint32_t NONE = ~std::uint32_t(0);

// Input points then the four super vertices, packed xyz; the super tetrahedron as the
// first tet, positively oriented.
std::vector<double> with_super_vertices(const vseg::Points& pts, Tet& super) {
  const std::size_t n = pts.size();
  double lo[3] = {pts.x[0], pts.y[0], pts.z[0]}, hi[3] = {lo[0], lo[1], lo[2]};
  std::vector<double> xyz(3 * (n + 4));
  for (std::size_t i = 0; i < n; ++i) {
    const double p[3] = {pts.x[i], pts.y[i], pts.z[i]};
    for (int a = 0; a < 3; ++a) {
      xyz[3 * i + a] = p[a];
      lo[a] = std::min(lo[a], p[a]);
      hi[a] = std::max(hi[a], p[a]);
    }
  }
  double size = std::max({hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]});
  if (!(size > 0)) size = 1;
  const double R = 1e6 * size;
  const double dirs[4][3] = {{1, 1, 1}, {1, -1, -1}, {-1, 1, -1}, {-1, -1, 1}};
  for (int s = 0; s < 4; ++s)
    for (int a = 0; a < 3; ++a) xyz[3 * (n + s) + a] = 0.5 * (lo[a] + hi[a]) + R * dirs[s][a];
  super = {std::uint32_t(n), std::uint32_t(n + 1), std::uint32_t(n + 2), std::uint32_t(n + 3)};
  if (vseg::orient3d(&xyz[3 * super[0]], &xyz[3 * super[1]], &xyz[3 * super[2]], &xyz[3 * super[3]]) < 0)
    std::swap(super[2], super[3]);
  return xyz;
}

// The tets without a super vertex, corners sorted, list sorted.
std::vector<Tet> finite_sorted(const std::vector<Tet>& tets, const std::vector<char>& alive, std::size_t n) {
  std::vector<Tet> out;
  for (std::size_t t = 0; t < tets.size(); ++t) {
    if (!alive[t]) continue;
    Tet c = tets[t];
    if (c[0] >= n || c[1] >= n || c[2] >= n || c[3] >= n) continue;
    std::sort(c.begin(), c.end());
    out.push_back(c);
  }
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace

std::vector<Tet> delaunay_naive(const vseg::Points& points) {
  const std::size_t n = points.size();
  if (n < 4) return {};
  Tet super;
  const std::vector<double> xyz = with_super_vertices(points, super);
  auto P = [&](std::uint32_t v) { return &xyz[3 * std::size_t(v)]; };
  std::vector<Tet> tets{super};  // the live tets only: the scan below compacts the list
  std::vector<Tet> cavity;
  std::map<std::array<std::uint32_t, 3>, std::pair<int, std::pair<std::size_t, int>>> faces;
  for (std::uint32_t i = 0; i < n; ++i) {
    const double* p = P(i);
    cavity.clear();
    std::size_t kept = 0;
    for (const Tet& c : tets) {
      if (vseg::insphere(P(c[0]), P(c[1]), P(c[2]), P(c[3]), p) > 0)
        cavity.push_back(c);
      else
        tets[kept++] = c;
    }
    tets.resize(kept);
    faces.clear();
    for (std::size_t t = 0; t < cavity.size(); ++t)
      for (int f = 0; f < 4; ++f) {
        std::array<std::uint32_t, 3> key;
        for (int k = 0, m = 0; k < 4; ++k)
          if (k != f) key[m++] = cavity[t][k];
        std::sort(key.begin(), key.end());
        auto& e = faces[key];
        ++e.first;
        e.second = {t, f};
      }
    for (const auto& [key, e] : faces) {
      if (e.first != 1) continue;  // shared by two cavity tets: interior
      Tet c = cavity[e.second.first];
      c[e.second.second] = i;  // p replaces the corner opposite the face: same orientation
      tets.push_back(c);
    }
  }
  const std::vector<char> alive(tets.size(), 1);
  return finite_sorted(tets, alive, n);
}

std::vector<Tet> delaunay_walk(const vseg::Points& points, const std::vector<std::uint32_t>* order, WalkStats* stats) {
  const std::size_t n = points.size();
  if (n < 4) return {};
  if (order && order->size() != n) throw std::invalid_argument("delaunay_walk: order has the wrong size");
  Tet super;
  const std::vector<double> xyz = with_super_vertices(points, super);
  auto P = [&](std::uint32_t v) { return &xyz[3 * std::size_t(v)]; };
  std::vector<Tet> tv{super};                           // corners
  std::vector<Tet> tn{Tet{NONE, NONE, NONE, NONE}};     // neighbour across the face opposite each corner
  std::vector<std::uint32_t> mark{0};                   // 2 k: in the cavity of insertion k, 2 k + 1: tested, outside
  std::vector<char> dead{0};                            // a free slot
  std::vector<std::uint32_t> free_slots;
  struct Boundary {
    std::uint32_t t;    // cavity tet
    int f;              // its face
    std::uint32_t out;  // the tet across (NONE: outside the super tet)
    int g;              // the face of `out` that is this face
  };
  std::vector<std::uint32_t> cavity;
  std::vector<Boundary> boundary;
  std::unordered_map<std::uint64_t, std::pair<std::uint32_t, int>> open_faces;
  WalkStats st;
  std::uint32_t last = 0, rng = 0x9e3779b9u;
  for (std::size_t k = 0; k < n; ++k) {
    const std::uint32_t i = order ? (*order)[k] : std::uint32_t(k);
    const double* p = P(i);
    const std::uint32_t in = 2 * std::uint32_t(k + 1), out = in + 1;
    // locate: the stochastic visibility walk
    std::uint32_t t = last;
    for (;;) {
      rng ^= rng << 13, rng ^= rng >> 17, rng ^= rng << 5;
      const int start = int(rng & 3);
      bool moved = false;
      for (int s = 0; s < 4 && !moved; ++s) {
        const int f = (start + s) & 3;
        const double* q[4] = {P(tv[t][0]), P(tv[t][1]), P(tv[t][2]), P(tv[t][3])};
        q[f] = p;
        if (vseg::orient3d(q[0], q[1], q[2], q[3]) < 0) {  // p is beyond face f
          t = tn[t][f];
          ++st.walk_steps;
          moved = true;
        }
      }
      if (!moved) break;
    }
    // cavity: breadth-first over neighbours in conflict
    cavity.assign(1, t);
    mark[t] = in;
    boundary.clear();
    for (std::size_t c = 0; c < cavity.size(); ++c) {
      const std::uint32_t u = cavity[c];
      for (int f = 0; f < 4; ++f) {
        const std::uint32_t w = tn[u][f];
        if (w != NONE && mark[w] == in) continue;
        bool conflict = false;
        if (w != NONE && mark[w] != out) {
          ++st.insphere_tests;
          conflict = vseg::insphere(P(tv[w][0]), P(tv[w][1]), P(tv[w][2]), P(tv[w][3]), p) > 0;
          mark[w] = conflict ? in : out;
          if (conflict) cavity.push_back(w);
        }
        if (!conflict) {
          int g = -1;
          if (w != NONE)
            for (int h = 0; h < 4; ++h)
              if (tn[w][h] == u) g = h;
          boundary.push_back({u, f, w, g});
        }
      }
    }
    st.cavity_tets += cavity.size();
    // fill: cavity slots first, then new ones
    open_faces.clear();
    std::vector<Tet> new_v(boundary.size());
    for (std::size_t b = 0; b < boundary.size(); ++b) {
      new_v[b] = tv[boundary[b].t];
      new_v[b][boundary[b].f] = i;
    }
    for (std::size_t b = 0; b < boundary.size(); ++b) {
      std::uint32_t s;
      if (b < cavity.size()) {
        s = cavity[b];
      } else if (!free_slots.empty()) {
        s = free_slots.back();
        free_slots.pop_back();
        dead[s] = 0;
      } else {
        s = std::uint32_t(tv.size());
        tv.emplace_back();
        tn.emplace_back();
        mark.push_back(0);
        dead.push_back(0);
      }
      const Boundary& bf = boundary[b];
      tv[s] = new_v[b];
      tn[s] = Tet{NONE, NONE, NONE, NONE};
      tn[s][bf.f] = bf.out;
      if (bf.out != NONE) tn[bf.out][bf.g] = s;
      mark[s] = 0;
      // the three faces through p: the face opposite corner j holds the edge of the other two
      for (int j = 0; j < 4; ++j) {
        if (j == bf.f) continue;
        std::uint32_t e[2];
        for (int q = 0, m = 0; q < 4; ++q)
          if (q != j && q != bf.f) e[m++] = tv[s][q];
        const std::uint64_t key = (std::uint64_t(std::min(e[0], e[1])) << 32) | std::max(e[0], e[1]);
        auto [it, fresh] = open_faces.try_emplace(key, s, j);
        if (!fresh) {
          tn[s][j] = it->second.first;
          tn[it->second.first][it->second.second] = s;
          open_faces.erase(it);
        }
      }
      last = s;
    }
    // a cavity can have more tets than boundary faces: the slots left over are freed
    for (std::size_t b = boundary.size(); b < cavity.size(); ++b) {
      dead[cavity[b]] = 1;
      free_slots.push_back(cavity[b]);
    }
  }
  if (stats) *stats = st;
  std::vector<char> alive(tv.size());
  for (std::size_t t = 0; t < tv.size(); ++t) alive[t] = !dead[t];
  return finite_sorted(tv, alive, n);
}

}  // namespace lab02
