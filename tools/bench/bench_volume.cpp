// Benchmark of the image stages (src/volume) on 256^3 float volumes, 1 and 2 threads, with
// scipy.ndimage as the peer for the Gaussian and the EDT, and the whole edge + corner +
// sizing stage on the Cranium CT when data/Cranium.inv3 is present.
//
//   bench_volume [--reps N (default 5)] [--n SIZE (default 256)] [--no-scipy] [--no-cranium]
//
// Inputs (fixed seed 1):
//   phantom: a ball (r = 0.3 n) and a box in a 256^3 grid, values 0 / 100 / 60, Gaussian
//            noise sigma 2, spacing 1 mm (Gaussian, diffusion, Canny, SUSAN, sizing);
//   ball:    binary, the voxels outside a centred ball of radius 0.4 n are the features, so
//            the EDT measures the inside distance (scipy: distance_transform_edt(ball)).
// Each figure is the median of N runs after one warm-up. The scipy peer reads the same
// volume from a temporary raw file and times only the call, with the same N and warm-up.
// Prints a table, then CSV rows (bench_common.hpp).
#include <omp.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "bench_common.hpp"
#include "core/file_util.hpp"
#include "core/report.hpp"
#include "io/dicom.hpp"
#include "volume/canny3d.hpp"
#include "volume/diffusion.hpp"
#include "volume/edt.hpp"
#include "volume/gaussian.hpp"
#include "volume/sizing.hpp"
#include "volume/susan3d.hpp"
#include "volume/tissue_edges.hpp"

using namespace vseg;
using namespace vseg::bench;

namespace {

Volume<float> make_phantom(std::int64_t n) {
  Volume<float> v(n, n, n, 0.f);
  std::mt19937 rng(1);
  std::normal_distribution<float> nd(0, 2);
  const double c = 0.5 * double(n - 1), r = 0.3 * double(n);
  for (std::int64_t k = 0; k < n; ++k)
    for (std::int64_t j = 0; j < n; ++j)
      for (std::int64_t i = 0; i < n; ++i) {
        const double dx = double(i) - c, dy = double(j) - c, dz = double(k) - c;
        float val = dx * dx + dy * dy + dz * dz < r * r ? 100.f : 0.f;
        if (i > n / 10 && i < n / 3 && j > n / 10 && j < n / 3 && k > n / 2 && k < 9 * n / 10) val = 60.f;
        v(i, j, k) = val + nd(rng);
      }
  return v;
}

Volume<std::uint8_t> make_ball_features(std::int64_t n) {
  Volume<std::uint8_t> f(n, n, n, 0);
  const double c = 0.5 * double(n - 1), r = 0.4 * double(n);
  for (std::int64_t k = 0; k < n; ++k)
    for (std::int64_t j = 0; j < n; ++j)
      for (std::int64_t i = 0; i < n; ++i) {
        const double dx = double(i) - c, dy = double(j) - c, dz = double(k) - c;
        f(i, j, k) = dx * dx + dy * dy + dz * dz >= r * r;  // features outside the ball
      }
  return f;
}

struct Row {
  std::string phase, input;
  long long n;
  int threads;
  double seconds;
};

std::vector<Row> g_rows;

void record(const std::string& phase, const std::string& input, long long n, int threads, double s) {
  g_rows.push_back({phase, input, n, threads, s});
  std::printf("  %-28s %-22s threads %d  %9.4f s\n", phase.c_str(), input.c_str(), threads, s);
  std::fflush(stdout);
}

// Runs scipy on a raw float32 file; prints "gauss SECONDS" and "edt SECONDS" (medians).
bool run_scipy(const std::string& raw_vol, const std::string& raw_mask, std::int64_t n, int reps, double& t_gauss,
               double& t_edt) {
  const std::string script = R"PY(
import sys, time, statistics
import numpy as np
from scipy import ndimage
n, reps = int(sys.argv[3]), int(sys.argv[4])
a = np.fromfile(sys.argv[1], dtype=np.float32).reshape(n, n, n)
m = np.fromfile(sys.argv[2], dtype=np.uint8).reshape(n, n, n)
ball = m == 0
def med(f):
    f()
    ts = []
    for _ in range(reps):
        t = time.perf_counter(); f(); ts.append(time.perf_counter() - t)
    return statistics.median(ts)
print("gauss", med(lambda: ndimage.gaussian_filter(a, 1.0, mode='nearest', truncate=4.0)))
print("edt", med(lambda: ndimage.distance_transform_edt(ball)))
)PY";
  const std::string py = (std::filesystem::temp_directory_path() / ("bench_volume_" + std::to_string(getpid()) + ".py")).string();
  write_file_atomic(py, script);
  const std::string out = run_capture("/usr/bin/python3 " + py + " " + raw_vol + " " + raw_mask + " " + std::to_string(n) +
                                      " " + std::to_string(reps) + " 2>/dev/null");
  std::filesystem::remove(py);
  std::istringstream is(out);
  std::string key;
  double val;
  bool g = false, e = false;
  while (is >> key >> val) {
    if (key == "gauss") { t_gauss = val; g = true; }
    if (key == "edt") { t_edt = val; e = true; }
  }
  return g && e;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    int reps = 5;
    std::int64_t n = 256;
    for (int i = 1; i + 1 < argc; ++i) {
      if (std::string(argv[i]) == "--reps") reps = std::atoi(argv[i + 1]);
      if (std::string(argv[i]) == "--n") n = std::atoll(argv[i + 1]);
    }
    const bool scipy = !has_arg(argc, argv, "--no-scipy");
    const bool cranium = !has_arg(argc, argv, "--no-cranium");
    set_quiet(true);
    std::printf("bench_volume: %lld^3, median of %d runs after 1 warm-up; load average at start: %s\n", (long long)n, reps,
                shell_line("cut -d' ' -f1-3 /proc/loadavg").c_str());
    const std::string tag = std::to_string(n) + "^3";
    const Volume<float> ph = make_phantom(n);
    const Volume<std::uint8_t> ball = make_ball_features(n);
    const long long nv = (long long)ph.num_voxels();

    std::vector<double> ours_gauss(3), ours_gauss_reused(3), ours_edt(3), ours_edt_reused(3);
    for (int th : {1, 2}) {
      omp_set_num_threads(th);
      Timing t = time_runs(reps, 1, [&] { (void)gaussian_filter(ph, {1, 1, 1}); });
      record("gaussian sigma=1vox", "phantom" + tag, nv, th, t.median);
      // the filter alone: output volume allocated (and first-touched) once, outside the timing
      Volume<float> gout;
      gaussian_filter(ph, {1, 1, 1}, gout);
      Timing tr = time_runs(reps, 1, [&] { gaussian_filter(ph, {1, 1, 1}, gout); });
      record("gaussian into reused output", "phantom" + tag, nv, th, tr.median);
      ours_gauss_reused[std::size_t(th)] = tr.median;
      ours_gauss[std::size_t(th)] = t.median;
      DiffusionParams dp;
      dp.iterations = 1;
      dp.kappa = 10;
      t = time_runs(reps, 1, [&] { (void)anisotropic_diffusion(ph, dp); });
      record("diffusion PM exp /iter", "phantom" + tag, nv, th, t.median);
      dp.scheme = DiffusionScheme::curvature;
      t = time_runs(reps, 1, [&] { (void)anisotropic_diffusion(ph, dp); });
      record("diffusion curvature /iter", "phantom" + tag, nv, th, t.median);
      CannyResult cr;
      t = time_runs(reps, 1, [&] { cr = canny_3d(ph, {1.0, 8, 20}); });
      record("canny", "phantom" + tag, nv, th, t.median);
      SusanParams sp;
      sp.radius_mm = 3;
      t = time_runs(reps, 1, [&] { (void)susan_3d(ph, sp); });
      record("susan r=3", "phantom" + tag, nv, th, t.median);
      t = time_runs(reps, 1, [&] { (void)edt(ball); });
      record("edt", "ball" + tag, nv, th, t.median);
      {
        // the transform alone: output allocated (and first-touched) once, outside the timing
        Volume<double> d2;
        edt_squared(ball, d2);
        Timing tr2 = time_runs(reps, 1, [&] { edt_squared(ball, d2); });
        record("edt squared, reused output", "ball" + tag, nv, th, tr2.median);
        ours_edt_reused[std::size_t(th)] = tr2.median;
      }
      ours_edt[std::size_t(th)] = t.median;
      std::vector<std::uint32_t> nearest;
      t = time_runs(reps, 1, [&] { (void)edt(ball, &nearest); });
      record("edt + nearest index", "ball" + tag, nv, th, t.median);
      SizingParams szp;
      t = time_runs(reps, 1, [&] { (void)control_space(cr.edges, szp); });
      record("control space (sizing)", "phantom-canny" + tag, nv, th, t.median);
    }
    std::printf("\n2-thread speed-up: gaussian %.2fx (into a reused output %.2fx), edt %.2fx (squared, reused output %.2fx)\n",
                ours_gauss[1] / ours_gauss[2], ours_gauss_reused[1] / ours_gauss_reused[2], ours_edt[1] / ours_edt[2],
                ours_edt_reused[1] / ours_edt_reused[2]);

    if (scipy) {
      namespace fs = std::filesystem;
      const std::string rv = (fs::temp_directory_path() / ("bench_volume_" + std::to_string(getpid()) + ".f32")).string();
      const std::string rm = (fs::temp_directory_path() / ("bench_volume_" + std::to_string(getpid()) + ".u8")).string();
      // numpy C order (z, y, x) of our x-fastest layout: the same bytes, reshape(n, n, n).
      write_file_atomic(rv, std::string_view(reinterpret_cast<const char*>(ph.data.data()), ph.data.size() * 4));
      write_file_atomic(rm, std::string_view(reinterpret_cast<const char*>(ball.data.data()), ball.data.size()));
      double tg = 0, te = 0;
      if (run_scipy(rv, rm, n, reps, tg, te)) {
        record("scipy gaussian_filter", "phantom" + tag, nv, 1, tg);
        record("scipy distance_transform_edt", "ball" + tag, nv, 1, te);
        std::printf("\nratios to scipy (same run): gaussian %.3fx (1 thread) %.3fx (2 threads); edt %.3fx (1 thread) "
                    "%.3fx (2 threads)\n",
                    ours_gauss[1] / tg, ours_gauss[2] / tg, ours_edt[1] / te, ours_edt[2] / te);
      } else {
        std::printf("\nscipy peer not available (/usr/bin/python3 with scipy)\n");
      }
      fs::remove(rv);
      fs::remove(rm);
    }

    const std::string cpath = std::string(VSEG_SOURCE_DIR) + "/data/Cranium.inv3";
    if (cranium && std::filesystem::exists(cpath)) {
      const Volume<float> ct = convert_volume<float>(read_inv3(cpath));
      const std::string in = "Cranium" + std::to_string(ct.nx()) + "x" + std::to_string(ct.ny()) + "x" + std::to_string(ct.nz());
      const std::vector<TissueWindow> w = tissue_presets("bone,soft");
      SusanParams sp;
      sp.radius_mm = 3;
      sp.t = 400;
      for (int th : {1, 2}) {
        omp_set_num_threads(th);
        CannyResult e;
        Timing te = time_runs(reps, 1, [&] { e = tissue_edges(ct, w); });
        Timing tc = time_runs(reps, 1, [&] { (void)susan_3d(ct, sp); });
        Timing ts = time_runs(reps, 1, [&] { (void)control_space(e.edges, SizingParams{}); });
        record("cranium edges bone+soft", in, (long long)ct.num_voxels(), th, te.median);
        record("cranium corners", in, (long long)ct.num_voxels(), th, tc.median);
        record("cranium control space", in, (long long)ct.num_voxels(), th, ts.median);
        record("cranium edges+corners+sizing", in, (long long)ct.num_voxels(), th, te.median + tc.median + ts.median);
      }
    }
    std::printf("\nload average at end: %s\n\n", shell_line("cut -d' ' -f1-3 /proc/loadavg").c_str());
    print_csv_header();
    for (const Row& r : g_rows) CsvRow("bench_volume", r.phase, r.input, r.n, r.threads, 1).print(r.seconds);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_volume: %s\n", e.what());
    return 2;
  }
  return 0;
}
