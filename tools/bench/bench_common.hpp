// Shared helpers for tools/bench/bench_*.cpp: repeated timing with medians, peak RSS,
// and CSV rows that carry the context needed to rerun a figure.
//
//   Timing t = time_runs(5, 1, [&] { work(); });         // 1 warm-up, 5 counted runs
//   CsvRow row("bench_surface", "marching_cubes", "ellipsoid_512x512x256", n, threads, seed);
//   row.print(t.median);
#pragma once
#include <omp.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <functional>
#include <string>
#include <vector>

namespace vseg::bench {

struct Timing {
  std::vector<double> seconds;
  double median = 0, min = 0, max = 0;
};

inline double now_seconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

inline Timing time_runs(int runs, int warmup, const std::function<void()>& fn) {
  for (int w = 0; w < warmup; ++w) fn();
  Timing t;
  for (int r = 0; r < runs; ++r) {
    double s = now_seconds();
    fn();
    t.seconds.push_back(now_seconds() - s);
  }
  std::vector<double> v = t.seconds;
  std::sort(v.begin(), v.end());
  if (!v.empty()) {
    t.median = v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
    t.min = v.front();
    t.max = v.back();
  }
  return t;
}

inline double median_of(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}

// Peak resident set size of this process so far, MiB.
inline double peak_rss_mib() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return double(u.ru_maxrss) / 1024.0;
}

inline std::string shell_line(const std::string& cmd) {
  std::string out;
  if (FILE* p = popen(cmd.c_str(), "r")) {
    char buf[256];
    if (fgets(buf, sizeof buf, p)) out = buf;
    pclose(p);
  }
  while (!out.empty() && (out.back() == '\n' || out.back() == '\r')) out.pop_back();
  return out;
}

struct Context {
  std::string sha, date, cpu, compiler;
};

inline const Context& context() {
  static Context c = [] {
    Context x;
#ifdef VSEG_SOURCE_DIR
    x.sha = shell_line(std::string("git -C ") + VSEG_SOURCE_DIR + " rev-parse --short HEAD 2>/dev/null");
#endif
    if (x.sha.empty()) x.sha = "unknown";
    char d[32];
    std::time_t t = std::time(nullptr);
    std::strftime(d, sizeof d, "%Y-%m-%d", std::gmtime(&t));
    x.date = d;
    x.cpu = shell_line("grep -m1 'model name' /proc/cpuinfo | sed 's/.*: //'");
    x.compiler = std::string("gcc ") + __VERSION__;
    return x;
  }();
  return c;
}

// Header of the CSV rows printed by CsvRow::print.
inline void print_csv_header() {
  std::printf("csv,sha,date,cpu,compiler,flags,threads,seed,input,n,phase,seconds,peak_rss_mib\n");
}

struct CsvRow {
  std::string bench, phase, input;
  long long n = 0;
  int threads = 1;
  unsigned long long seed = 0;
  CsvRow(std::string b, std::string ph, std::string in, long long count, int thr, unsigned long long s = 0)
      : bench(std::move(b)), phase(std::move(ph)), input(std::move(in)), n(count), threads(thr), seed(s) {}
  void print(double seconds) const {
    const Context& c = context();
    std::printf("csv,%s,%s,\"%s\",\"%s\",-O3,%d,%llu,%s,%lld,%s/%s,%.6f,%.1f\n", c.sha.c_str(), c.date.c_str(),
                c.cpu.c_str(), c.compiler.c_str(), threads, seed, input.c_str(), n, bench.c_str(), phase.c_str(),
                seconds, peak_rss_mib());
  }
};

// Runs a command through the shell and returns its stdout (for Python peers).
inline std::string run_capture(const std::string& cmd) {
  std::string out;
  if (FILE* p = popen(cmd.c_str(), "r")) {
    char buf[4096];
    std::size_t n;
    while ((n = fread(buf, 1, sizeof buf, p)) > 0) out.append(buf, n);
    pclose(p);
  }
  return out;
}

inline bool has_arg(int argc, char** argv, const char* flag) {
  for (int i = 1; i < argc; ++i)
    if (std::string(argv[i]) == flag) return true;
  return false;
}

}  // namespace vseg::bench
