// Baseline surface commands (the thesis's MC + smoothing + decimation pipeline, §6.1):
//   vseg surface mc IN --iso V [--smooth taubin|hc] [--iters N] [--decimate FACES] -o OUT
//   vseg decimate IN --faces N -o OUT
#include <cstdio>

#include "cli.hpp"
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

void smooth(TriMesh& m, const std::string& how, long long iters, double lambda, double mu) {
  if (how.empty() || how == "none") return;
  StageTimer t("smooth " + how);
  if (how == "taubin") {
    TaubinParams p;
    p.steps = int(iters < 0 ? 10 : iters);
    p.lambda = lambda;
    p.mu = mu;
    taubin_smooth(m, p);
  } else if (how == "hc") {
    HcParams p;
    p.iterations = int(iters < 0 ? 1 : iters);
    hc_smooth(m, p);
  } else {
    throw Error("surface: unknown --smooth '" + how + "' (taubin, hc or none)");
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
  if (verb != "mc") throw Error("surface: unknown method '" + verb + "' (mc)");
  std::string in = a.positional("IN");
  auto iso = a.take("--iso");
  std::string out = a.take_or("-o", a.take_or("--output", ""));
  std::string how = a.take_or("--smooth", "");
  long long iters = a.take_int("--iters", -1);
  double lambda = a.take_double("--lambda", 0.5), mu = a.take_double("--mu", -0.53);
  long long faces = a.take_int("--decimate", 0);
  a.finish();
  if (!iso) throw Error("surface: --iso VALUE is required");
  if (out.empty()) throw Error("surface: -o OUT is required");
  if (!is_tri_mesh_path(out)) fail(out, "unsupported surface output format");
  double isov = std::stod(*iso);
  Volume<float> vol;
  {
    StageTimer t("read");
    vol = convert_volume<float>(read_volume(in));
  }
  TriMesh m;
  {
    StageTimer t("marching cubes");
    m = marching_cubes_closed(vol, float(isov));
  }
  smooth(m, how, iters, lambda, mu);
  decimate(m, faces);
  write_tri_mesh(out, m);
  report(m, out);
  return 0;
}

int run_decimate(cli::Args& a) {
  std::string in = a.positional("IN");
  long long faces = a.take_int("--faces", 0);
  std::string out = a.take_or("-o", a.take_or("--output", ""));
  a.finish();
  if (faces <= 0) throw Error("decimate: --faces N (N > 0) is required");
  if (out.empty()) throw Error("decimate: -o OUT is required");
  if (!is_tri_mesh_path(out)) fail(out, "unsupported surface output format");
  TriMesh m = read_tri_mesh(in);
  decimate(m, faces);
  write_tri_mesh(out, m);
  report(m, out);
  return 0;
}

cli::Registrar reg_surface{{"surface",
                            "mc IN --iso V -o OUT [--smooth taubin|hc|none] [--iters N] [--lambda L --mu M] "
                            "[--decimate FACES]",
                            "iso-surface by marching cubes, optional Taubin/HC smoothing and QEM decimation",
                            run_surface}};
cli::Registrar reg_decimate{{"decimate", "IN --faces N -o OUT",
                             "quadric edge-collapse decimation of a triangle mesh to N faces", run_decimate}};

}  // namespace
}  // namespace vseg
