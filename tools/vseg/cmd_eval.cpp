// Evaluation commands (thesis §6):
//   vseg eval surface A B [--samples N] [--seed S]   Metro-style distance table, both directions
//   vseg eval labels A B                             per-label precision, recall, F-measure
#include <cstdio>

#include "cli.hpp"
#include "core/error.hpp"
#include "io/mesh_io.hpp"
#include "io/volume_io.hpp"
#include "surface/surface_distance.hpp"
#include "volume/label_metrics.hpp"

namespace vseg {
namespace {

void print_row(const char* dir, const DistanceStats& s) {
  std::printf("%-8s %10zu %12.6g %12.6g %12.6g %12.6g\n", dir, s.samples, s.mean, s.rms, s.max, s.area);
}

int run_eval(cli::Args& a) {
  std::string what = a.positional("surface|labels");
  std::string pa = a.positional("A"), pb = a.positional("B");
  if (what == "surface") {
    long long samples = a.take_int("--samples", 1000000);
    long long seed = a.take_int("--seed", 1);
    a.finish();
    if (samples <= 0) throw Error("eval: --samples must be positive");
    TriMesh ma = read_tri_mesh(pa), mb = read_tri_mesh(pb);
    MetroResult r = metro_distance(ma, mb, std::size_t(samples), std::uint64_t(seed));
    std::printf("A = %s (%zu faces)\nB = %s (%zu faces)\n", pa.c_str(), ma.num_faces(), pb.c_str(), mb.num_faces());
    std::printf("%-8s %10s %12s %12s %12s %12s\n", "", "samples", "mean", "rms", "max", "area");
    print_row("A -> B", r.forward);
    print_row("B -> A", r.backward);
    std::printf("Hausdorff %.6g\n", r.hausdorff);
    return 0;
  }
  if (what == "labels") {
    a.finish();
    Volume<std::int32_t> la = convert_volume<std::int32_t>(read_volume(pa));
    Volume<std::int32_t> lb = convert_volume<std::int32_t>(read_volume(pb));
    if (la.dims != lb.dims) fail(pa, "dimensions differ from " + pb);
    std::printf("%6s %12s %12s %12s %10s %10s %10s\n", "label", "voxels A", "voxels B", "both", "precision", "recall",
                "F");
    for (const LabelScore& s : label_scores(la, lb))
      std::printf("%6d %12zu %12zu %12zu %10.4f %10.4f %10.4f\n", s.label, s.in_a, s.in_b, s.both, s.precision,
                  s.recall, s.f_measure);
    return 0;
  }
  throw Error("eval: unknown kind '" + what + "' (surface or labels)");
}

cli::Registrar reg_eval{{"eval", "surface A B [--samples N] [--seed S] | labels A B",
                         "compare two surfaces (Metro mean/RMS/max, Hausdorff) or two label volumes (precision/recall/F)",
                         run_eval}};

}  // namespace
}  // namespace vseg
