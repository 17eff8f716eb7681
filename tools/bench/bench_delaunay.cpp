// bench_delaunay: 3-D Delaunay construction and relocation, ours against CGAL.
//
//   bench_delaunay [--quick] [--runs R] [--cases uniform,clustered,grid,relocate,equality]
//                  [--min-n N] [--max-n N]   (construction inputs with N_min <= n <= N_max)
//                  [--threads T]             (the parallel column, default 2)
//   bench_delaunay --single N                  (one sequential build of N uniform points,
//                                               no children: for callgrind / perf)
//
// Inputs (fixed seeds): uniform in the unit cube (100k, 1M, 4M); clustered near a surface
// (90% in a sphere shell of radius 0.4, thickness 0.01, 10% uniform; 100k, 1M); integer
// grids 50^3 and 100^3. Each (input, implementation) runs in its own child process (fork):
// it generates the points and builds once as a warm-up; then R rounds, each asking every
// child in turn for one timed build. Times are medians over the rounds; ratios are the
// median over rounds of the ratio within a round (builds run back to back, so a drifting
// machine speed cancels), and the range of the per-round ratios is printed. The parent
// reads each child's peak RSS (wait4), so the implementations' memory is measured
// separately and includes their input arrays (24 bytes/point each). Ours runs
// three times: sequential; with T threads; with T threads in reproducible mode
// (set_threads(T, true): the result is canonicalised, identical for every thread count; the
// canonicalisation is included in the time).
// CGAL: Delaunay_triangulation_3 with Exact_predicates_inexact_constructions_kernel, range
// insert (its own spatial sort), sequential. Equality: the finite tets of both on 100k
// random points, as sorted quadruples of input indices. Relocation: 50k uniform points,
// 1% / 10% / 50% of the vertices moved by N(0, (0.1 h)^2) per coordinate (h the mean
// spacing), rebuild vs local repair.
// Output: a table, then CSV rows
//   csv,sha,date,cpu,compiler,flags,threads,seed,input,n,impl,phase,seconds,peak_rss_bytes
#include <sys/resource.h>
#include <sys/wait.h>
#include <csignal>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <random>
#include <string>
#include <vector>

#include "core/report.hpp"
#include "delaunay/triangulation.hpp"
#include "delaunay/validate.hpp"

#ifdef VSEG_HAVE_CGAL
#include <CGAL/Delaunay_triangulation_3.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Triangulation_vertex_base_with_info_3.h>
#endif

using namespace vseg;

namespace {

constexpr std::uint64_t kSeed = 20261212;

struct Input {
  std::string name;
  std::size_t n;
};

Points make_points(const std::string& name, std::size_t n) {
  Points p;
  p.reserve(n);
  std::mt19937_64 rng(kSeed + n);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  if (name == "uniform") {
    for (std::size_t i = 0; i < n; ++i) p.push_back({u(rng), u(rng), u(rng)});
  } else if (name == "clustered") {
    std::normal_distribution<double> g(0.0, 1.0);
    for (std::size_t i = 0; i < n; ++i) {
      if (i % 10 == 9) {
        p.push_back({u(rng), u(rng), u(rng)});
        continue;
      }
      double x = g(rng), y = g(rng), z = g(rng);
      const double r = std::sqrt(x * x + y * y + z * z);
      const double R = 0.4 + 0.01 * (u(rng) - 0.5);
      p.push_back({0.5 + R * x / r, 0.5 + R * y / r, 0.5 + R * z / r});
    }
  } else {  // grid: n = side^3
    const int side = int(std::lround(std::cbrt(double(n))));
    for (int k = 0; k < side; ++k)
      for (int j = 0; j < side; ++j)
        for (int i = 0; i < side; ++i) p.push_back({double(i), double(j), double(k)});
  }
  return p;
}

struct Measure {
  double seconds = 0;             // median
  double phase[4] = {0, 0, 0, 0};  // sort, locate, cavity, fill (ours, median run)
  double tets = 0;
  double rss = 0;  // bytes, set by the parent
  double extra = 0;
};

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0 : v[v.size() / 2];
}

// Runs fn in a child process; returns what it wrote and the child's peak RSS.
// Runs fn() in a child process (fork) and returns its Measure with the child's peak RSS.
template <class Fn>
Measure in_child(Fn fn) {
  int fd[2];
  if (pipe(fd) != 0) return {};
  std::fflush(stdout);
  const pid_t pid = fork();
  if (pid == 0) {
    close(fd[0]);
    Measure m = fn();
    if (write(fd[1], &m, sizeof m) != ssize_t(sizeof m)) _exit(1);
    _exit(0);
  }
  close(fd[1]);
  Measure m;
  if (read(fd[0], &m, sizeof m) != ssize_t(sizeof m)) m.seconds = -1;
  close(fd[0]);
  int status = 0;
  struct rusage ru {};
  wait4(pid, &status, 0, &ru);
  m.rss = double(ru.ru_maxrss) * 1024.0;
  return m;
}

// One timed build, as a child process reports it.
struct Run {
  double seconds = 0;
  double phase[4] = {0, 0, 0, 0};  // sort, locate, cavity, fill (ours)
  double tets = 0, deferred = 0;
};

// A child process that prepares an input (points, one warm-up build), then does one timed
// build each time the parent asks. Keeping the children alive lets the implementations'
// runs alternate (ours, ours T-thr, ours repro, CGAL, ours, ...): on a shared machine whose
// speed drifts over minutes, the ratio of two builds run back to back is far steadier than
// the ratio of two medians taken at different times. Each child's peak RSS (wait4) is its
// own: input arrays plus the largest triangulation, nothing of the other implementation.
class Worker {
 public:
  template <class Prepare>  // Prepare() -> a callable returning Run
  explicit Worker(Prepare prepare) {
    int cmd[2], res[2];
    if (pipe(cmd) != 0 || pipe(res) != 0) return;
    std::fflush(stdout);
    pid_ = fork();
    if (pid_ == 0) {
      close(cmd[1]);
      close(res[0]);
      auto run = prepare();
      run();  // warm-up
      char c;
      while (read(cmd[0], &c, 1) == 1 && c == 1) {  // 0: quit (EOF may never come: later
                                                      // children hold copies of this pipe)
        const Run r = run();
        if (write(res[1], &r, sizeof r) != ssize_t(sizeof r)) _exit(1);
      }
      _exit(0);
    }
    close(cmd[0]);
    close(res[1]);
    cmd_ = cmd[1];
    res_ = res[0];
  }
  Run run() {
    Run r;
    r.seconds = -1;
    const char c = 1;
    if (pid_ <= 0 || write(cmd_, &c, 1) != 1 || read(res_, &r, sizeof r) != ssize_t(sizeof r)) r.seconds = -1;
    return r;
  }
  double finish() {  // ends the child; its peak RSS in bytes
    if (pid_ <= 0) return 0;
    const char quit = 0;
    if (write(cmd_, &quit, 1) != 1) kill(pid_, SIGKILL);
    close(cmd_);
    close(res_);
    int status = 0;
    struct rusage ru {};
    wait4(pid_, &status, 0, &ru);
    pid_ = -1;
    return double(ru.ru_maxrss) * 1024.0;
  }

 private:
  pid_t pid_ = -1;
  int cmd_ = -1, res_ = -1;
};

// threads > 1: parallel rounds; reproducible: canonicalize() at the end (timed).
auto prepare_ours(const std::string& name, std::size_t n, int threads, bool reproducible) {
  return [=] {
    return [p = make_points(name, n), threads, reproducible] {
      const double t0 = wall_seconds();
      Triangulation tri;
      tri.set_threads(threads, reproducible);
      tri.insert_points(p);
      Run r;
      r.seconds = wall_seconds() - t0;
      r.phase[0] = tri.times.sort;
      r.phase[1] = tri.times.locate;
      r.phase[2] = tri.times.cavity;
      r.phase[3] = tri.times.fill;
      r.tets = double(tri.num_tets());
      r.deferred = double(tri.times.deferred);
      return r;
    };
  };
}

#ifdef VSEG_HAVE_CGAL
using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using CgalDt = CGAL::Delaunay_triangulation_3<K>;
using CgalVb = CGAL::Triangulation_vertex_base_with_info_3<std::uint32_t, K>;
using CgalTds = CGAL::Triangulation_data_structure_3<CgalVb, CGAL::Delaunay_triangulation_cell_base_3<K>>;
using CgalDtInfo = CGAL::Delaunay_triangulation_3<K, CgalTds>;

auto prepare_cgal(const std::string& name, std::size_t n) {
  return [=] {
    std::vector<K::Point_3> pts;
    const Points p = make_points(name, n);
    pts.reserve(n);
    for (std::size_t i = 0; i < n; ++i) pts.emplace_back(p.x[i], p.y[i], p.z[i]);
    return [pts = std::move(pts)] {
      const double t0 = wall_seconds();
      CgalDt dt(pts.begin(), pts.end());
      Run r;
      r.seconds = wall_seconds() - t0;
      r.tets = double(dt.number_of_finite_cells());
      return r;
    };
  };
}
#endif

std::string shell(const char* cmd) {
  std::string out;
  if (FILE* f = popen(cmd, "r")) {
    char buf[256];
    while (std::fgets(buf, sizeof buf, f)) out += buf;
    pclose(f);
  }
  while (!out.empty() && (out.back() == '\n' || out.back() == ' ')) out.pop_back();
  return out;
}

struct Csv {
  std::string sha, date, cpu, compiler, flags = "-O3 -DNDEBUG -ffp-contract=off";
  std::vector<std::string> rows;
  void add(const std::string& input, std::size_t n, const std::string& impl, const std::string& phase, double s,
           double rss, int threads = 1) {
    char buf[512];
    std::snprintf(buf, sizeof buf, "csv,%s,%s,%s,%s,%s,%d,%llu,%s,%zu,%s,%s,%.6f,%.0f", sha.c_str(), date.c_str(),
                  cpu.c_str(), compiler.c_str(), flags.c_str(), threads, (unsigned long long)kSeed, input.c_str(), n,
                  impl.c_str(), phase.c_str(), s, rss);
    rows.push_back(buf);
  }
};

}  // namespace

int main(int argc, char** argv) {
  bool quick = false;
  int runs = 5;
  std::string cases = "uniform,clustered,grid,equality,relocate";
  std::size_t min_n = 0, max_n = ~std::size_t(0);
  int threads = 2;
  std::size_t single = 0;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--quick")) quick = true;
    else if (!std::strcmp(argv[i], "--single") && i + 1 < argc) single = std::size_t(std::atoll(argv[++i]));
    else if (!std::strcmp(argv[i], "--runs") && i + 1 < argc) runs = std::max(1, std::atoi(argv[++i]));
    else if (!std::strcmp(argv[i], "--cases") && i + 1 < argc) cases = argv[++i];
    else if (!std::strcmp(argv[i], "--min-n") && i + 1 < argc) min_n = std::size_t(std::atoll(argv[++i]));
    else if (!std::strcmp(argv[i], "--max-n") && i + 1 < argc) max_n = std::size_t(std::atoll(argv[++i]));
    else if (!std::strcmp(argv[i], "--threads") && i + 1 < argc) threads = std::max(2, std::atoi(argv[++i]));
    else {
      std::fprintf(stderr, "usage: bench_delaunay [--quick] [--runs R] [--cases uniform,clustered,grid,equality,relocate] [--min-n N] [--max-n N] [--threads T]\n"
                           "       bench_delaunay --single N\n");
      return 2;
    }
  }
  if (single > 0) {  // the points of the "uniform" input of that size, one build
    const Points p = make_points("uniform", single);
    const double t0 = wall_seconds();
    Triangulation tri;
    tri.set_threads(1, false);
    tri.insert_points(p);
    std::printf("uniform %zu: %.3f s, %zu tets (sort %.3f locate %.3f cavity %.3f fill %.3f)\n", single,
                wall_seconds() - t0, tri.num_tets(), tri.times.sort, tri.times.locate, tri.times.cavity, tri.times.fill);
    return 0;
  }
  auto want = [&](const char* c) { return cases.find(c) != std::string::npos; };
  Csv csv;
  csv.sha = shell("git -C " VSEG_SOURCE_DIR " rev-parse --short HEAD 2>/dev/null");
  {
    char buf[64];
    std::time_t now = std::time(nullptr);
    std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&now));
    csv.date = buf;
  }
  csv.cpu = shell("grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ *//; s/,/ /g'");
  csv.compiler = std::string("gcc ") + __VERSION__;
  std::printf("bench_delaunay: median of %d rounds after a warm-up; one process per implementation, their builds "
              "alternating; %s\n", runs, csv.cpu.c_str());
  std::printf("(the machine may be shared: compare the ratios, medians of per-round ratios, not absolute times)\n\n");

  std::vector<Input> inputs;
  if (want("uniform")) {
    inputs.push_back({"uniform", 100000});
    inputs.push_back({"uniform", 1000000});
    if (!quick) inputs.push_back({"uniform", 4000000});
  }
  if (want("clustered")) {
    inputs.push_back({"clustered", 100000});
    if (!quick) inputs.push_back({"clustered", 1000000});
  }
  if (want("grid")) {
    inputs.push_back({"grid", 125000});
    if (!quick) inputs.push_back({"grid", 1000000});
  }
  std::erase_if(inputs, [&](const Input& in) { return in.n < min_n || in.n > max_n; });
  if (!inputs.empty()) {
    std::printf("%-10s %8s | %7s %9s %6s %6s %6s %6s %6s | %7s %6s %6s | %7s %6s | %7s %6s | %6s %6s %6s %6s | %6s %6s\n",
                "input", "n", "1-thr s", "pts/s", "sort", "locate", "cavity", "fill", "B/pt", "T-thr s", "defer%", "B/pt",
                "repro s", "B/pt", "CGAL s", "B/pt", "1/CGAL", "T/CGAL", "R/CGAL", "1/T", "mem 1", "mem T");
    for (const Input& in : inputs) {
      // Four children, then R rounds, each running every implementation once in turn.
      std::vector<Worker> workers;
      workers.emplace_back(prepare_ours(in.name, in.n, 1, false));
      workers.emplace_back(prepare_ours(in.name, in.n, threads, false));
      workers.emplace_back(prepare_ours(in.name, in.n, threads, true));
#ifdef VSEG_HAVE_CGAL
      workers.emplace_back(prepare_cgal(in.name, in.n));
#endif
      const std::size_t W = workers.size();
      std::vector<std::vector<Run>> runs_of(W);
      for (int r = 0; r < runs; ++r)
        for (std::size_t k = 0; k < W; ++k) runs_of[k].push_back(workers[k].run());
      std::vector<double> rss(W);
      for (std::size_t k = 0; k < W; ++k) rss[k] = workers[k].finish();
      auto seconds = [&](std::size_t k) {
        std::vector<double> v;
        for (const Run& r : runs_of[k]) v.push_back(r.seconds);
        return median(v);
      };
      // Ratio x / y: the median over rounds of the ratio within each round.
      auto ratio = [&](std::size_t x, std::size_t y) {
        if (x >= W || y >= W) return 0.0;
        std::vector<double> v;
        for (int r = 0; r < runs; ++r)
          if (runs_of[y][std::size_t(r)].seconds > 0) v.push_back(runs_of[x][std::size_t(r)].seconds / runs_of[y][std::size_t(r)].seconds);
        return median(v);
      };
      const double s1 = seconds(0), sT = seconds(1), sR = seconds(2), sC = W > 3 ? seconds(3) : 0;
      const Run& m1 = *std::find_if(runs_of[0].begin(), runs_of[0].end(), [&](const Run& r) { return r.seconds == s1; });
      const Run& mT = runs_of[1][0];
      csv.add(in.name, in.n, "ours", "total", s1, rss[0]);
      const char* phase_names[4] = {"sort", "locate", "cavity", "fill"};
      for (int i = 0; i < 4; ++i) csv.add(in.name, in.n, "ours", phase_names[i], m1.phase[i], rss[0]);
      csv.add(in.name, in.n, "ours", "total", sT, rss[1], threads);
      csv.add(in.name, in.n, "ours_reproducible", "total", sR, rss[2], threads);
      const double cgal_tets = W > 3 ? runs_of[3][0].tets : 0;
      if (W > 3) csv.add(in.name, in.n, "cgal", "total", sC, rss[3]);
      const std::size_t C = 3;  // CGAL's index (ratios are 0 without it)
      auto mem = [&](std::size_t x) { return W > 3 && rss[3] > 0 ? rss[x] / rss[3] : 0.0; };
      std::printf(
          "%-10s %8zu | %7.3f %9.0f %6.3f %6.3f %6.3f %6.3f %6.0f | %7.3f %6.2f %6.0f | %7.3f %6.0f | %7.3f %6.0f | "
          "%6.2f %6.2f %6.2f %6.2f | %6.2f %6.2f%s%s\n",
          in.name.c_str(), in.n, s1, double(in.n) / s1, m1.phase[0], m1.phase[1], m1.phase[2], m1.phase[3],
          rss[0] / double(in.n), sT, 100.0 * mT.deferred / double(in.n), rss[1] / double(in.n), sR,
          rss[2] / double(in.n), sC, W > 3 ? rss[3] / double(in.n) : 0.0, ratio(0, C), ratio(1, C), ratio(2, C),
          ratio(0, 1), mem(0), mem(1), (cgal_tets > 0 && cgal_tets != m1.tets) ? "  (tet counts differ)" : "",
          (mT.tets != m1.tets || runs_of[2][0].tets != m1.tets) ? "  (1 vs T threads: tet counts differ)" : "");
      std::string spread;
      for (std::size_t k : {std::size_t(0), std::size_t(1)}) {
        if (W <= 3) break;
        std::vector<double> v;
        for (int r = 0; r < runs; ++r) v.push_back(runs_of[k][std::size_t(r)].seconds / runs_of[C][std::size_t(r)].seconds);
        std::sort(v.begin(), v.end());
        char buf[96];
        std::snprintf(buf, sizeof buf, "%s/CGAL per round %.2f-%.2f", k == 0 ? "1-thr" : "T-thr", v.front(), v.back());
        spread += (spread.empty() ? "    (" : "; ") + std::string(buf);
      }
      if (!spread.empty()) std::printf("%s)\n", spread.c_str());
      std::fflush(stdout);
    }
    std::printf(
        "(1-thr: sequential; T-thr: %d threads; repro: %d threads, reproducible (canonicalised, arrays identical to "
        "the canonicalised 1-thread result); CGAL: sequential. Ratios are times or peak RSS: ours / CGAL, 1-thr / "
        "T-thr; B/pt: peak RSS of the process / n, input included; defer%%: points the parallel rounds left to one "
        "thread)\n\n",
        threads, threads);
  }

#ifdef VSEG_HAVE_CGAL
  if (want("equality")) {
    const std::size_t n = 100000;
    const Points p = make_points("uniform", n);
    Triangulation tri(p);
    std::vector<std::array<std::uint32_t, 4>> ours, theirs;
    for (TetId t = 0; t < tri.num_slots(); ++t) {
      if (!tri.is_live(t) || tri.is_ghost(t)) continue;
      std::array<std::uint32_t, 4> q;
      for (int k = 0; k < 4; ++k) q[k] = tri.input_id[tri.tet_v[4 * t + k]];
      std::sort(q.begin(), q.end());
      ours.push_back(q);
    }
    {
      std::vector<std::pair<K::Point_3, std::uint32_t>> pts;
      for (std::size_t i = 0; i < n; ++i) pts.emplace_back(K::Point_3(p.x[i], p.y[i], p.z[i]), std::uint32_t(i));
      CgalDtInfo dt(pts.begin(), pts.end());
      for (auto c = dt.finite_cells_begin(); c != dt.finite_cells_end(); ++c) {
        std::array<std::uint32_t, 4> q;
        for (int k = 0; k < 4; ++k) q[k] = c->vertex(k)->info();
        std::sort(q.begin(), q.end());
        theirs.push_back(q);
      }
    }
    std::sort(ours.begin(), ours.end());
    std::sort(theirs.begin(), theirs.end());
    const bool same = ours == theirs;
    std::printf("tet-set equality with CGAL, %zu uniform points: %s (%zu vs %zu tets)\n\n", n,
                same ? "IDENTICAL" : "DIFFERENT", ours.size(), theirs.size());
    csv.add("uniform_equality", n, "ours_vs_cgal", same ? "identical" : "different", same ? 1.0 : 0.0, 0);
  }
#endif

  if (want("relocate")) {
    const std::size_t n = quick ? 20000 : 50000;
    std::printf("relocation, %zu uniform points, displacement N(0, (0.1 h)^2), h = n^(-1/3):\n", n);
    std::printf("%8s | %10s %10s | %8s\n", "moved", "rebuild s", "local s", "valid");
    for (double fraction : {0.01, 0.1, 0.5}) {
      double secs[2] = {0, 0};
      bool valid = true;
      for (int method = 0; method < 2; ++method) {
        Measure m = in_child([&] {
          const Points p = make_points("uniform", n);
          std::mt19937_64 rng(kSeed + 7);
          std::normal_distribution<double> g(0.0, 0.1 / std::cbrt(double(n)));
          std::vector<double> t;
          Measure r;
          r.extra = 1;
          for (int run = -1; run < runs; ++run) {
            Triangulation tri(p);
            std::vector<VertexId> ids;
            std::vector<double> pos;
            for (VertexId v = 0; v < tri.num_vertices(); ++v)
              if (double(rng() % 1000000) < 1e6 * fraction) {
                ids.push_back(v);
                for (int c = 0; c < 3; ++c) pos.push_back(tri.point(v)[c] + g(rng));
              }
            const double t0 = wall_seconds();
            tri.relocate(ids, pos, method == 0 ? RelocateMethod::Rebuild : RelocateMethod::Local);
            if (run >= 0) t.push_back(wall_seconds() - t0);
            if (run == runs - 1) r.extra = validate(tri).ok() ? 1 : 0;
          }
          r.seconds = median(t);
          return r;
        });
        secs[method] = m.seconds;
        valid = valid && m.extra == 1;
        char label[64];
        std::snprintf(label, sizeof label, "relocate_%g", fraction);
        csv.add(label, n, method == 0 ? "rebuild" : "local", "total", m.seconds, m.rss);
      }
      std::printf("%7.0f%% | %10.3f %10.3f | %8s\n", 100 * fraction, secs[0], secs[1], valid ? "yes" : "NO");
      std::fflush(stdout);
    }
    std::printf("\n");
  }
  for (const auto& r : csv.rows) std::printf("%s\n", r.c_str());
  return 0;
}
