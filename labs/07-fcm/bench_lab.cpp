// Lab 07, performance part: FCM on 1 000 000 one-dimensional samples (four intensity
// classes), 20 iterations exactly (tol 0), yours and the engine's fcm_from (OpenMP, all
// threads), ns per sample and iteration, median of 3. --quick: 100 000 samples.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <vector>

#include "cluster/fcm.hpp"
#include "common/lab.hpp"
#include "lab.hpp"

int main(int argc, char** argv) {
  const bool quick = argc > 1 && std::strcmp(argv[1], "--quick") == 0;
  const std::size_t n = quick ? 100000 : 1000000;
  std::vector<double> x(n);
  lab::Rng rng{5};
  auto uni = [&] { return rng.uniform(); };
  const double mu[4] = {-1000, -50, 40, 700};
  for (auto& v : x) {
    const int c = int(uni() * 4);
    v = mu[c] + 30 * rng.normal();
  }
  const vseg::cluster::SampleView s{x.data(), nullptr, n, 1};
  const std::vector<double> c0{-500, 0, 100, 500};
  auto median3 = [](auto fn) { return lab::median_of_3(fn); };
  std::printf("%zu samples, d = 1, k = 4, 20 iterations\n", n);
  for (double m : {1.5, 2.0, 2.5}) {
    const double yours = median3([&] { lab07::fcm_run(s, c0, m, 0.0, 20); });
    vseg::cluster::FcmOptions opt;
    opt.m = m;
    opt.tol = 0;
    opt.max_iter = 20;
    const double engine = median3([&] { vseg::cluster::fcm_from(s, c0, opt); });
    std::printf("m = %.1f: yours %.1f ns per sample-iteration, engine %.1f\n", m, yours * 1e9 / double(n) / 20,
                engine * 1e9 / double(n) / 20);
  }
  return 0;
}
