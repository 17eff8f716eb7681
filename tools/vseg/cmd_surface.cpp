// Baseline surface commands (the thesis's MC + smoothing + decimation pipeline, §6.1):
//   vseg surface mc IN --iso V -o OUT [--smooth taubin|hc|none] [--iterations N] [--faces N]
//   vseg decimate IN --faces N -o OUT
#include <cstdio>

#include "cli.hpp"
#include "finite_values.hpp"
#include "cli_mesh.hpp"
#include "core/error.hpp"
#include "core/report.hpp"
#include "io/mesh_io.hpp"
#include "io/volume_io.hpp"
#include "surface/decimate.hpp"
#include "surface/marching_cubes.hpp"
#include "surface/mesh_topology.hpp"
#include "surface/smoothing.hpp"

namespace vseg {
namespace {

const TaubinParams kTaubin{};
const HcParams kHc{};

// iters < 0: the method's default.
void smooth(TriMesh& m, const std::string& how, long long iters, double lambda, double mu) {
  if (how == "none") return;
  StageTimer t("smooth " + how);
  if (how == "taubin") {
    TaubinParams p;
    p.steps = int(iters < 0 ? kTaubin.steps : iters);
    p.lambda = lambda;
    p.mu = mu;
    taubin_smooth(m, p);
  } else {
    HcParams p;
    p.iterations = int(iters < 0 ? kHc.iterations : iters);
    hc_smooth(m, p);
  }
}

void decimate(TriMesh& m, long long faces) {
  if (faces <= 0) return;
  StageTimer t("decimate");
  DecimateParams p;
  p.target_faces = std::size_t(faces);
  DecimateStats st;
  decimate_qem(m, p, &st);
}

void report(const TriMesh& m, const std::string& out) {
  TopologyReport t = analyze_topology(m);
  std::printf("wrote %s: %zu vertices, %zu faces, %s, %zu component(s)\n", out.c_str(), m.num_points(), m.num_faces(),
              t.closed_manifold() ? "closed 2-manifold" : "not closed/manifold", t.components);
}

int run_surface(cli::Args& a) {
  std::string verb = a.positional("mc");
  if (verb != "mc") throw Error("unknown method '" + verb + "' (mc)");
  std::string in = a.positional("IN");
  const double isov = a.take_double("--iso");
  const std::string out = a.take_string("--output");
  const std::string how = a.take_string("--smooth");
  const long long iters = a.take_int("--iterations", -1);
  const double lambda = a.take_double("--lambda"), mu = a.take_double("--mu");
  const long long faces = a.take_int("--faces");
  a.finish();
  if (how != "taubin" && how != "hc" && how != "none") throw Error("unknown --smooth '" + how + "' (taubin, hc or none)");
  if (faces < 0) throw Error("--faces must be >= 0");
  if (!is_tri_mesh_path(out)) fail(out, "unsupported surface output format");
  Volume<float> vol;
  {
    StageTimer t("read");
    vol = cli::read_stage_volume(in);
  }
  TriMesh m;
  {
    StageTimer t("marching cubes");
    m = marching_cubes_closed(vol, float(isov));
  }
  smooth(m, how, iters, lambda, mu);
  decimate(m, faces);
  cli::require_finite_points(m.points, in, "the surface");
  write_tri_mesh(out, m);
  report(m, out);
  return 0;
}

int run_decimate(cli::Args& a) {
  std::string in = a.positional("IN");
  const long long faces = a.take_int("--faces");
  const std::string out = a.take_string("--output");
  a.finish();
  if (faces <= 0) throw Error("--faces must be > 0");
  if (!is_tri_mesh_path(out)) fail(out, "unsupported surface output format");
  TriMesh m = read_tri_mesh(in);
  cli::require_finite_measures(in, m);
  decimate(m, faces);
  cli::require_finite_points(m.points, in, "the surface");
  write_tri_mesh(out, m);
  report(m, out);
  return 0;
}

cli::Registrar reg_surface{{
    .name = "surface",
    .stage = cli::Stage::baselines,
    .rank = 1,
    .usage = "mc IN",
    .summary = "iso-surface by marching cubes, optional Taubin/HC smoothing and QEM decimation (§6.1)",
    .options =
        {
            cli::required("--iso", "V", "iso-value, in the volume's intensity units"),
            cli::required("-o, --output", "FILE", "the triangle mesh (.stl .ply .off .obj .vtu .vtk ...)"),
            cli::option("--smooth", "taubin|hc|none", "none", "smoothing after marching cubes"),
            cli::described("--iterations", "N",
                           "taubin " + cli::num(kTaubin.steps) + ", hc " + cli::num(kHc.iterations),
                           "smoothing iterations (taubin: one lambda and one mu pass each)"),
            cli::option("--lambda", "L", cli::num(kTaubin.lambda), "taubin: shrinking step factor"),
            cli::option("--mu", "M", cli::num(kTaubin.mu), "taubin: inflating step factor (negative)"),
            cli::option("--faces", "N", "0", "decimate to N faces by quadric edge collapse (0 = no decimation)"),
        },
    .run = run_surface,
}};
cli::Registrar reg_decimate{{
    .name = "decimate",
    .stage = cli::Stage::baselines,
    .rank = 2,
    .usage = "IN",
    .summary = "quadric edge-collapse decimation of a triangle mesh to N faces (topology kept), §6.1",
    .options =
        {
            cli::required("--faces", "N", "target face count"),
            cli::required("-o, --output", "FILE", "the decimated mesh"),
        },
    .run = run_decimate,
}};

}  // namespace
}  // namespace vseg
