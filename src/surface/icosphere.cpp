#include "surface/icosphere.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <unordered_map>
#include <vector>

#include "core/error.hpp"

namespace vseg {

TriMesh icosphere(int levels, double radius, Vec3 centre) {
  if (levels < 0 || levels > 10) throw Error("icosphere: levels must be 0..10");
  if (!(radius > 0) || !std::isfinite(radius)) throw Error("icosphere: the radius must be positive and finite");
  const double t = (1 + std::sqrt(5.0)) / 2;  // the golden ratio: corners (0, +-1, +-t) cycled
  std::vector<Vec3> v = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0}, {0, -1, t}, {0, 1, t},
                         {0, -1, -t}, {0, 1, -t}, {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
  std::vector<std::uint32_t> f = {0, 11, 5, 0, 5,  1,  0, 1, 7, 0, 7,  10, 0, 10, 11, 1, 5, 9, 5, 11,
                                  4, 11, 10, 2, 10, 7, 6, 7, 1, 8, 3,  9,  4, 3,  4,  2, 3, 2, 6, 3,
                                  6, 8,  3,  8, 9,  4, 9, 5, 2, 4, 11, 6,  2, 10, 8,  6, 7, 9, 8, 1};
  for (int l = 0; l < levels; ++l) {
    // Triangle a, b, c -> a ab ca, b bc ab, c ca bc, ab bc ca: the orientation is kept.
    std::unordered_map<std::uint64_t, std::uint32_t> mid;
    auto midpoint = [&](std::uint32_t a, std::uint32_t b) {
      const std::uint64_t key = std::uint64_t(std::min(a, b)) << 32 | std::max(a, b);
      if (auto it = mid.find(key); it != mid.end()) return it->second;
      v.push_back(0.5 * (v[a] + v[b]));
      return mid[key] = std::uint32_t(v.size() - 1);
    };
    std::vector<std::uint32_t> g;
    g.reserve(4 * f.size());
    for (std::size_t k = 0; k < f.size(); k += 3) {
      const std::uint32_t a = f[k], b = f[k + 1], c = f[k + 2];
      const std::uint32_t ab = midpoint(a, b), bc = midpoint(b, c), ca = midpoint(c, a);
      g.insert(g.end(), {a, ab, ca, b, bc, ab, c, ca, bc, ab, bc, ca});
    }
    f = std::move(g);
  }
  TriMesh m;
  m.points.reserve(v.size());
  for (const Vec3& p : v) m.points.push_back(centre + radius * normalized(p));
  m.tri = std::move(f);
  return m;
}

}  // namespace vseg
