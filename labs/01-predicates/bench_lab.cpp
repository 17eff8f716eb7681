// Lab 01, performance part: nanoseconds per call of your predicates beside the engine's, on
// random points (the filter nearly always settles the sign) and on the near-degenerate sweep
// of the tests (the fallback runs). Median of 5 runs. --quick: a tenth of the calls.
#include <algorithm>
#include <array>
#include <cstdio>
#include <cstring>
#include <vector>

#include "common/lab.hpp"
#include "delaunay/predicates.hpp"
#include "lab.hpp"

namespace {

using Rng = lab::Rng;

template <class F>
double ns_per_call(const std::vector<double>& pts, std::size_t calls, F f) {
  std::vector<double> runs;
  volatile long sink = 0;
  for (int r = 0; r < 5; ++r) {
    lab::Stopwatch w;
    long acc = 0;
    const std::size_t n = pts.size() / 15;
    for (std::size_t i = 0; i < calls; ++i) {
      const double* p = &pts[15 * (i % n)];
      acc += f(p, p + 3, p + 6, p + 9, p + 12);
    }
    runs.push_back(w.seconds() * 1e9 / double(calls));
    sink = sink + acc;
  }
  std::sort(runs.begin(), runs.end());
  return runs[2];
}

}  // namespace

int main(int argc, char** argv) {
  const bool quick = argc > 1 && std::strcmp(argv[1], "--quick") == 0;
  const std::size_t calls = quick ? 200000 : 2000000;
  std::vector<double> rnd(15 * 100000);
  Rng r{7};
  for (double& v : rnd) v = r.uniform();
  // near-degenerate: nearly collinear a, b, c (orient3d) / nearly cospherical e (insphere)
  std::vector<double> near;
  const double u = 0x1p-53;
  for (int i = 0; i < 64; ++i)
    for (int j = 0; j < 64; ++j) {
      const double c[15] = {0.5 + i * u, 0.5 + j * u, 0, 12, 12, 0, 24, 24, 0, 1, 3, 2, 0.5, 0.5 + j * u, 0};
      near.insert(near.end(), c, c + 15);
    }
  using namespace lab01;
  auto o_naive = [](const double* a, const double* b, const double* c, const double* d, const double*) {
    return long(orient3d_naive(a, b, c, d) > 0);
  };
  auto o_filt = [](const double* a, const double* b, const double* c, const double* d, const double*) {
    return long(orient3d_filtered(a, b, c, d));
  };
  auto o_exact = [](const double* a, const double* b, const double* c, const double* d, const double*) {
    return long(orient3d_exact(a, b, c, d));
  };
  auto o_engine = [](const double* a, const double* b, const double* c, const double* d, const double*) {
    return long(vseg::orient3d(a, b, c, d) > 0);
  };
  auto s_naive = [](const double* a, const double* b, const double* c, const double* d, const double* e) {
    return long(insphere_naive(a, b, c, d, e) > 0);
  };
  auto s_filt = [](const double* a, const double* b, const double* c, const double* d, const double* e) {
    return long(insphere_filtered(a, b, c, d, e));
  };
  auto s_exact = [](const double* a, const double* b, const double* c, const double* d, const double* e) {
    return long(insphere_exact(a, b, c, d, e));
  };
  auto s_engine = [](const double* a, const double* b, const double* c, const double* d, const double* e) {
    return long(vseg::insphere(a, b, c, d, e) > 0);
  };
  const std::size_t few = calls / 100;
  std::printf("ns per call, median of 5 (%zu calls; exact: %zu)\n", calls, few);
  std::printf("%-22s %10s %10s %10s %10s\n", "input", "naive", "filtered", "exact", "engine");
  std::printf("%-22s %10.2f %10.2f %10.1f %10.2f\n", "orient3d random", ns_per_call(rnd, calls, o_naive),
              ns_per_call(rnd, calls, o_filt), ns_per_call(rnd, few, o_exact), ns_per_call(rnd, calls, o_engine));
  std::printf("%-22s %10.2f %10.2f %10.1f %10.2f\n", "orient3d near-flat", ns_per_call(near, calls, o_naive),
              ns_per_call(near, few, o_filt), ns_per_call(near, few, o_exact), ns_per_call(near, calls, o_engine));
  std::printf("%-22s %10.2f %10.2f %10.1f %10.2f\n", "insphere random", ns_per_call(rnd, calls, s_naive),
              ns_per_call(rnd, calls, s_filt), ns_per_call(rnd, few / 10, s_exact), ns_per_call(rnd, calls, s_engine));
  return 0;
}
