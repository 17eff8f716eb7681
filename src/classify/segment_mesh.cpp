// The mesh segmentation stage; see segment_mesh.hpp.
#include "classify/segment_mesh.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <limits>
#include <string>

#include "core/error.hpp"
#include "delaunay/quality.hpp"
#include "mesh/region_surface.hpp"
#include "mesh/tet_adjacency.hpp"
#include "surface/mesh_topology.hpp"
#include "surface/surface_filters.hpp"

namespace vseg {

namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

}  // namespace

const char* ct_tissue_name(int tissue) {
  switch (tissue) {
    case kTissueAir: return "air";
    case kTissueSoft: return "soft";
    case kTissueBone: return "bone";
  }
  return "?";
}

Json SegmentParams::to_json() const {
  Json j = Json::object();
  j.set("classification", classify.to_json());
  j.set("merging", merge.to_json());
  j.set("small_voxels", (unsigned long long)small_voxels);
  j.set("mixed_unclassified", mixed_unclassified);
  j.set("edge_tets_unclassified", edge_tets_unclassified);
  if (edge_tets_unclassified) j.set("edge_tet_fraction", edge_tet_fraction);
  Json tx = Json::array();
  if (texture.ring) tx.push_back("ring");
  if (texture.glcm) tx.push_back("glcm");
  if (texture.lbp) tx.push_back("lbp");
  j.set("extra_features", tx);
  j.set("ct", ct);
  if (ct) {
    j.set("air_below_hu", air_below_hu);
    j.set("bone_above_hu", bone_above_hu);
  }
  j.set("min_part_volume_mm3", min_part_volume_mm3);
  j.set("min_region_mm3", min_region_mm3 < 0 ? min_part_volume_mm3 : min_region_mm3);
  j.set("min_part_fraction", min_part_fraction);
  j.set("spike_angle_deg", spike_angle_deg);
  j.set("appendage_passes", appendage_passes);
  j.set("appendage_cone_sr", appendage_cone_sr);
  j.set("appendage_min_shift", appendage_min_shift);
  return j;
}

Json MeshSegmentation::report() const {
  Json j = Json::object();
  Json fe = Json::object();
  fe.set("tets", (unsigned long long)features.num_tets());
  fe.set("small_tets", (unsigned long long)features.num_small);
  fe.set("tets_without_voxel", (unsigned long long)features.num_empty);
  fe.set("edge_tets_unclassified", (unsigned long long)edge_tets);
  if (relabelled) {
    Json rl = Json::object();
    rl.set("mixed_tets", (unsigned long long)relabel_mixed_tets);
    rl.set("minority_voxels", (unsigned long long)relabel_minority_voxels);
    j.set("relabel_after_sliver_removal", rl);
  }
  j.set("features", fe);
  // Histograms: voxels by tet mean (64 equal bins over the means' range), tets by voxel count
  // (bin k: counts in [2^k - 1, 2^(k+1) - 1), so bin 0 holds the tets without a voxel).
  {
    Json h = Json::object();
    double lo = 1e300, hi = -1e300;
    for (double m : features.mean) lo = std::min(lo, m), hi = std::max(hi, m);
    const int nb = 64;
    std::vector<double> by_mean(nb, 0);
    std::vector<unsigned long long> by_count(33, 0);
    for (std::size_t t = 0; t < features.num_tets(); ++t) {
      const int b = hi > lo ? std::min(nb - 1, int((features.mean[t] - lo) / (hi - lo) * nb)) : 0;
      by_mean[std::size_t(b)] += features.count[t];
      int k = 0;
      while (k < 32 && (std::uint64_t(features.count[t]) + 1) >> (k + 1)) ++k;
      ++by_count[std::size_t(k)];
    }
    while (!by_count.empty() && by_count.back() == 0) by_count.pop_back();
    Json m = Json::object();
    m.set("lo", lo);
    m.set("hi", hi);
    Json mb = Json::array();
    for (double v : by_mean) mb.push_back(v);
    m.set("voxels", mb);
    h.set("tet_mean", m);
    Json cb = Json::array();
    for (unsigned long long v : by_count) cb.push_back(v);
    h.set("tets_by_voxel_count_log2", cb);
    j.set("histograms", h);
  }
  j.set("classification", classes.report());
  j.set("merging", regions.report());
  Json rt = Json::array();
  for (std::int32_t t : region_tissue) rt.push_back(t);
  j.set("region_tissue", rt);
  Json s = Json::array();
  for (const TissueSurface& ts : surfaces) {
    Json o = Json::object();
    o.set("tissue", ts.name);
    o.set("faces", (unsigned long long)ts.surface.num_faces());
    o.set("vertices", (unsigned long long)ts.surface.num_points());
    o.set("components_before_filter", (unsigned long long)ts.components_before);
    o.set("components", (unsigned long long)ts.components);
    o.set("faces_removed", (unsigned long long)ts.removed_faces);
    o.set("spikes_flattened", (unsigned long long)ts.spikes);
    o.set("pinched_copies_separated", (unsigned long long)ts.separated_copies);
    Json pv = Json::array();
    for (std::size_t k = 0; k < ts.part_volumes.size() && k < 10; ++k) pv.push_back(ts.part_volumes[k]);
    o.set("largest_part_volumes_mm3", pv);
    o.set("closed_manifold", ts.closed_manifold);
    s.push_back(o);
  }
  j.set("surfaces", s);
  j.set("appendages", (unsigned long long)appendages);
  Json sec = Json::object();
  sec.set("rasterise", seconds_rasterise);
  sec.set("features", seconds_features);
  sec.set("graph", seconds_graph);
  sec.set("classification", classes.seconds_fit + classes.seconds_graph + classes.seconds_cut);
  sec.set("merging", regions.seconds);
  sec.set("surfaces", seconds_surfaces);
  j.set("seconds", sec);
  return j;
}

std::size_t remove_appendages(const TetMesh& mesh, const std::int32_t* adj, std::vector<std::int32_t>& tissue,
                              std::vector<std::int32_t>& region, int passes, double cone_sr, const AppendageGuard* guard) {
  const std::size_t T = tissue.size();
  if (region.size() != T || mesh.num_tets() != T)
    throw Error("remove_appendages: the mesh, tissues and regions disagree on the number of tets");
  if (passes <= 0 || T == 0) return 0;
  const std::size_t V = mesh.num_points();
  // Vertex -> tet corners (CSR, 4 t + corner), each tet's solid angle at each corner, and the
  // vertices on the hull (their tets do not close around them: the cone rule skips them).
  std::vector<std::uint32_t> vbegin(V + 1, 0), vtets(4 * T);
  for (std::size_t i = 0; i < 4 * T; ++i) ++vbegin[mesh.tet[i] + 1];
  for (std::size_t v = 0; v < V; ++v) vbegin[v + 1] += vbegin[v];
  {
    std::vector<std::uint32_t> fill(vbegin.begin(), vbegin.end() - 1);
    for (std::size_t i = 0; i < 4 * T; ++i) vtets[fill[mesh.tet[i]]++] = std::uint32_t(i);
  }
  std::vector<double> angle(cone_sr > 0 ? 4 * T : 0);
  std::vector<std::uint8_t> hull(V, 0);
  if (cone_sr > 0) {
#pragma omp parallel for schedule(static)
    for (std::int64_t ti = 0; ti < std::int64_t(T); ++ti) {
      const std::uint32_t* q = &mesh.tet[4 * std::size_t(ti)];
      const std::array<double, 4> w =
          tet_solid_angles(mesh.points[q[0]], mesh.points[q[1]], mesh.points[q[2]], mesh.points[q[3]]);
      for (int k = 0; k < 4; ++k) angle[4 * std::size_t(ti) + std::size_t(k)] = w[std::size_t(k)];
    }
    for (std::size_t t = 0; t < T; ++t)
      for (int f = 0; f < 4; ++f)
        if (adj[4 * t + std::size_t(f)] < 0)  // face f is opposite corner f
          for (int k = 0; k < 4; ++k)
            if (k != f) hull[mesh.tet[4 * t + std::size_t(k)]] = 1;
  }

  struct Mark {
    double cone = std::numeric_limits<double>::infinity();  // what decided: 0 the face rule, else the solid angle
    std::int32_t from = -1, tissue = -1, region = -1;      // the thin tissue, the one it goes to, its region
  };
  std::size_t changed = 0;
  std::vector<Mark> vmark(V), tmark(T);
  std::vector<std::int32_t> next_tissue, next_region;
  for (int pass = 0; pass < passes; ++pass) {
    // Face rule: a tet with at most one neighbour of its tissue and three of another.
#pragma omp parallel for schedule(static)
    for (std::int64_t ti = 0; ti < std::int64_t(T); ++ti) {
      const std::size_t t = std::size_t(ti);
      tmark[t] = Mark{};
      std::int32_t nt[4], nr[4];
      int k = 0, own = 0;
      for (int f = 0; f < 4; ++f) {
        const std::int32_t u = adj[4 * t + std::size_t(f)];
        if (u < 0) continue;
        nt[k] = tissue[std::size_t(u)];
        nr[k] = region[std::size_t(u)];
        own += nt[k] == tissue[t];
        ++k;
      }
      if (own > 1 || k < 3) continue;
      std::int32_t b = -1;  // the other tissue of at least three neighbours (at most one can be)
      for (int i = 0; i < k && b < 0; ++i) {
        if (nt[i] == tissue[t]) continue;
        int c = 0;
        for (int j = 0; j < k; ++j) c += nt[j] == nt[i];
        if (c >= 3) b = nt[i];
      }
      if (b < 0) continue;
      std::int32_t best = -1;  // the region most of the b neighbours have; ties: the smaller id
      int best_c = 0;
      for (int i = 0; i < k; ++i) {
        if (nt[i] != b) continue;
        int c = 0;
        for (int j = 0; j < k; ++j) c += nt[j] == b && nr[j] == nr[i];
        if (c > best_c || (c == best_c && nr[i] < best)) best = nr[i], best_c = c;
      }
      tmark[t] = {0.0, tissue[t], b, best};
    }
    // Cone rule: at an interior vertex, the tissue whose tets fill the smallest solid angle,
    // when below cone_sr, goes to the tissue filling the largest one.
    if (cone_sr > 0) {
#pragma omp parallel
      {
        std::vector<std::pair<std::int32_t, double>> sum;  // tissue -> solid angle
        std::vector<std::pair<std::int32_t, int>> votes;   // region -> tets
#pragma omp for schedule(dynamic, 256)
        for (std::int64_t vi = 0; vi < std::int64_t(V); ++vi) {
          const std::size_t v = std::size_t(vi);
          vmark[v] = Mark{};
          if (hull[v]) continue;
          sum.clear();
          for (std::uint32_t a = vbegin[v]; a < vbegin[v + 1]; ++a) {
            const std::int32_t ts = tissue[vtets[a] / 4];
            auto it = std::find_if(sum.begin(), sum.end(), [&](const auto& e) { return e.first == ts; });
            if (it == sum.end()) sum.emplace_back(ts, angle[vtets[a]]);
            else it->second += angle[vtets[a]];
          }
          if (sum.size() < 2) continue;
          std::size_t lo = 0, hi = 0;
          for (std::size_t i = 1; i < sum.size(); ++i) {
            if (sum[i].second < sum[lo].second || (sum[i].second == sum[lo].second && sum[i].first < sum[lo].first)) lo = i;
            if (sum[i].second > sum[hi].second || (sum[i].second == sum[hi].second && sum[i].first < sum[hi].first)) hi = i;
          }
          if (lo == hi || !(sum[lo].second < cone_sr)) continue;
          votes.clear();
          for (std::uint32_t a = vbegin[v]; a < vbegin[v + 1]; ++a) {
            const std::size_t t = vtets[a] / 4;
            if (tissue[t] != sum[hi].first) continue;
            auto it = std::find_if(votes.begin(), votes.end(), [&](const auto& e) { return e.first == region[t]; });
            if (it == votes.end()) votes.emplace_back(region[t], 1);
            else ++it->second;
          }
          std::pair<std::int32_t, int> best{-1, 0};
          for (const auto& e : votes)
            if (e.second > best.second || (e.second == best.second && e.first < best.first)) best = e;
          vmark[v] = {sum[lo].second, sum[lo].first, sum[hi].first, best.first};
        }
      }
    }
    // Each tet takes the mark that decided with the smallest measure (the face rule first,
    // then the thinnest cone among its corners; ties: the earlier corner), if the guard lets it.
    next_tissue = tissue;
    next_region = region;
    std::size_t n = 0;
#pragma omp parallel for schedule(static) reduction(+ : n)
    for (std::int64_t ti = 0; ti < std::int64_t(T); ++ti) {
      const std::size_t t = std::size_t(ti);
      Mark m = tmark[t];
      if (cone_sr > 0)
        for (int k = 0; k < 4; ++k) {
          const Mark& c = vmark[mesh.tet[4 * t + std::size_t(k)]];
          if (c.from == tissue[t] && c.cone < m.cone) m = c;
        }
      if (m.tissue >= 0 && m.tissue != tissue[t] && guard) {
        const double ma = guard->region_mean[region[t]], mb = guard->region_mean[m.region], x = guard->tet_mean[t];
        if (!(std::fabs(x - ma) >= guard->min_shift * std::fabs(mb - ma))) m.tissue = -1;
      }
      if (m.tissue >= 0 && m.tissue != tissue[t]) {
        next_tissue[t] = m.tissue;
        next_region[t] = m.region;
        ++n;
      }
    }
    if (n == 0) break;
    tissue.swap(next_tissue);
    region.swap(next_region);
    changed += n;
  }
  return changed;
}

namespace {

// The surfaces of the tissues (CT: soft, bone; else one per region 1..R) with the filters of
// Fig. 5.6.
std::vector<TissueSurface> tissue_surfaces(const TetMesh& mesh, const TetAdjacency& adj,
                                           const std::vector<std::int32_t>& tet_tissue, std::size_t R,
                                           const SegmentParams& p) {
  std::vector<TissueSurface> out;
  std::vector<std::int32_t> wanted;
  if (p.ct) {
    wanted = {kTissueSoft, kTissueBone};
  } else {
    for (std::size_t r = 0; r < R; ++r) wanted.push_back(std::int32_t(r + 1));
  }
  RegionSurfaceOptions ro;
  ro.labels = wanted;
  std::vector<RegionSurface> rs = region_surfaces(mesh, adj, tet_tissue, ro);
  for (RegionSurface& r : rs) {
    TissueSurface ts;
    ts.tissue = r.label;
    ts.name = p.ct ? ct_tissue_name(r.label) : "region_" + std::to_string(r.label);
    ts.surface = std::move(r.mesh);
    ts.surface.face_label.clear();
    ts.separated_copies = separate_copies(ts.surface, r.mesh_vertex, 1e-3);
    const PartsRemoved pr = remove_small_parts(ts.surface, p.min_part_volume_mm3, p.min_part_fraction);
    ts.components_before = pr.components_before;
    ts.components = pr.components_after;
    ts.removed_faces = pr.faces_removed;
    ts.part_volumes = pr.volumes;
    ts.spikes = remove_spikes(ts.surface, p.spike_angle_deg, 5);
    ts.closed_manifold = analyze_topology(ts.surface).closed_manifold();
    out.push_back(std::move(ts));
  }
  return out;
}

}  // namespace

MeshSegmentation segment_mesh(const TetMesh& mesh, const Volume<float>& image, const SegmentParams& p,
                              const Volume<std::uint8_t>* edges) {
  MeshSegmentation s;
  if (edges && edges->dims != image.dims) throw Error("segment_mesh: the edge mask and the image differ in size");
  auto t0 = Clock::now();
  const TetVoxels tv = rasterize(mesh, image.grid());
  s.seconds_rasterise = since(t0);
  t0 = Clock::now();
  s.features = tet_features(tv, image, mesh, p.small_voxels);
  s.seconds_features = since(t0);
  t0 = Clock::now();
  const TetAdjacency adj = tet_adjacency(mesh);
  const TetGraph graph = tet_face_graph(mesh, adj);
  s.seconds_graph = since(t0);
  if (p.texture.ring || p.texture.glcm || p.texture.lbp) {
    t0 = Clock::now();
    s.texture = tet_texture(s.features, tv, image, adj.neighbor.data(), p.texture);
    s.seconds_features += since(t0);
  }
  s.classes = classify_tets(s.features, &graph, p.classify, s.texture.d > 0 ? &s.texture : nullptr);
  MergeParams mp = p.merge;
  {
    const Grid& g = image.grid();
    const double voxel_mm3 = std::fabs(determinant(g.direction)) * g.spacing.x * g.spacing.y * g.spacing.z;
    const double mm3 = p.min_region_mm3 < 0 ? p.min_part_volume_mm3 : p.min_region_mm3;
    if (mm3 > 0 && voxel_mm3 > 0) {
      const double n = std::ceil(mm3 / voxel_mm3);
      mp.min_region_voxels = std::max(mp.min_region_voxels, n >= 4e9 ? 4000000000u : std::uint32_t(n));
    }
  }
  if (edges && p.mixed_unclassified && p.edge_tets_unclassified) {
    for (std::size_t t = 0; t < mesh.num_tets(); ++t) {
      if (s.classes.mixed[t] || tv.count(t) == 0) continue;
      std::uint64_t on = 0;
      for (std::uint64_t a = tv.begin[t]; a < tv.begin[t + 1]; ++a) on += edges->data[tv.voxel[a]] != 0;
      if (on > 0 && double(on) >= p.edge_tet_fraction * double(tv.count(t))) {
        s.classes.mixed[t] = 1;
        ++s.edge_tets;
      }
    }
  }
  TetValues values;  // the voxels of the mixed tets, for the merging's L1 fit (merge.hpp)
  if (p.mixed_unclassified) {
    const std::size_t T = mesh.num_tets();
    values.begin.assign(T + 1, 0);
    for (std::size_t t = 0; t < T; ++t) values.begin[t + 1] = values.begin[t] + (s.classes.mixed[t] ? tv.count(t) : 0);
    values.value.resize(values.begin[T]);
    for (std::size_t t = 0; t < T; ++t)
      if (s.classes.mixed[t])
        for (std::uint64_t a = tv.begin[t], o = values.begin[t]; a < tv.begin[t + 1]; ++a, ++o) values.value[o] = image.data[tv.voxel[a]];
  }
  s.regions = merge_regions(s.features, graph.graph, s.classes.cls, mp, p.mixed_unclassified ? &s.classes.mixed : nullptr,
                            p.mixed_unclassified ? &values : nullptr);
  const std::size_t R = s.regions.num_regions();
  s.region_tissue.resize(R);
  for (std::size_t r = 0; r < R; ++r) {
    if (p.ct) {
      const double m = s.regions.mean[r];
      s.region_tissue[r] = m < p.air_below_hu ? kTissueAir : m <= p.bone_above_hu ? kTissueSoft : kTissueBone;
    } else {
      s.region_tissue[r] = std::int32_t(r + 1);
    }
  }
  const std::size_t T = mesh.num_tets();
  s.tet_tissue.resize(T);
  for (std::size_t t = 0; t < T; ++t) s.tet_tissue[t] = s.region_tissue[std::size_t(s.regions.region[t])];
  {
    // Guarded by the tets' own voxels (the header): the region means of the merging.
    AppendageGuard guard{s.features.mean.data(), s.regions.mean.data(), p.appendage_min_shift};
    s.appendages = remove_appendages(mesh, adj.neighbor.data(), s.tet_tissue, s.regions.region, p.appendage_passes,
                                     p.appendage_cone_sr, &guard);
  }
  std::vector<std::int32_t> label1(T);
  for (std::size_t t = 0; t < T; ++t) label1[t] = s.regions.region[t] + 1;
  s.labels = labels_to_volume(label1, tv, image.grid(), 0);
  s.tissues = labels_to_volume(s.tet_tissue, tv, image.grid(), 0);

  t0 = Clock::now();
  s.surfaces = tissue_surfaces(mesh, adj, s.tet_tissue, R, p);
  s.seconds_surfaces = since(t0);
  return s;
}

void relabel_segmentation(MeshSegmentation& s, const TetMesh& mesh, const Grid& grid, const SegmentParams& p) {
  if (s.labels.dims != grid.dims) throw Error("relabel_segmentation: the label volume and the grid differ in size");
  auto t0 = Clock::now();
  const TetVoxels tv = rasterize(mesh, grid);
  s.seconds_rasterise += since(t0);
  // Tissue first, then region: the sliver removal kept the tissue interfaces, not the
  // interfaces between regions of one tissue, so a tet may hold several regions of its tissue.
  VoxelVector<std::int32_t>().swap(s.tissues.data);  // rebuilt below (4 bytes a voxel less at the peak)
  const Mat3 inv = inverse(grid.direction);
  const std::size_t T = mesh.num_tets(), R = s.region_tissue.size();
  if (R == 0) throw Error("relabel_segmentation: no regions");
  const bool given = mesh.region.size() == T;
  const auto tissue_of = [&](std::int32_t l) { return s.region_tissue[std::size_t(std::clamp<std::int32_t>(l, 1, std::int32_t(R)) - 1)]; };
  std::vector<std::int32_t> label1(T);
  s.regions.region.assign(T, 0);
  s.tet_tissue.assign(T, 0);
  std::size_t mixed = 0, minority = 0;
#pragma omp parallel reduction(+ : mixed, minority)
  {
    std::vector<std::pair<std::int32_t, std::size_t>> tally;
#pragma omp for schedule(dynamic, 1024)
    for (std::int64_t ti = 0; ti < std::int64_t(T); ++ti) {
      const std::size_t t = std::size_t(ti);
      // A tet without voxel centres: its nearest voxel's region (as majority_labels); the
      // others take theirs from their voxels below.
      std::int32_t l = tv.count(t) == 0 ? label_at_centroid(s.labels, mesh, t, inv) : 0;
      if (tv.count(t) > 0) {
        auto vote = [&](std::int32_t key) {
          for (auto& [k, c] : tally)
            if (k == key) return void(++c);
          tally.emplace_back(key, 1);
        };
        auto best = [&]() {  // most votes; ties: the smallest key
          std::pair<std::int32_t, std::size_t> b{0, 0};
          for (const auto& [k, c] : tally)
            if (c > b.second || (c == b.second && k < b.first)) b = {k, c};
          return b;
        };
        tally.clear();
        for (std::uint64_t a = tv.begin[t]; a < tv.begin[t + 1]; ++a) vote(tissue_of(s.labels.data[tv.voxel[a]]));
        auto [tissue, votes] = best();
        if (given) {  // the tet's own tissue (mesh.region), kept by the sliver removal
          tissue = mesh.region[t];
          votes = 0;
          for (const auto& [k, c] : tally)
            if (k == tissue) votes = c;
        }
        mixed += votes < tv.count(t);
        minority += tv.count(t) - votes;
        tally.clear();
        for (std::uint64_t a = tv.begin[t]; a < tv.begin[t + 1]; ++a) {
          const std::int32_t r = s.labels.data[tv.voxel[a]];
          if (tissue_of(r) == tissue) vote(r);
        }
        if (votes > 0) l = best().first;
      }
      if (given && (tv.count(t) == 0 || tissue_of(l) != mesh.region[t])) {
        // No voxel of its own tissue: the region of that tissue nearest in label order is
        // not meaningful, so the first region of the tissue stands in.
        for (std::size_t r = 0; r < R; ++r)
          if (s.region_tissue[r] == mesh.region[t]) {
            if (tissue_of(l) != mesh.region[t]) l = std::int32_t(r + 1);
            break;
          }
      }
      l = std::clamp<std::int32_t>(l, 1, std::int32_t(R));
      label1[t] = l;
      s.regions.region[t] = l - 1;
      s.tet_tissue[t] = given ? mesh.region[t] : s.region_tissue[std::size_t(l - 1)];
    }
  }
  s.relabelled = true;
  s.relabel_mixed_tets = mixed;
  s.relabel_minority_voxels = minority;
  VoxelVector<std::int32_t>().swap(s.labels.data);  // the classified volume is no longer needed
  s.labels = labels_to_volume(label1, tv, grid, 0);
  s.tissues = labels_to_volume(s.tet_tissue, tv, grid, 0);
  t0 = Clock::now();
  const TetAdjacency adj = tet_adjacency(mesh);
  s.surfaces = tissue_surfaces(mesh, adj, s.tet_tissue, R, p);
  s.seconds_surfaces += since(t0);
}

}  // namespace vseg
