// Part 6.3b of the experiment: CT segmentation (thesis Fig. 6.8).
//
// Head phantom variants (volume/phantom_head.hpp; 176^3, --quick 64^3 and one variant):
// noise 10 / 20 / 40 HU with the default skull, and a thinner and a thicker skull at the
// temporal squamae (min_skull_thickness_vox 1.0 and 3.0 instead of 1.5) at 20 HU. Each is
// written as a CT volume and segmented by `vseg run CT --method fcm|gmm|maxflow` (tets);
// the run's voxel FCM baseline (fcm_labels.nii.gz, classes named by their centre's HU as
// the pipeline names regions) is the fourth column. Scores: F of tissues.nii.gz against the
// phantom's labels grouped into air / soft / bone.
// Real CT: data/Cranium.inv3 by `vseg run` (max-flow) against an HU-threshold reference
// (< -400 air, <= 300 soft, > 300 bone on the raw CT): agreement with a threshold, not a
// ground truth.
#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <limits>

#include "core/error.hpp"
#include "experiment.hpp"
#include "io/mesh_io.hpp"
#include "io/volume_io.hpp"
#include "volume/label_metrics.hpp"
#include "volume/phantom_head.hpp"
#include "vseg/stages.hpp"

namespace vseg::experiment {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

struct Variant {
  std::string name;
  double noise, skull_vox;
};

struct Scores {
  double f[3] = {kNaN, kNaN, kNaN};  // air, soft, bone
};

Scores score(const Volume<std::int32_t>& ours, const Volume<std::int32_t>& ref) {
  Scores s;
  for (const LabelScore& x : label_scores(ours, ref))
    if (x.label >= 0 && x.label <= 2) s.f[x.label] = x.f_measure;
  return s;
}

// The voxel FCM baseline's classes named by their centre's HU (the pipeline's rule).
Volume<std::int32_t> fcm_tissues(const std::string& dir) {
  const Json rep = read_json(dir + "/report.json");
  const Json& centres = rep.at("baseline_voxel_fcm").at("centres");
  const double air = rep.at("parameters").at("segmentation").contains("air_below_hu")
                         ? rep.at("parameters").at("segmentation").at("air_below_hu").as_number()
                         : -400;
  const double bone = rep.at("parameters").at("segmentation").contains("bone_above_hu")
                          ? rep.at("parameters").at("segmentation").at("bone_above_hu").as_number()
                          : 300;
  Volume<std::int32_t> l = convert_volume<std::int32_t>(read_volume(dir + "/fcm_labels.nii.gz"));
  for (std::int32_t& v : l.data) {
    if (v < 1 || std::size_t(v) > centres.size()) throw Error(dir + "/fcm_labels.nii.gz: label out of range");
    const double c = centres[std::size_t(v - 1)].as_number();
    v = c < air ? 0 : c <= bone ? 1 : 2;
  }
  return l;
}

}  // namespace

Section run_ct_part(Context& c) {
  Section sec;
  report::Document& d = sec.doc;
  std::vector<Variant> variants = {{"noise 20 HU", 20, 1.5}};
  if (!c.quick) {
    variants = {{"noise 10 HU", 10, 1.5}, {"noise 20 HU", 20, 1.5}, {"noise 40 HU", 40, 1.5},
                {"thin skull (1.0 vox)", 20, 1.0}, {"thick skull (3.0 vox)", 20, 3.0}};
  }
  const char* methods[3] = {"fcm", "gmm", "maxflow"};
  const char* method_names[4] = {"FCM (tets)", "GMM+EM (tets)", "max-flow (tets)", "voxel FCM"};
  const std::string work = c.path("work/ct");
  make_dirs(work);
  report::Table t{{"variant", "method", "F air", "F soft", "F bone", "vseg run s"}, {}};
  std::vector<std::vector<double>> soft(4), bone(4);  // [method][variant]
  std::vector<std::string> cats;
  // The phantoms are made here, one after the other; the 3 runs of each variant and the
  // Cranium's run are independent tasks on the job pool.
  std::vector<Volume<std::int32_t>> refs;
  for (std::size_t vi = 0; vi < variants.size(); ++vi) {
    const Variant& v = variants[vi];
    HeadPhantomParams hp;
    if (c.quick) hp.dims = {64, 64, 64};
    hp.noise_sigma_hu = v.noise;
    hp.min_skull_thickness_vox = v.skull_vox;
    hp.seed = c.seed;
    const HeadPhantom ph = make_head_phantom(hp);
    const std::string vdir = work + "/v" + std::to_string(vi);
    make_dirs(vdir);
    Volume<std::int16_t> hu(ph.hu.grid());
    for (std::size_t i = 0; i < hu.data.size(); ++i)
      hu.data[i] = std::int16_t(std::lround(std::clamp(double(ph.hu.data[i]), -32768.0, 32767.0)));
    write_volume(vdir + "/ct.nii.gz", hu);
    refs.push_back(head_truth_tissues(convert_volume<std::int32_t>(ph.labels)));
    cats.push_back(v.name);
  }
  struct RunResult {
    Scores s, fcm;  // fcm: the voxel FCM baseline (of the FCM run)
    double wall = 0;
  };
  std::vector<RunResult> results(3 * variants.size());
  std::vector<std::function<void()>> tasks;
  std::vector<double> cost;
  for (std::size_t vi = 0; vi < variants.size(); ++vi)
    for (int m = 0; m < 3; ++m) {
      tasks.push_back([&, vi, m] {
        const std::string vdir = work + "/v" + std::to_string(vi);
        const std::string dir = vdir + "/" + methods[m];
        RunResult& r = results[3 * vi + std::size_t(m)];
        r.wall = c.vseg_run("ct", "ct/run_v" + std::to_string(vi) + "_" + methods[m],
                            {"run", vdir + "/ct.nii.gz", "-o", dir, "--method", methods[m], "--no-volumes", "--seed",
                             std::to_string(c.seed), "-q"},
                            dir + "/report.json");
        r.s = score(convert_volume<std::int32_t>(read_volume(dir + "/tissues.nii.gz")), refs[vi]);
        if (m == 0) r.fcm = score(fcm_tissues(dir), refs[vi]);
      });
      cost.push_back(c.quick ? 3.0 : 15.0);  // rough CPU seconds
    }
  // real CT against an HU threshold
  const std::string cranium = c.source + "/data/Cranium.inv3";
  const std::string cranium_dir = work + "/cranium";
  const bool have_cranium = file_exists(cranium);
  Scores cr_ours, cr_fcm;
  double cr_wall = 0;
  std::array<std::int64_t, 3> cr_dims{0, 0, 0};
  if (have_cranium) {
    tasks.push_back([&] {
      cr_wall = c.vseg_run("ct", "ct/run_cranium",
                           {"run", cranium, "-o", cranium_dir, "--no-volumes", "--seed", std::to_string(c.seed), "-q"},
                           cranium_dir + "/report.json");
      const Volume<float> raw = convert_volume<float>(read_volume(cranium));
      Volume<std::int32_t> ref(raw.grid());
      for (std::size_t i = 0; i < ref.data.size(); ++i)
        ref.data[i] = raw.data[i] < -400 ? 0 : raw.data[i] <= 300 ? 1 : 2;
      cr_ours = score(convert_volume<std::int32_t>(read_volume(cranium_dir + "/tissues.nii.gz")), ref);
      cr_fcm = score(fcm_tissues(cranium_dir), ref);
      cr_dims = {raw.nx(), raw.ny(), raw.nz()};
    });
    cost.push_back(20.0);
  }
  c.map(tasks, cost);
  for (std::size_t vi = 0; vi < variants.size(); ++vi)
    for (int m = 0; m < 3; ++m) {
      const RunResult& r = results[3 * vi + std::size_t(m)];
      const std::string& vn = variants[vi].name;
      t.rows.push_back({vn, method_names[m], num(r.s.f[0], 4), num(r.s.f[1], 4), num(r.s.f[2], 4), num(r.wall, 1)});
      soft[std::size_t(m)].push_back(r.s.f[1]), bone[std::size_t(m)].push_back(r.s.f[2]);
      if (m == 0) {
        t.rows.push_back({vn, method_names[3], num(r.fcm.f[0], 4), num(r.fcm.f[1], 4), num(r.fcm.f[2], 4), "-"});
        soft[3].push_back(r.fcm.f[1]), bone[3].push_back(r.fcm.f[2]);
      }
    }
  write_table(c, "ct_phantom_f", t);

  d.heading(2, "6.3 Segmentation of CT data");
  d.paragraph("The CT head phantom (" + std::string(c.quick ? "64^3" : "176^3") +
              ", PSF 0.6 mm) in the variants below, each segmented three times by `vseg run CT --method fcm|gmm|maxflow` "
              "(6 classes, merging, tissues by mean HU); the voxel FCM baseline is the same run's `fcm_labels.nii.gz` with its "
              "classes named by their centre's HU. F against the phantom's labels grouped into air / soft tissue / bone.");
  for (int tissue = 0; tissue < 2; ++tissue) {
    report::BarChart b;
    b.title = std::string(tissue == 0 ? "soft tissue" : "bone") + ": F per method and phantom variant";
    b.categories = cats;
    b.series_labels = {method_names[0], method_names[1], method_names[2], method_names[3]};
    b.values = tissue == 0 ? soft : bone;
    b.y.label = "F-measure";
    double lo = 1;
    for (const auto& row : b.values)
      for (double x : row)
        if (std::isfinite(x)) lo = std::min(lo, x);
    b.y.lo = std::max(0.0, std::floor((lo - 0.02) * 50) / 50), b.y.hi = 1.0;
    b.width = 760;
    b.bands.push_back({"inter-expert 0.92-0.96", 0.92, 0.96, "#f2a0a0"});
    write_svg(c, tissue == 0 ? "fig6_8_f_soft" : "fig6_8_f_bone", report::bar_chart_svg(b));
  }
  d.figure_row({"fig6_8_f_soft.svg", "fig6_8_f_bone.svg"},
               "Fig. 6.8: F per tissue of the three tet classifications and the voxel FCM baseline, per phantom variant "
               "(y axis cut below; the band is Tab. 6.1's inter-expert range).", 530);
  d.table(t, "F per tissue, variant and method: ", "ct_phantom_f.csv");

  if (have_cranium) {
    const std::string& dir = cranium_dir;
    const double wall = cr_wall;
    report::Table ct{{"Cranium.inv3", "F air", "F soft", "F bone", "vseg run s"},
                     {{"max-flow (tets) vs HU threshold", num(cr_ours.f[0], 4), num(cr_ours.f[1], 4), num(cr_ours.f[2], 4), num(wall, 1)},
                      {"voxel FCM vs HU threshold", num(cr_fcm.f[0], 4), num(cr_fcm.f[1], 4), num(cr_fcm.f[2], 4), "-"}}};
    write_table(c, "ct_cranium_vs_threshold", ct);
    d.paragraph("**Real CT** (`data/Cranium.inv3`, " + std::to_string(cr_dims[0]) + " x " + std::to_string(cr_dims[1]) + " x " +
                std::to_string(cr_dims[2]) +
                "): there is no ground truth. The reference below is a plain HU threshold of the raw CT (< -400 air, "
                "<= 300 soft, > 300 bone): the F-measures are **agreement with a threshold, not accuracy**.");
    d.table(ct, "", "ct_cranium_vs_threshold.csv");
    if (file_exists(dir + "/bone.stl")) {
      const TriMesh bone_s = read_tri_mesh(dir + "/bone.stl");
      RenderOptions o;
      o.width = 560, o.height = 480;
      o.view = view_preset("anterior");
      o.threads = c.threads;
      write_png_image(c.path("ct_cranium_bone.png"), render_mesh(bone_s, o, Rgb{0.93, 0.89, 0.80}));
      d.figure("ct_cranium_bone.png", "The bone surface of `vseg run data/Cranium.inv3` (" + std::to_string(bone_s.num_faces()) +
                                          " faces), from anterior.", 420);
    }
  } else {
    c.notes.push_back("6.3 CT: Cranium.inv3 was skipped: " + cranium + " is missing (tools/get_sample_data fetches it)");
  }

  // claims
  auto mean_of = [](const std::vector<double>& v) {
    double s = 0;
    int n = 0;
    for (double x : v)
      if (std::isfinite(x)) s += x, ++n;
    return n ? s / n : kNaN;
  };
  {
    const double mf = mean_of(soft[2]), vf = mean_of(soft[3]);
    Claim cl;
    cl.claim = "soft tissue from the tets as good as voxel FCM (Fig. 6.8)";
    cl.thesis = "every clustering separates soft tissue; VSeg as precise as voxel FCM";
    cl.ours = "soft F over " + std::to_string(variants.size()) + " phantom variant(s): max-flow " + num(mf, 3) + ", GMM " +
              num(mean_of(soft[1]), 3) + ", FCM " + num(mean_of(soft[0]), 3) + ", voxel FCM " + num(vf, 3);
    cl.verdict = !std::isfinite(mf) ? "not measured"
                 : mf >= vf + 0.005  ? "beaten"
                 : mf >= vf - 0.01   ? "reproduced"
                                     : "not reproduced (" + num(vf - mf, 3) + " below voxel FCM)";
    c.claims.push_back(cl);
  }
  {
    const double mb = mean_of(bone[2]), gb = mean_of(bone[1]), fb = mean_of(bone[0]), vb = mean_of(bone[3]);
    Claim cl;
    cl.claim = "bone only reasonable with max-flow (Fig. 6.8)";
    cl.thesis = "bone F drops on the harder data set; only min-cut/max-flow gives reasonable results";
    cl.ours = "bone F: max-flow " + num(mb, 3) + ", GMM " + num(gb, 3) + ", FCM " + num(fb, 3) + ", voxel FCM " + num(vb, 3);
    cl.verdict = !std::isfinite(mb) ? "not measured"
                 : mb > std::max(gb, fb) + 0.01
                     ? "reproduced"
                     : "not reproduced (the three tet classifications are within " +
                           num(std::max({mb, gb, fb}) - std::min({mb, gb, fb}), 3) + " of each other)";
    c.claims.push_back(cl);
  }
  return sec;
}

}  // namespace vseg::experiment
