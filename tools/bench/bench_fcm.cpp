// Benchmark of cluster::fcm against a vectorised numpy FCM on the same data (issue 5):
// 1M two-feature samples, 3 classes, m = 2, 50 iterations, same initial centres.
//
//   build/bin/bench_fcm [--quick] [--runs N]
#include <omp.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <random>
#include <string>

#include "bench_common.hpp"
#include "cluster/fcm.hpp"

using namespace vseg;
using namespace vseg::bench;

int main(int argc, char** argv) {
  bool quick = has_arg(argc, argv, "--quick");
  int runs = quick ? 3 : 5;
  for (int i = 1; i + 1 < argc; ++i)
    if (std::string(argv[i]) == "--runs") runs = std::atoi(argv[i + 1]);
  const std::size_t n = quick ? 200000 : 1000000;
  const int iters = 50;
  std::vector<double> x(2 * n);
  std::mt19937_64 rng(42);
  std::normal_distribution<double> g(0, 1);
  const double means[3][2] = {{0, 0}, {6, 1}, {2, 7}};
  for (std::size_t i = 0; i < n; ++i) {
    int c = int(i % 3);
    x[2 * i] = means[c][0] + g(rng);
    x[2 * i + 1] = means[c][1] + g(rng);
  }
  std::vector<double> c0 = {1, 1, 5, 2, 3, 6};
  cluster::SampleView s{x.data(), nullptr, n, 2};
  cluster::FcmOptions o;
  o.m = 2;
  o.max_iter = iters;
  o.tol = -1;  // never converged: run all iterations, as the numpy peer does
  print_csv_header();
  double ours[3] = {0, 0, 0};
  cluster::FcmResult r;
  for (int threads : {1, 2}) {
    omp_set_num_threads(threads);
    Timing t = time_runs(runs, 1, [&] { r = cluster::fcm_from(s, c0, o); });
    ours[threads] = t.median;
    std::printf("vseg fcm %zu x 2, k 3, m 2, %d iterations, %d thread(s): median %.3f s (min %.3f max %.3f)\n", n,
                r.iterations, threads, t.median, t.min, t.max);
    CsvRow("bench_fcm", "fcm", "blobs3", (long long)n, threads, 42).print(t.median);
  }
  // numpy peer on the same samples and initial centres
  const char* raw = "/tmp/vseg_bench_fcm.f64";
  {
    std::ofstream f(raw, std::ios::binary);
    f.write(reinterpret_cast<const char*>(x.data()), std::streamsize(x.size() * sizeof(double)));
  }
  std::string py = std::string(R"PY(
import time, numpy as np
x = np.fromfile('/tmp/vseg_bench_fcm.f64').reshape(-1, 2)
c0 = np.array([[1, 1], [5, 2], [3, 6]], dtype=float)
def fcm(x, c, iters, m=2.0):
    for _ in range(iters):
        d2 = ((x[:, None, :] - c[None, :, :]) ** 2).sum(axis=2)
        d2 = np.fmax(d2, 1e-300)
        inv = d2 ** (-1.0 / (m - 1))
        u = inv / inv.sum(axis=1, keepdims=True)
        um = u ** m
        c = (um.T @ x) / um.sum(axis=0)[:, None]
    return c
times = []
for r in range()PY") + std::to_string(runs) + R"PY( + 1):
    t = time.perf_counter(); c = fcm(x, c0.copy(), )PY" + std::to_string(iters) + R"PY(); dt = time.perf_counter() - t
    if r: times.append(dt)
times.sort()
print(times[len(times) // 2], ' '.join('%.17g' % v for v in c.ravel()))
)PY";
  std::string out = run_capture("/usr/bin/python3 -c \"$(cat <<'EOF'\n" + py + "\nEOF\n)\" 2>/dev/null");
  std::remove(raw);
  double tp = -1, pc[6];
  if (std::sscanf(out.c_str(), "%lf %lf %lf %lf %lf %lf %lf", &tp, &pc[0], &pc[1], &pc[2], &pc[3], &pc[4], &pc[5]) ==
      7) {
    double diff = 0;
    for (int q = 0; q < 6; ++q) diff = std::max(diff, std::abs(pc[q] - r.centers[std::size_t(q)]));
    std::printf("numpy fcm (same data, same initial centres): median %.3f s; ratio vseg/numpy = %.3f (1 thread), %.3f "
                "(2 threads); max centre difference %.3g\n",
                tp, ours[1] / tp, ours[2] / tp, diff);
    CsvRow("bench_fcm", "numpy_fcm", "blobs3", (long long)n, 1, 42).print(tp);
  } else {
    std::printf("numpy peer not available (/usr/bin/python3 with numpy)\n");
  }
  return 0;
}
