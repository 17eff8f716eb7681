// Lab 08, performance part: EM on 200 000 samples (d = 2, k = 4), 20 iterations exactly
// (tol 0), yours and the engine's gmm_fit_from (OpenMP), ns per sample and iteration,
// median of 3. --quick: 20 000 samples.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <vector>

#include "cluster/gmm_em.hpp"
#include "common/lab.hpp"
#include "lab.hpp"

int main(int argc, char** argv) {
  const bool quick = argc > 1 && std::strcmp(argv[1], "--quick") == 0;
  const std::size_t n = quick ? 20000 : 200000;
  lab::Rng rng{11};
  auto uni = [&] { return rng.uniform(); };
  auto normal = [&] { return rng.normal(); };
  std::vector<double> x;
  for (std::size_t i = 0; i < n; ++i) {
    const int c = int(uni() * 4);
    x.push_back(100.0 * c + 20 * normal());
    x.push_back(5.0 * c * c + (2 + c) * normal());
  }
  const lab08::SampleView s{x.data(), nullptr, n, 2};
  const lab08::Gmm init = vseg::cluster::gmm_init_kmeans(s, 4);
  auto median3 = [](auto fn) { return lab::median_of_3(fn); };
  const double yours = median3([&] { lab08::em_fit(s, init, 20, 0.0, 1e-6); });
  vseg::cluster::GmmOptions opt;
  opt.max_iter = 20;
  opt.tol = 0;
  const double engine = median3([&] { vseg::cluster::gmm_fit_from(s, init, opt); });
  std::printf("%zu samples, d = 2, k = 4, 20 iterations: yours %.1f ns per sample-iteration, engine %.1f\n", n,
              yours * 1e9 / double(n) / 20, engine * 1e9 / double(n) / 20);
  return 0;
}
