// bench_segment: the mesh segmentation (§5.3, issue 14) on variants of the CT head phantom,
// every method on the same adapted mesh, against the voxel FCM baseline, scored per CT tissue
// (F-measure, eq. 6.1) against the phantom's truth.
//
//   bench_segment [--quick] [--variants a,b,...] [--classes K] [--lambda W] [--cut-rho I]
//                 [--std-feature] [--oracle-only] [--stage-oracle] [--no-edge-tets] ...
// --stage-oracle: the oracle (each tet its majority truth tissue) of the mesh after each
// stage of the mesher (the Delaunay of the candidates, the adaptation loop, the sliver
// removal), with the bone surface's distance to the image edges' tangent planes and every
// vertex's: where along the mesher the fidelity is won or lost.
// VSEG_BENCH_VERBOSE=1: per classification, the class models, the large regions and where the
// bone errors are (voxels of pure, mixed and small tets; by the tet's mean).
// Variants: default (176^3, noise 20 HU), noise10, noise40, thin (skull 1.0 voxel at the
// temporal squamae instead of 1.5), aniso (the default head sampled at 0.5 x 0.5 x 2 mm),
// aniso-thin (0.5 x 0.5 x 2 mm, skull 1.5 voxels of 0.5 mm, tight field of view); --quick:
// default only.
// Each variant is meshed once by the pipeline's stages with their default parameters; the
// three classifications then run on that mesh with the given classification parameters.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <sstream>
#include <string>
#include <vector>

#include "bench_common.hpp"
#include "core/report.hpp"
#include "io/mesh_io.hpp"
#include "mesh/rasterize.hpp"
#include "mesh/region_surface.hpp"
#include "mesh/tet_adjacency.hpp"
#include "spatial/kdtree.hpp"
#include "volume/phantom_head.hpp"
#include "vseg/stages.hpp"

using namespace vseg;

namespace {

struct Variant {
  std::string name;
  HeadPhantomParams phantom;
};

std::vector<Variant> all_variants() {
  std::vector<Variant> v;
  HeadPhantomParams base;
  v.push_back({"default", base});
  HeadPhantomParams n10 = base;
  n10.noise_sigma_hu = 10;
  v.push_back({"noise10", n10});
  HeadPhantomParams n40 = base;
  n40.noise_sigma_hu = 40;
  v.push_back({"noise40", n40});
  HeadPhantomParams thin = base;
  thin.min_skull_thickness_vox = 1.0;
  v.push_back({"thin", thin});
  // aniso: the default head (same skull in mm, same field of view) sampled at 0.5 x 0.5 x 2 mm.
  // The phantom's skull thickness is given in voxels of x spacing, so it is rescaled to stay
  // 1.5 default voxels (1.83 mm); the dims keep the default field of view (215 mm).
  const Grid g0 = head_phantom_grid(base);
  HeadPhantomParams an = base;
  an.spacing = {0.5, 0.5, 2.0};
  const double s0[3] = {g0.spacing.x, g0.spacing.y, g0.spacing.z}, s1[3] = {0.5, 0.5, 2.0};
  for (std::size_t a = 0; a < 3; ++a) an.dims[a] = std::llround(double(g0.dims[a]) * s0[a] / s1[a]);
  an.min_skull_thickness_vox = base.min_skull_thickness_vox * s0[0] / s1[0];
  v.push_back({"aniso", an});
  // aniso-thin (an extra, harder case; until 2026-12-24 it was the "aniso" variant): the
  // skull 1.5 voxels of 0.5 mm (0.75 mm, half of L_min), the field of view fitted to the head.
  HeadPhantomParams at = base;
  at.spacing = {0.5, 0.5, 2.0};
  at.dims = {0, 0, 0};
  v.push_back({"aniso-thin", at});
  return v;
}

double f_of(const Json& rows, const char* tissue) {
  for (const Json& r : rows.items())
    if (r.at("tissue").as_string() == tissue) return r.at("f_measure").as_number();
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  bool quick = false, oracle_only = false, stage_oracle = false;
  std::string oracle_stl;
  auto numbers = [](const std::string& list) {
    std::vector<double> v;
    std::stringstream ss(list);
    std::string x;
    while (std::getline(ss, x, ',')) v.push_back(std::atof(x.c_str()));
    return v;
  };
  std::vector<double> classes{double(PipelineParams{}.segment.classify.classes)};
  std::vector<double> lambdas{PipelineParams{}.segment.classify.lambda};
  std::string variants;
  PipelineParams p;
  p.write_intermediates = false;  // the default: only the outputs a user needs
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "bench_segment: %s needs a value\n", a.c_str());
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--quick") quick = true;
    else if (a == "--variants") variants = next();
    else if (a == "--classes") classes = numbers(next());
    else if (a == "--lambda") lambdas = numbers(next());
    else if (a == "--cut-rho") p.segment.classify.rho = std::atof(next().c_str());
    else if (a == "--L_min") p.L_min = std::atof(next().c_str());
    else if (a == "--K") p.K = std::atof(next().c_str());
    else if (a == "--T_avg") p.T_avg = std::atof(next().c_str());
    else if (a == "--max-vertices") p.max_vertices = std::uint64_t(std::atoll(next().c_str()));
    else if (a == "--oracle-only") oracle_only = true;
    else if (a == "--oracle-stl") oracle_stl = next();
    else if (a == "--stage-oracle") stage_oracle = true;
    else if (a == "--bone-gamma") {
      p.windows = tissue_presets("bone,soft");
      for (TissueWindow& w : p.windows)
        if (w.name == "bone") w.window.gamma = std::atof(next().c_str());
    } else if (a == "--coarse") p.sizing_coarse_mm = std::atof(next().c_str());
    else if (a == "--no-mixed") p.segment.mixed_unclassified = false;
    else if (a == "--no-edge-tets") p.segment.edge_tets_unclassified = false;
    else if (a == "--no-midlevel") p.edge_midlevel = false;
    else if (a == "--slivers-before") p.slivers_after_segmentation = false;
    else if (a == "--min-region-volume") p.segment.min_region_mm3 = std::atof(next().c_str());
    else if (a == "--std-feature") p.segment.classify.use_std = true;
    else {
      std::fprintf(stderr, "bench_segment: unknown argument %s\n", a.c_str());
      return 2;
    }
  }
  set_quiet(true);
  std::vector<Variant> vs = all_variants();
  if (quick) vs.resize(1);
  if (!variants.empty()) {
    std::vector<Variant> keep;
    std::stringstream ss(variants);
    std::string name;
    while (std::getline(ss, name, ','))
      for (const Variant& v : all_variants())
        if (v.name == name) keep.push_back(v);
    vs = keep;
  }
  std::printf("bench_segment: mesh segmentation on head phantom variants (cut rho %g%s)\n", p.segment.classify.rho,
              p.segment.classify.use_std ? ", (mean, std) features" : "");
  std::printf("%-8s %3s %6s %-9s %7s %7s %7s %8s %6s %8s\n", "variant", "K", "lambda", "method", "F air", "F soft",
              "F bone", "regions", "tets", "seconds");
  for (const Variant& v : vs) {
    const double t0 = bench::now_seconds();
    HeadPhantom h = make_head_phantom(v.phantom);
    InputStage in;
    in.truth = convert_volume<std::int32_t>(h.labels);
    in.truth_is_head = true;
    const Volume<std::int32_t>& truth = in.truth;
    const FilterStage filtered = filter_stage(h.hu, p);
    const FeatureStage features = feature_stage(filtered.filtered, p);
    const SizingStage sizing = sizing_stage(features.edges.edges, p);
    const InitialMeshStage initial = initial_mesh_stage(sizing, features, p);
    // As vseg run: with slivers_after_segmentation the sliver removal follows each classification.
    const bool later = p.slivers_after_segmentation;
    const AdaptedMeshStage adapted = adapted_mesh_stage(initial, sizing, features, p, !later);
    const double mesh_s = bench::now_seconds() - t0;
    std::printf("%-8s stages (s):", v.name.c_str());
    const Json stages = stage_seconds();  // kept alive: members() refers into it
    for (const auto& [name, sec] : stages.members()) std::printf(" %s %.2f;", name.c_str(), sec.as_number());
    std::printf("\n");
    clear_stage_log();
    if (stage_oracle) {
      const Volume<std::int32_t> tt = head_truth_tissues(truth);
      const KdTree etree(features.edges.position);
      auto oracle = [&](const char* name, const TetMesh& tm) {
        const TetVoxels tv = rasterize(tm, tt.grid());
        const TetLabels ml = majority_labels(tv, tt, tm);
        const Json sc = tissue_scores(labels_to_volume(ml.label, tv, tt.grid(), 0), tt);
        RegionSurfaceOptions ro;
        ro.labels = {kTissueBone};
        std::vector<RegionSurface> rs = region_surfaces(tm, tet_adjacency(tm), ml.label, ro);
        std::vector<double> d;
        for (std::size_t q = 0; q < rs[0].mesh.num_points(); ++q) {
          const Neighbor nb = etree.nearest(rs[0].mesh.points[q]);
          d.push_back(std::fabs(dot(rs[0].mesh.points[q] - features.edges.position[nb.id], features.edges.normal[nb.id])));
        }
        std::sort(d.begin(), d.end());
        std::size_t within = 0;
        for (double x : d) within += x <= 0.25 * h.hu.spacing.x;
        for (const Json& r : sc.items())
          std::printf("    %s precision %.4f recall %.4f\n", r.at("tissue").as_string().c_str(), r.at("precision").as_number(), r.at("recall").as_number());
        {
          const double bins[] = {0.05, 0.25, 0.5, 1, 2, 1e300};
          std::size_t cnt[6] = {0, 0, 0, 0, 0, 0};
          for (std::size_t q = 0; q < tm.num_points(); ++q) {
            const Neighbor nb = etree.nearest(tm.points[q]);
            const double dv = std::fabs(dot(tm.points[q] - features.edges.position[nb.id], features.edges.normal[nb.id])) / h.hu.spacing.x;
            int b = 0;
            while (dv > bins[b]) ++b;
            ++cnt[b];
          }
          std::printf("    vertices by distance to the nearest edge point (voxels): <=.05 %zu, <=.25 %zu, <=.5 %zu, <=1 %zu, <=2 %zu, >2 %zu\n",
                      cnt[0], cnt[1], cnt[2], cnt[3], cnt[4], cnt[5]);
        }
        std::printf("  stage %-10s %7zu vertices %8zu tets: oracle F soft %.4f bone %.4f; bone surface %zu vertices, "
                    "median %.2f mm from edge planes, %.1f%% within 1/4 voxel\n",
                    name, tm.num_points(), tm.num_tets(), f_of(sc, "soft"), f_of(sc, "bone"), d.size(),
                    d.empty() ? 0.0 : d[d.size() / 2], d.empty() ? 0.0 : 100.0 * double(within) / double(d.size()));
      };
      oracle("initial", initial.tri.to_tet_mesh());  // the Delaunay of the candidate points
      oracle("adapted", adapted.adapt.tri.to_tet_mesh());
      oracle("improved", adapted.mesh);
      std::printf("  voxel spacing %.3f mm, dims %lld %lld %lld, edge points %zu\n", h.hu.spacing.x, (long long)h.hu.dims[0],
                  (long long)h.hu.dims[1], (long long)h.hu.dims[2], features.edges.position.size());
    }
    {
      // The mesh's own limit: every tet given the tissue most of its voxels have in the truth.
      const Volume<std::int32_t> tt = head_truth_tissues(truth);
      const TetVoxels tv = rasterize(adapted.mesh, tt.grid());
      const TetLabels ml = majority_labels(tv, tt, adapted.mesh);
      const Json sc = tissue_scores(labels_to_volume(ml.label, tv, tt.grid(), 0), tt);
      if (!oracle_stl.empty()) {
        // The bone surface of the oracle labelling: what the mesh can show at best.
        RegionSurfaceOptions ro;
        ro.labels = {kTissueBone};
        std::vector<RegionSurface> rs = region_surfaces(adapted.mesh, tet_adjacency(adapted.mesh), ml.label, ro);
        write_tri_mesh(oracle_stl, rs[0].mesh);
        // How far its vertices are from the image edges (Canny's sub-voxel points): a surface
        // through edge points has them all at ~0.
        const KdTree edges(features.edges.position);
        std::vector<double> d;
        for (std::size_t q = 0; q < rs[0].mesh.num_points(); ++q) d.push_back(std::sqrt(edges.nearest(rs[0].mesh.points[q]).d2));
        std::sort(d.begin(), d.end());
        const double vox = h.hu.spacing.x;
        std::size_t within = 0;
        for (double x : d) within += x <= 0.25 * vox;
        std::printf("  oracle bone surface: %zu vertices; distance to the nearest edge point: median %.2f mm, 90th %.2f mm, "
                    "max %.2f mm; within a quarter voxel: %.1f%%\n",
                    d.size(), d[d.size() / 2], d[d.size() * 9 / 10], d.back(), 100.0 * double(within) / double(d.size()));
      }
      if (oracle_only) {
        // Where the mesh loses bone: minority voxels of mixed tets, by tet size.
        const double bins[] = {8, 32, 128, 512, 1e18};
        double lost[5] = {0, 0, 0, 0, 0}, tets[5] = {0, 0, 0, 0, 0}, bone_total = 0;
        for (std::size_t t = 0; t < tv.num_tets(); ++t) {
          std::size_t nb = 0, n = tv.count(t);
          for (std::uint64_t a = tv.begin[t]; a < tv.begin[t + 1]; ++a) nb += tt.data[tv.voxel[a]] == 2;
          bone_total += double(nb);
          const std::size_t minority = std::min(nb, n - nb);
          if (minority == 0) continue;
          int b = 0;
          while (double(n) > bins[b]) ++b;
          lost[b] += double(minority);
          tets[b] += 1;
        }
        std::printf("  bone voxels %g; minority voxels of mixed tets by tet voxel count:", bone_total);
        for (int b = 0; b < 5; ++b) std::printf(" <=%g: %g vox in %g tets;", bins[b], lost[b], tets[b]);
        std::printf("\n");
      }
      std::printf("%-8s %3s %6s %-9s %7.4f %7.4f %7.4f %8s %6zu %8s   (each tet its majority truth tissue)\n",
                  v.name.c_str(), "-", "-", "oracle", f_of(sc, "air"), f_of(sc, "soft"), f_of(sc, "bone"), "-",
                  adapted.mesh.num_tets(), "-");
    }
    std::printf("%-8s mesh: %zu vertices, %zu tets, L_min %g mm, K %g, T_avg %g mm, max_vertices %llu\n", v.name.c_str(),
                adapted.mesh.num_points(), adapted.mesh.num_tets(), p.L_min, p.K, p.T_avg, (unsigned long long)p.max_vertices);
    if (oracle_only) continue;
    for (double K : classes) {
      p.segment.classify.classes = int(K);
      const VoxelFcmStage fcm = voxel_fcm_stage(filtered.filtered, in, p);
      for (TetMethod m : {TetMethod::fcm, TetMethod::gmm, TetMethod::maxflow})
        for (double lambda : m == TetMethod::maxflow ? lambdas : std::vector<double>{0.0}) {
          PipelineParams q = p;
          q.segment.classify.method = m;
          q.segment.classify.lambda = lambda;
          const double s0 = bench::now_seconds();
          SegmentationStage seg = segmentation_stage(adapted, filtered.filtered, in, q, &features.edges.edges);
          const double s = bench::now_seconds() - s0;
          const Json classified_scores = seg.scores;
          const bool verbose = std::getenv("VSEG_BENCH_VERBOSE") != nullptr;
          // The breakdown below is of the classified mesh (before a later sliver removal).
          if (verbose) {
            const TetClassification& c = seg.seg.classes;
            for (std::size_t k = 0; k < c.class_mean.size(); ++k)
              std::printf("    class %zu: mean %.1f sigma %.1f weight %.4f\n", k, c.class_mean[k],
                          k < c.class_sigma.size() ? c.class_sigma[k] : 0.0, k < c.class_weight.size() ? c.class_weight[k] : 0.0);
            {
              // Where the bone errors are: wrong voxels by the kind of their tet.
              const Volume<std::int32_t> tt = head_truth_tissues(truth);
              const TetVoxels tv = rasterize(adapted.mesh, tt.grid());
              const char* kinds[] = {"pure", "mixed", "small"};
              double fp[3] = {0, 0, 0}, fn[3] = {0, 0, 0}, vox[3] = {0, 0, 0};
              double fpm[8] = {0}, fnm[8] = {0};
              for (std::size_t t = 0; t < tv.num_tets(); ++t) {
                const int k = seg.seg.features.small[t] ? 2 : c.mixed[t] ? 1 : 0;
                const bool bone = seg.seg.tet_tissue[t] == 2;
                int mb = int(std::clamp(seg.seg.features.mean[t] / 250.0, 0.0, 7.0));
                for (std::uint64_t a = tv.begin[t]; a < tv.begin[t + 1]; ++a) {
                  const bool tb = tt.data[tv.voxel[a]] == 2;
                  vox[k] += 1;
                  if (bone && !tb) fp[k] += 1, fpm[mb] += 1;
                  if (!bone && tb) fn[k] += 1, fnm[mb] += 1;
                }
              }
              for (int k = 0; k < 3; ++k)
                std::printf("    %s tets: %.0f voxels, bone FP %.0f FN %.0f\n", kinds[k], vox[k], fp[k], fn[k]);
              std::printf("    bone FP / FN by tet mean (250 HU bins):");
              for (int b = 0; b < 8; ++b) std::printf(" [%d] %.0f/%.0f", b * 250, fpm[b], fnm[b]);
              std::printf("\n");
            }
            const MergeResult& mr = seg.seg.regions;
            for (std::size_t r = 0; r < mr.num_regions(); ++r)
              if (mr.voxels[r] > 2000)
                std::printf("    region %zu: mean %.1f std %.1f voxels %.0f class %d tissue %d\n", r, mr.mean[r],
                            std::sqrt(mr.variance[r]), mr.voxels[r], mr.majority_class[r], seg.seg.region_tissue[r]);
          }
          std::size_t tets = adapted.mesh.num_tets();
          double s_slivers = 0;
          if (later) {
            AdaptedMeshStage a2 = adapted;
            const double s1 = bench::now_seconds();
            remove_slivers_keeping_segmentation(a2, seg, h.hu.grid(), in, q);
            s_slivers = bench::now_seconds() - s1;
            tets = a2.mesh.num_tets();
            const double n = double(std::max<std::size_t>(1, a2.min_dihedral.count));
            std::printf("    sliver removal (tissue interfaces kept) %.2f s: %zu vertices, %zu tets, min dihedral %.2f deg, "
                        "%.3f%% >= 30 deg; F soft / bone of the classified mesh %.4f / %.4f; relabel: %zu tets hold "
                        "several tissues (%zu voxels outside their majority)\n",
                        s_slivers, a2.mesh.num_points(), a2.mesh.num_tets(), a2.min_dihedral.min,
                        100.0 * (1.0 - double(a2.min_dihedral.below[2]) / n), f_of(classified_scores, "soft"),
                        f_of(classified_scores, "bone"), seg.seg.relabel_mixed_tets, seg.seg.relabel_minority_voxels);
          }
          std::printf("%-8s %3d %6.2f %-9s %7.4f %7.4f %7.4f %8zu %6zu %8.2f\n", v.name.c_str(), int(K), lambda,
                      tet_method_name(m), f_of(seg.scores, "air"), f_of(seg.scores, "soft"), f_of(seg.scores, "bone"),
                      seg.seg.regions.num_regions(), tets, s + s_slivers);
          std::fflush(stdout);
        }
      std::printf("%-8s %3d %6s %-9s %7.4f %7.4f %7.4f %8s %6s %8s   (mesh built in %.1f s)\n", v.name.c_str(), int(K),
                  "-", "voxel-fcm", f_of(fcm.tissue_scores, "air"), f_of(fcm.tissue_scores, "soft"),
                  f_of(fcm.tissue_scores, "bone"), "-", "-", "-", mesh_s);
    }
    std::fflush(stdout);
  }
  return 0;
}
