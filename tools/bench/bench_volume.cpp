// Benchmark of the image stages (src/volume) on 256^3 float volumes, 1 and 2 threads, with
// scipy.ndimage as the peer for the Gaussian and the EDT, and the whole edge + corner +
// sizing stage on the Cranium CT when data/Cranium.inv3 is present.
//
//   bench_volume [--reps N (default 5)] [--n SIZE (default 256)] [--no-scipy] [--no-cranium]
//                [--only SUBSTR (time only the phases whose name contains SUBSTR)]
//
// Inputs (fixed seed 1):
//   phantom: a ball (r = 0.3 n) and a box in a 256^3 grid, values 0 / 100 / 60, Gaussian
//            noise sigma 2, spacing 1 mm (Gaussian, diffusion, Canny, SUSAN, sizing);
//   ball:    binary, the voxels outside a centred ball of radius 0.4 n are the features, so
//            the EDT measures the inside distance (scipy: distance_transform_edt(ball)).
// Each figure is the median of N runs after one warm-up. 1 and 2 threads alternate run by run
// (1, 2, 1, 2, ...) so that a load burst from another process hits both thread counts alike;
// every timed call is the public API call, allocation of its output included ("reused output"
// rows are separate, labelled figures). A bandwidth probe (copy and first-touch fill of 64 MiB,
// 1 and 2 threads) shows how much of a 2-thread speed-up memory allows on this machine.
// The scipy peer reads the same volume from a temporary raw file and times only the call,
// with the same N and warm-up.
// Prints a table, then CSV rows (bench_common.hpp).
#include <omp.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <random>
#include <sstream>
#include <string>
#include <utility>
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
std::string g_only;  // --only SUBSTR: time only the phases whose name contains SUBSTR

void record(const std::string& phase, const std::string& input, long long n, int threads, double s) {
  g_rows.push_back({phase, input, n, threads, s});
  std::printf("  %-28s %-22s threads %d  %9.4f s\n", phase.c_str(), input.c_str(), threads, s);
  std::fflush(stdout);
}

// Times fn at 1 and 2 threads, alternating run by run after one warm-up at each; records
// both medians and returns them as {t1, t2}.
std::pair<double, double> time_1v2(const std::string& phase, const std::string& input, long long n, int reps,
                                   const std::function<void()>& fn) {
  if (!g_only.empty() && phase.find(g_only) == std::string::npos && phase.rfind("probe: compute", 0) != 0) return {NAN, NAN};
  std::vector<double> s[2];
  for (int th : {1, 2}) {
    omp_set_num_threads(th);
    fn();
  }
  for (int r = 0; r < reps; ++r)
    for (int th : {1, 2}) {
      omp_set_num_threads(th);
      const double t0 = now_seconds();
      fn();
      s[th - 1].push_back(now_seconds() - t0);
    }
  const double t1 = median_of(s[0]), t2 = median_of(s[1]);
  record(phase, input, n, 1, t1);
  record(phase, input, n, 2, t2);
  std::printf("  %-28s %-22s speed-up %.2fx\n", phase.c_str(), input.c_str(), t1 / t2);
  return {t1, t2};
}

// Memory bandwidth probe, 1 vs 2 threads: a copy between two pre-touched 64 MiB buffers
// (the streaming limit of a filter pass) and the first-touch fill of a new 64 MiB buffer
// (page faults: the cost of a fresh output volume).
// Compute probe, 1 vs 2 threads: independent arithmetic per thread, no memory traffic, so
// its speed-up is 2.00x on two free cores; below that, another process shares the cores.
double compute_probe(int reps, const char* when) {
  volatile double sink = 0;
  auto work = [&] {
    double acc = 0;
#pragma omp parallel for schedule(static) reduction(+ : acc)
    for (int t = 0; t < 64; ++t) {
      double x = 1.0 + t * 1e-9;
      for (int r = 0; r < 200000; ++r) x = x * 0.9999999 + 1e-9;
      acc += x;
    }
    sink = sink + acc;
  };
  const auto [a, b] = time_1v2(std::string("probe: compute, ") + when, "alu", 64, reps, work);
  return a / b;
}

void bandwidth_probe(int reps) {
  const std::int64_t n = std::int64_t(1) << 24;  // floats
  std::vector<float> a(std::size_t(n), 1.f), b(std::size_t(n), 0.f);
  auto copy = [&] {
#pragma omp parallel for schedule(static)
    for (std::int64_t q = 0; q < n; ++q) b[std::size_t(q)] = a[std::size_t(q)] * 1.5f;
  };
  auto [c1, c2] = time_1v2("probe: copy 64 MiB", "stream", n, reps, copy);
  std::printf("  %-28s %-22s %.1f GB/s (1 thread), %.1f GB/s (2 threads)\n", "probe: copy bandwidth", "stream",
              2 * 4 * double(n) / c1 * 1e-9, 2 * 4 * double(n) / c2 * 1e-9);
  auto fresh = [&] {
    Volume<float> v(Grid{{256, 256, 256}}, uninitialized);
    float* p = v.data.data();
#pragma omp parallel for schedule(static)
    for (std::int64_t q = 0; q < n; ++q) p[q] = 0.f;
    if (p[n / 2] != 0.f) std::abort();
  };
  time_1v2("probe: new 64 MiB, 1st touch", "stream", n, reps, fresh);
  auto serial_fill = [&] { Volume<float> v(Grid{{256, 256, 256}}); if (v.data[std::size_t(n / 2)] != 0.f) std::abort(); };
  time_1v2("probe: new 64 MiB, zero-fill", "stream", n, reps, serial_fill);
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
      if (std::string(argv[i]) == "--only") g_only = argv[i + 1];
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

    const double cpu_start = compute_probe(reps, "start");
    bandwidth_probe(reps);
    // [0] 1 thread, [1] 2 threads
    const auto gauss = time_1v2("gaussian sigma=1vox", "phantom" + tag, nv, reps, [&] { (void)gaussian_filter(ph, {1, 1, 1}); });
    Volume<float> gout;
    gaussian_filter(ph, {1, 1, 1}, gout);
    // the filter alone: output volume allocated (and first-touched) once, outside the timing
    const auto gauss_reused =
        time_1v2("gaussian into reused output", "phantom" + tag, nv, reps, [&] { gaussian_filter(ph, {1, 1, 1}, gout); });
    DiffusionParams dp;
    dp.iterations = 1;
    dp.kappa = 10;
    const auto pm = time_1v2("diffusion PM exp /iter", "phantom" + tag, nv, reps, [&] { (void)anisotropic_diffusion(ph, dp); });
    dp.iterations = 5;
    const auto pm5 = time_1v2("diffusion PM exp 5 iter", "phantom" + tag, nv, reps, [&] { (void)anisotropic_diffusion(ph, dp); });
    dp.iterations = 1;
    dp.conductance = Conductance::quadratic;
    time_1v2("diffusion PM quad /iter", "phantom" + tag, nv, reps, [&] { (void)anisotropic_diffusion(ph, dp); });
    dp.conductance = Conductance::exponential;
    dp.scheme = DiffusionScheme::curvature;
    time_1v2("diffusion curvature /iter", "phantom" + tag, nv, reps, [&] { (void)anisotropic_diffusion(ph, dp); });
    CannyResult cr;
    time_1v2("canny", "phantom" + tag, nv, reps, [&] { cr = canny_3d(ph, {1.0, 8, 20}); });
    SusanParams sp;
    sp.radius_mm = 3;
    time_1v2("susan r=3", "phantom" + tag, nv, reps, [&] { (void)susan_3d(ph, sp); });
    const auto edt_t = time_1v2("edt", "ball" + tag, nv, reps, [&] { (void)edt(ball); });
    time_1v2("edt squared", "ball" + tag, nv, reps, [&] { (void)edt_squared(ball); });
    Volume<double> d2;
    edt_squared(ball, d2);
    // the transform alone: output allocated (and first-touched) once, outside the timing
    const auto edt_reused = time_1v2("edt squared, reused output", "ball" + tag, nv, reps, [&] { edt_squared(ball, d2); });
    std::vector<std::uint32_t> nearest;
    time_1v2("edt + nearest index", "ball" + tag, nv, reps, [&] { (void)edt(ball, &nearest); });
    SizingParams szp;
    if (cr.edges.data.empty()) cr = canny_3d(ph, {1.0, 8, 20});
    time_1v2("control space (sizing)", "phantom-canny" + tag, nv, reps, [&] { (void)control_space(cr.edges, szp); });
    std::printf("\n2-thread speed-up (public calls): gaussian %.2fx, diffusion PM %.2fx per iteration (1 iteration; "
                "%.2fx over 5), edt %.2fx\n  reused outputs: gaussian %.2fx, edt squared %.2fx\n",
                gauss.first / gauss.second, pm.first / pm.second, pm5.first / pm5.second, edt_t.first / edt_t.second,
                gauss_reused.first / gauss_reused.second, edt_reused.first / edt_reused.second);
    std::vector<double> ours_gauss{0, gauss.first, gauss.second}, ours_edt{0, edt_t.first, edt_t.second};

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
      SusanParams csp;
      csp.radius_mm = 3;
      csp.t = 400;
      CannyResult e = tissue_edges(ct, w);
      const long long cn = (long long)ct.num_voxels();
      const auto te = time_1v2("cranium edges bone+soft", in, cn, reps, [&] { e = tissue_edges(ct, w); });
      const auto tc = time_1v2("cranium corners", in, cn, reps, [&] { (void)susan_3d(ct, csp); });
      const auto ts = time_1v2("cranium control space", in, cn, reps, [&] { (void)control_space(e.edges, SizingParams{}); });
      record("cranium edges+corners+sizing", in, cn, 1, te.first + tc.first + ts.first);
      record("cranium edges+corners+sizing", in, cn, 2, te.second + tc.second + ts.second);
    }
    const double cpu_end = compute_probe(reps, "end");
    std::printf("\ncompute probe speed-up (2.00x = two free cores): %.2fx at start, %.2fx at end\n", cpu_start, cpu_end);
    std::printf("\nload average at end: %s\n\n", shell_line("cut -d' ' -f1-3 /proc/loadavg").c_str());
    print_csv_header();
    for (const Row& r : g_rows) CsvRow("bench_volume", r.phase, r.input, r.n, r.threads, 1).print(r.seconds);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_volume: %s\n", e.what());
    return 2;
  }
  return 0;
}
