// Tissue-selective edge detection: power-law window + 3-D Canny per tissue, merged.
#include "volume/tissue_edges.hpp"

#include <sstream>

namespace vseg {

TissueWindow tissue_preset(const std::string& name) {
  if (name == "soft") return {"soft", {-200, 200, 1.0}, {1.0, 0.04, 0.10}};
  if (name == "bone") return {"bone", {150, 1500, 0.5}, {0.8, 0.06, 0.15}};
  throw Error("tissue_preset: unknown tissue '" + name + "' (known: soft, bone)");
}

std::vector<TissueWindow> tissue_presets(const std::string& names) {
  std::vector<TissueWindow> out;
  std::stringstream ss(names);
  std::string item;
  while (std::getline(ss, item, ','))
    if (!item.empty()) out.push_back(tissue_preset(item));
  if (out.empty()) throw Error("tissue_presets: no tissue named in '" + names + "'");
  return out;
}

CannyResult tissue_edges(const Volume<float>& in, const std::vector<TissueWindow>& windows) {
  if (windows.empty()) throw Error("tissue_edges: no tissue window given");
  CannyResult merged;
  for (std::size_t w = 0; w < windows.size(); ++w) {
    CannyResult r = canny_3d(power_law(in, windows[w].window), windows[w].canny);
    if (w == 0) {
      merged = std::move(r);
      continue;
    }
    // Merge two index-sorted lists.
    CannyResult m;
    m.edges = std::move(merged.edges);
    const std::size_t na = merged.voxel.size(), nb = r.voxel.size();
    m.voxel.reserve(na + nb);
    m.position.reserve(na + nb);
    m.normal.reserve(na + nb);
    m.magnitude.reserve(na + nb);
    auto take = [&](const CannyResult& s, std::size_t e) {
      m.voxel.push_back(s.voxel[e]);
      m.position.push_back(s.position[e]);
      m.normal.push_back(s.normal[e]);
      m.magnitude.push_back(s.magnitude[e]);
    };
    std::size_t a = 0, b = 0;
    while (a < na || b < nb) {
      if (b == nb || (a < na && merged.voxel[a] < r.voxel[b])) {
        take(merged, a++);
      } else if (a == na || r.voxel[b] < merged.voxel[a]) {
        take(r, b++);
      } else {
        if (r.magnitude[b] > merged.magnitude[a]) take(r, b);
        else take(merged, a);
        ++a;
        ++b;
      }
    }
    for (std::size_t n = 0; n < m.edges.data.size(); ++n) m.edges.data[n] |= r.edges.data[n];
    merged = std::move(m);
  }
  return merged;
}

}  // namespace vseg
