// vseg gmm SAMPLES.txt [--classes K | --max-classes 8] [--incremental] [--weights] [--seed 1]
//          [--iterations 200] [--tol 1e-7] [--reg 1e-6]
// Fits a full-covariance Gaussian mixture by EM. SAMPLES.txt: one sample a line, numbers
// separated by blanks or commas, '#' starts a comment; with --weights the last column is
// the sample weight. Without --classes the number of components is chosen by BIC over
// 1..max-classes (or, with --incremental, by splitting the widest component while the gain
// >= 0.001).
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
  const long long k = a.take_int("--classes", 0);
  const long long kmax = a.take_int("--max-classes");
  const bool incremental = a.take_flag("--incremental");
  const bool weighted = a.take_flag("--weights");
  cluster::GmmOptions o;
  o.seed = std::uint64_t(a.take_int("--seed"));
  o.max_iter = int(a.take_int("--iterations"));
  o.tol = a.take_double("--tol");
  o.reg_covar = a.take_double("--reg");
  a.finish();
  if (k < 0 || k > 255) throw Error("--classes must be in 1..255");
  if (kmax < 1 || kmax > 255) throw Error("--max-classes must be in 1..255");
  if (k > 0 && incremental) throw Error("--incremental chooses the number of classes: drop --classes");
  if (o.max_iter < 1) throw Error("--iterations must be >= 1");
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

const cluster::GmmOptions kGmm{};

cli::Registrar reg{{
    .name = "gmm",
    .stage = cli::Stage::baselines,
    .rank = 4,
    .usage = "SAMPLES.txt",
    .summary = "Gaussian mixture by EM, full covariance (§5.3); BIC picks the class count when --classes is omitted",
    .options =
        {
            cli::described("--classes", "K", "BIC over 1..--max-classes", "fit exactly K components"),
            cli::option("--max-classes", "N", "8", "largest class count tried by BIC or --incremental"),
            cli::flag("--incremental", "choose the count by splitting the widest component while the gain >= 0.001"),
            cli::flag("--weights", "the last column of SAMPLES.txt is the sample weight"),
            cli::option("--seed", "S", cli::num(kGmm.seed), "k-means++ seed of the initialisation"),
            cli::option("--iterations", "N", cli::num(kGmm.max_iter), "maximum EM iterations"),
            cli::option("--tol", "T", cli::num(kGmm.tol), "stop when the average log-likelihood gains less than T"),
            cli::option("--reg", "R", cli::num(kGmm.reg_covar), "added to every covariance diagonal after the M-step"),
        },
    .run = run_gmm,
    .details = {"SAMPLES.txt: one sample a line, numbers separated by blanks or commas, '#' starts a comment."},
}};

}  // namespace
}  // namespace vseg
