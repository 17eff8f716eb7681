// vseg gmm SAMPLES.txt [--k K | --kmax 8] [--incremental] [--weights] [--seed 1]
//          [--max-iter 200] [--tol 1e-7] [--reg 1e-6]
// Fits a full-covariance Gaussian mixture by EM. SAMPLES.txt: one sample a line, numbers
// separated by blanks or commas, '#' starts a comment; with --weights the last column is
// the sample weight. Without --k the number of components is chosen by BIC over 1..kmax
// (or, with --incremental, by splitting the widest component while the gain >= 0.001).
// Output: k, per component weight / mean / covariance rows, the average log-likelihood
// per unit weight, BIC (and the BIC of every k tried).
#include <charconv>
#include <cstdio>
#include <string>
#include <vector>

#include "cli.hpp"
#include "cluster/gmm_em.hpp"
#include "core/error.hpp"
#include "core/file_util.hpp"
#include "core/report.hpp"

namespace vseg {
namespace {

// Rows of numbers; all rows must have the same count.
std::vector<double> read_rows(const std::string& path, int& cols) {
  std::vector<std::uint8_t> bytes = read_file_bytes(path);
  std::string_view text(reinterpret_cast<const char*>(bytes.data()), bytes.size());
  std::vector<double> out;
  cols = -1;
  std::size_t line = 0, pos = 0;
  while (pos < text.size()) {
    std::size_t e = text.find('\n', pos);
    if (e == std::string_view::npos) e = text.size();
    std::string_view ln = text.substr(pos, e - pos);
    pos = e + 1;
    ++line;
    if (std::size_t h = ln.find('#'); h != std::string_view::npos) ln = ln.substr(0, h);
    int c = 0;
    std::size_t i = 0;
    while (i < ln.size()) {
      while (i < ln.size() && (ln[i] == ' ' || ln[i] == '\t' || ln[i] == ',' || ln[i] == '\r')) ++i;
      if (i >= ln.size()) break;
      std::size_t j = i;
      while (j < ln.size() && ln[j] != ' ' && ln[j] != '\t' && ln[j] != ',' && ln[j] != '\r') ++j;
      double v;
      auto r = std::from_chars(ln.data() + i, ln.data() + j, v);
      if (r.ec != std::errc() || r.ptr != ln.data() + j)
        fail(path, "line " + std::to_string(line) + ": '" + std::string(ln.substr(i, j - i)) + "' is not a number");
      out.push_back(v);
      ++c;
      i = j;
    }
    if (c == 0) continue;
    if (cols < 0) cols = c;
    if (c != cols)
      fail(path, "line " + std::to_string(line) + ": expected " + std::to_string(cols) + " numbers, found " + std::to_string(c));
  }
  if (cols < 0) fail(path, "no samples");
  return out;
}

int run_gmm(cli::Args& a) {
  std::string path = a.positional("SAMPLES.txt");
  long long k = a.take_int("--k", 0);
  long long kmax = a.take_int("--kmax", 8);
  bool incremental = a.take_flag("--incremental");
  bool weighted = a.take_flag("--weights");
  cluster::GmmOptions o;
  o.seed = std::uint64_t(a.take_int("--seed", 1));
  o.max_iter = int(a.take_int("--max-iter", 200));
  o.tol = a.take_double("--tol", 1e-7);
  o.reg_covar = a.take_double("--reg", 1e-6);
  a.finish();
  int cols = 0;
  std::vector<double> raw = read_rows(path, cols);
  const int d = weighted ? cols - 1 : cols;
  if (d < 1) fail(path, "--weights needs at least two columns");
  const std::size_t n = raw.size() / cols;
  std::vector<double> x(n * d), w;
  if (weighted) w.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    for (int c = 0; c < d; ++c) x[i * d + c] = raw[i * cols + c];
    if (weighted) w[i] = raw[i * cols + d];
  }
  cluster::SampleView s{x.data(), weighted ? w.data() : nullptr, n, d};
  double t0 = wall_seconds();
  cluster::GmmResult r;
  std::vector<double> bics;
  if (k > 0) {
    r = cluster::gmm_fit(s, int(k), o);
  } else if (incremental) {
    cluster::GmmSplitOptions so;
    so.k_max = int(kmax);
    r = cluster::gmm_fit_incremental(s, so, o);
  } else {
    cluster::GmmSelection sel = cluster::gmm_select_bic(s, int(kmax), o);
    r = sel.best;
    bics = sel.bic;
  }
  double t = wall_seconds() - t0;
  const cluster::Gmm& m = r.model;
  std::printf("samples: %zu  dimension: %d%s\n", n, d, weighted ? "  (weighted)" : "");
  std::printf("k: %d\n", m.k);
  for (int c = 0; c < m.k; ++c) {
    std::printf("component %d\n  weight: %.10g\n  mean:  ", c, m.weights[c]);
    for (int j = 0; j < d; ++j) std::printf(" %.10g", m.means[c * d + j]);
    std::printf("\n  covariance:\n");
    for (int r0 = 0; r0 < d; ++r0) {
      std::printf("   ");
      for (int j = 0; j < d; ++j) std::printf(" %.10g", m.covs[(std::size_t(c) * d + r0) * d + j]);
      std::printf("\n");
    }
  }
  std::printf("avg log-likelihood: %.12g\n", r.avg_loglik);
  std::printf("bic: %.10g\n", r.bic);
  for (std::size_t q = 0; q < bics.size(); ++q) std::printf("bic k=%zu: %.10g\n", q + 1, bics[q]);
  std::printf("iterations: %d%s  time: %.3f s\n", r.iterations, r.converged ? " (converged)" : "", t);
  return 0;
}

cli::Registrar reg{{"gmm", "SAMPLES.txt [--k K | --kmax 8] [--incremental] [--weights] [--seed S] [--max-iter N] [--tol T] [--reg R]",
                    "Gaussian mixture by EM (full covariance; BIC picks k when --k is omitted)", run_gmm}};

}  // namespace
}  // namespace vseg
