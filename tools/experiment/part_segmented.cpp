// Part 6.3a of the experiment: meshing already segmented data (thesis Fig. 6.6, 6.7).
//
// Input: the head phantom's tissue labels (volume/phantom_head.hpp; 176^3 at ~1.25 mm, --quick
// 64^3 at ~3.4 mm), written as a label image. For each L_min: `vseg mesh LABELS --labels
// --L_min X` (the labelled mode: label interfaces as edges, tets labelled by majority),
// its rasterised labels (<stem>_labels.nii.gz) scored against the input: F per label, and F
// of soft tissue and bone with the labels grouped into tissues as the pipeline groups the
// phantom's (head_truth_tissues: air + sinus / cortical + diploe / the rest), the grouping of the thesis's
// inter-expert table (Tab. 6.1: soft and hard tissue, 0.92-0.96).
// Fig. 6.7: the true surface of the small structures (CSF, sinus air) coloured by its distance to
// the meshed label's surface, at the smallest and the largest L_min.
#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>

#include "core/error.hpp"
#include "experiment.hpp"
#include "io/mesh_io.hpp"
#include "io/volume_io.hpp"
#include "surface/marching_cubes.hpp"
#include "surface/surface_distance.hpp"
#include "volume/label_metrics.hpp"
#include "volume/phantom_head.hpp"
#include "vseg/stages.hpp"

namespace vseg::experiment {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

double f_of(const std::vector<LabelScore>& s, int label) {
  for (const LabelScore& x : s)
    if (x.label == label) return x.f_measure;
  return kNaN;
}

TriMesh indicator_surface(const Volume<std::int32_t>& labels, int label) {
  Volume<float> v(labels.grid());
  for (std::size_t i = 0; i < v.data.size(); ++i) v.data[i] = labels.data[i] == label ? 1.0f : 0.0f;
  return marching_cubes_closed(v, 0.5f);
}

}  // namespace

Section run_segmented_part(Context& c) {
  Section sec;
  report::Document& d = sec.doc;
  HeadPhantomParams hp;
  if (c.quick) hp.dims = {64, 64, 64};
  hp.noise_sigma_hu = 0, hp.blur_sigma_mm = 0;  // the labels are what is meshed
  const HeadPhantom ph = make_head_phantom(hp);
  const Volume<std::int32_t> truth = convert_volume<std::int32_t>(ph.labels);
  const Volume<std::int32_t> truth_t = head_truth_tissues(truth);
  const std::string work = c.path("work/segmented");
  make_dirs(work);
  const std::string labels_path = work + "/head_labels.nii.gz";
  write_volume(labels_path, ph.labels);
  const Grid& g = truth.grid();
  const double voxel = g.spacing.x;
  const std::vector<double> lmins =
      c.quick ? std::vector<double>{1.5, 3, 6} : std::vector<double>{0.75, 1.0, 1.5, 2.0, 3.0, 4.0, 6.0};

  report::Table per_label{{"L_min (mm)", "label", "name", "voxels", "precision", "recall", "F"}, {}};
  report::Table summary{{"L_min (mm)", "vertices", "tets", "F soft tissue", "F bone", "mean F of the 8 labels",
                         "voxel-weighted F", "worst label", "run s"},
                        {}};
  report::Series s_soft{"soft tissue", {}, {}}, s_bone{"bone", {}, {}}, s_mean{"mean of the 8 labels", {}, {}},
      s_worst{"worst label", {}, {}};
  s_worst.dashed = true;
  std::vector<std::string> kept_dirs;  // smallest and largest L_min
  double f_soft_15 = kNaN, f_bone_15 = kNaN, l_15 = kNaN;
  // one task per L_min (independent runs), merged in L_min order
  struct LResult {
    std::vector<std::vector<std::string>> per_label;
    std::vector<std::string> summary;
    double fs = kNaN, fb = kNaN, fm = kNaN, worst = 1;
  };
  std::vector<LResult> results(lmins.size());
  auto dir_of = [&](double L) {
    char tag[32];
    std::snprintf(tag, sizeof tag, "L%g", L);
    return std::string(tag);
  };
  std::vector<std::function<void()>> tasks;
  std::vector<double> cost;
  for (std::size_t li = 0; li < lmins.size(); ++li) {
    tasks.push_back([&, li] {
      const double L = lmins[li];
      LResult& res = results[li];
      const std::string tag = dir_of(L);
      const std::string dir = work + "/" + tag;
      make_dirs(dir);
      const double wall = c.vseg_run("segmented", "segmented/mesh_" + tag,
                                     {"mesh", labels_path, "--labels", "--L_min", num(L, 3), "-o", dir + "/mesh.vtu",
                                      "--threads", std::to_string(c.threads), "-q"},
                                     dir + "/report.json");
      const Json rep = read_json(dir + "/report.json");
      auto count_of = [&](const char* key) -> std::string {  // the final mesh: after sliver removal
        for (const char* stage : {"sliver_removal", "adaptation"})
          if (const Json* q = rep.find(stage))
            if (const Json* v = q->find(key)) return num(v->as_number(), 0);
        return "-";
      };
      const Volume<std::int32_t> ras = convert_volume<std::int32_t>(read_volume(dir + "/mesh_labels.nii.gz"));
      const std::vector<LabelScore> ls = label_scores(ras, truth);
      const std::vector<LabelScore> ts = label_scores(head_truth_tissues(ras), truth_t);
      double fsum = 0, wsum = 0, wtot = 0, worst = 1;
      int n = 0;
      std::string worst_name;
      for (const LabelScore& s : ls) {
        if (s.in_b == 0) continue;
        res.per_label.push_back({num(L, 2), std::to_string(s.label), head_label_name(HeadLabel(s.label)),
                                 std::to_string(s.in_b), num(s.precision, 4), num(s.recall, 4), num(s.f_measure, 4)});
        wsum += s.f_measure * double(s.in_b), wtot += double(s.in_b);
        if (s.label == 0) continue;
        fsum += s.f_measure, ++n;
        if (s.f_measure < worst) worst = s.f_measure, worst_name = head_label_name(HeadLabel(s.label));
      }
      res.fs = f_of(ts, 1), res.fb = f_of(ts, 2), res.fm = n ? fsum / n : kNaN, res.worst = worst;
      res.summary = {num(L, 2), count_of("vertices"), count_of("tets"), num(res.fs, 4), num(res.fb, 4), num(res.fm, 4),
                     num(wtot > 0 ? wsum / wtot : kNaN, 4), worst_name + " " + num(worst, 3), num(wall, 1)};
    });
    cost.push_back(c.quick ? 2.0 : 10.0 + 1.0 / lmins[li]);  // rough CPU seconds: smaller L_min, more tets
  }
  c.map(tasks, cost);
  for (std::size_t li = 0; li < lmins.size(); ++li) {
    const double L = lmins[li];
    const LResult& res = results[li];
    per_label.rows.insert(per_label.rows.end(), res.per_label.begin(), res.per_label.end());
    summary.rows.push_back(res.summary);
    s_soft.x.push_back(L), s_soft.y.push_back(res.fs);
    s_bone.x.push_back(L), s_bone.y.push_back(res.fb);
    s_mean.x.push_back(L), s_mean.y.push_back(res.fm);
    s_worst.x.push_back(L), s_worst.y.push_back(res.worst);
    if (std::fabs(L - 1.5) < 1e-9) f_soft_15 = res.fs, f_bone_15 = res.fb, l_15 = L;
    if (L == lmins.front() || L == lmins.back()) kept_dirs.push_back(work + "/" + dir_of(L));
  }
  write_table(c, "segmented_per_label", per_label);
  write_table(c, "segmented_f_vs_lmin", summary);

  d.heading(2, "6.3 Meshing segmented data");
  d.paragraph("The head phantom's labels (" + std::to_string(g.nx()) + "^3 voxels of " + num(voxel, 2) +
              " mm, nine labels) meshed by the labelled mode, `vseg mesh LABELS --labels --L_min X`, and rasterised back "
              "(`mesh_labels.nii.gz`). F of the rasterised labels against the input: soft tissue and bone with the labels "
              "grouped as the thesis's inter-expert table groups them, and each of the eight labels other than air.");
  report::Plot p;
  p.title = "F of the meshed labels against the input, head phantom";
  p.x.label = "L_min (mm)";
  p.y.label = "F-measure";
  p.width = 720;
  p.series = {s_soft, s_bone, s_mean, s_worst};
  p.bands.push_back({"inter-expert F (Tab. 6.1): 0.92-0.96", 0.92, 0.96, "#f2a0a0"});
  write_svg(c, "fig6_6_f_vs_lmin", report::plot_svg(p));
  d.figure("fig6_6_f_vs_lmin.svg", "Fig. 6.6: F against L_min, with the inter-expert band of Tab. 6.1 (0.92-0.96).");
  d.table(summary, "F per L_min (vertices and tets of the final mesh); F of every label:", "segmented_per_label.csv");

  // Fig. 6.7: small structures' true surfaces coloured by the distance to the meshed ones
  std::vector<TriMesh> surfs;
  std::vector<std::vector<double>> scal;
  std::vector<std::string> titles;
  for (int label : {int(HeadLabel::csf), int(HeadLabel::sinus)})
    for (std::size_t k = 0; k < kept_dirs.size(); ++k) {
      TriMesh t = indicator_surface(truth, label);
      if (t.num_faces() == 0) continue;
      const std::string stl = kept_dirs[k] + "/mesh_label" + std::to_string(label) + ".stl";
      std::vector<double> dist(t.num_points(), 10.0);
      if (file_exists(stl)) {
        const TriMesh m = read_tri_mesh(stl);
        if (m.num_faces() > 0) {
          const TriangleBvh bvh(m);
          const std::int64_t nv = std::int64_t(t.num_points());
#pragma omp parallel for schedule(static) num_threads(c.threads)
          for (std::int64_t v = 0; v < nv; ++v)
            dist[std::size_t(v)] = std::sqrt(bvh.distance2(t.points[std::size_t(v)])) / voxel;
        }
      }
      surfs.push_back(std::move(t));
      scal.push_back(std::move(dist));
      titles.push_back(std::string(head_label_name(HeadLabel(label))) + ", Lmin " +
                       num(k == 0 ? lmins.front() : lmins.back(), 2) + " mm");
    }
  if (!surfs.empty()) {
    std::vector<RenderItem> items(surfs.size());
    for (std::size_t k = 0; k < surfs.size(); ++k) items[k].mesh = &surfs[k], items[k].vertex_scalars = scal[k];
    RenderOptions o;
    o.width = 360, o.height = 360;
    o.view = view_preset("superior");
    o.scalar_lo = 0, o.scalar_hi = 3;
    o.bar_label = "voxels to the meshed surface";
    o.threads = c.threads;
    write_png_image(c.path("fig6_7_small_structures.png"), render_panels(items, o, titles));
    d.figure("fig6_7_small_structures.png",
             "Fig. 6.7: the true surfaces of CSF and sinus air, from above, coloured by their distance to the meshed "
             "label's surface at the smallest and the largest L_min (yellow: 3 voxels or more, where small structures are "
             "lost; a label the mesh lost entirely is all yellow).");
  }

  Claim cl;
  cl.claim = "meshing segmented data reaches the inter-expert F (Fig. 6.6, Tab. 6.1)";
  cl.thesis = "with adequate parameters almost the inter-expert variation (0.92-0.96); F falls as the tets grow";
  const double fs0 = s_soft.y.empty() ? kNaN : s_soft.y.front(), fb0 = s_bone.y.empty() ? kNaN : s_bone.y.front();
  const double fs1 = s_soft.y.empty() ? kNaN : s_soft.y.back(), fb1 = s_bone.y.empty() ? kNaN : s_bone.y.back();
  const double fs = std::isfinite(l_15) ? f_soft_15 : fs0, fb = std::isfinite(l_15) ? f_bone_15 : fb0;
  cl.ours = "at L_min " + num(std::isfinite(l_15) ? l_15 : lmins.front(), 2) + " mm: soft " + num(fs, 3) + ", bone " +
            num(fb, 3) + "; from L_min " + num(lmins.front(), 2) + " to " + num(lmins.back(), 2) + " mm soft " + num(fs0, 3) +
            " -> " + num(fs1, 3) + ", bone " + num(fb0, 3) + " -> " + num(fb1, 3);
  const double lo = std::min(fs, fb);
  auto where = [](double f) { return f > 0.96 ? "above" : f >= 0.92 ? "in" : "below"; };
  cl.verdict = !std::isfinite(lo) ? "not measured"
               : lo > 0.96        ? "beaten (above the band)"
               : lo >= 0.92       ? "reproduced"
                                  : "not reproduced (soft " + std::string(where(fs)) + " the band, bone " + where(fb) + " it)";
  c.claims.push_back(cl);
  return sec;
}

}  // namespace vseg::experiment
