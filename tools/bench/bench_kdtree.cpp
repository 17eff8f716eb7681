// bench_kdtree: KdTree build time and nearest-query throughput against nanoflann.
//
//   bench_kdtree [--quick] [--n N] [--queries M] [--runs R] [--leaf L] [--nf-leaf L]
//                [--sweep] [--csv FILE]
//
// Inputs (seeded): "uniform" = N points uniform in the unit cube; "clustered" = 90 % of N in a
// thin spherical shell (radius 0.4, noise 0.003) plus 10 % uniform; queries follow the same
// distribution with another seed. Query orders: "random" (as generated) and "spatial"
// (sorted by a 63-bit Morton code, the same order for every method). Methods:
//   ours      loop of KdTree::nearest over the queries, OpenMP dynamic schedule
//   ours_batch KdTree::nearest_batch (orders the queries by leaf itself; time included)
//   nanoflann loop of KDTreeSingleIndexAdaptor::findNeighbors (k = 1), same loop and
//             schedule, the points packed x,y,z (its fastest accessor)
// at 1 and 2 threads. Each figure is the median of R runs after one warm-up run; the three
// query methods run in interleaved rounds so that changing machine load hits them alike. Every run
// checks that our squared distances equal nanoflann's (ids may differ only on exact ties).
// --sweep times single-thread random-order queries for several leaf sizes of both trees.
// Prints a table and CSV rows (also to FILE with --csv, written atomically).
#include <omp.h>
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <functional>
#include <memory>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "core/error.hpp"
#include "core/file_util.hpp"
#include "delaunay/spatial_sort.hpp"
#include "spatial/kdtree.hpp"

#ifdef VSEG_HAVE_NANOFLANN
#include <nanoflann.hpp>
#endif

using namespace vseg;

namespace {

double now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

double peak_rss_mib() {
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  return double(ru.ru_maxrss) / 1024.0;
}

std::string shell_line(const std::string& cmd) {
  std::string out;
  if (FILE* f = popen(cmd.c_str(), "r")) {
    char buf[256];
    if (fgets(buf, sizeof buf, f)) out = buf;
    pclose(f);
  }
  while (!out.empty() && (out.back() == '\n' || out.back() == '\r')) out.pop_back();
  return out;
}

std::string cpu_name() {
  std::ifstream f("/proc/cpuinfo");
  std::string line;
  while (std::getline(f, line))
    if (line.rfind("model name", 0) == 0) {
      auto p = line.find(':');
      std::string s = line.substr(p + 2);
      std::replace(s.begin(), s.end(), ',', ' ');
      return s;
    }
  return "unknown";
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

struct Cloud {
  std::vector<double> x, y, z, xyz;  // SoA for us, packed for nanoflann
  std::size_t size() const { return x.size(); }
  void pack() {
    xyz.resize(3 * x.size());
    for (std::size_t i = 0; i < x.size(); ++i) {
      xyz[3 * i] = x[i]; xyz[3 * i + 1] = y[i]; xyz[3 * i + 2] = z[i];
    }
  }
};

Cloud make_cloud(const std::string& kind, std::size_t n, std::uint64_t seed) {
  Cloud c;
  c.x.resize(n); c.y.resize(n); c.z.resize(n);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::normal_distribution<double> g(0.0, 1.0);
  for (std::size_t i = 0; i < n; ++i) {
    if (kind == "uniform" || u(rng) < 0.1) {
      c.x[i] = u(rng); c.y[i] = u(rng); c.z[i] = u(rng);
    } else {
      double dx = g(rng), dy = g(rng), dz = g(rng);
      double s = (0.4 + 0.003 * g(rng)) / std::sqrt(dx * dx + dy * dy + dz * dz);
      c.x[i] = 0.5 + s * dx; c.y[i] = 0.5 + s * dy; c.z[i] = 0.5 + s * dz;
    }
  }
  c.pack();
  return c;
}


// Reorders the queries along a Morton curve over their bounding box.
Cloud morton_sorted(const Cloud& q) {
  std::size_t m = q.size();
  double lo[3] = {1e300, 1e300, 1e300}, hi[3] = {-1e300, -1e300, -1e300};
  const std::vector<double>* c[3] = {&q.x, &q.y, &q.z};
  for (int a = 0; a < 3; ++a)
    for (double v : *c[a]) { lo[a] = std::min(lo[a], v); hi[a] = std::max(hi[a], v); }
  std::vector<std::pair<std::uint64_t, std::uint32_t>> key(m);
  for (std::size_t i = 0; i < m; ++i) {
    std::uint64_t code = 0;
    for (int a = 0; a < 3; ++a) {
      double t = ((*c[a])[i] - lo[a]) / (hi[a] - lo[a] + 1e-300);
      code |= spread_bits3(std::uint32_t(std::min(t, 1.0) * 2097151.0)) << a;
    }
    key[i] = {code, std::uint32_t(i)};
  }
  std::sort(key.begin(), key.end());
  Cloud s;
  s.x.resize(m); s.y.resize(m); s.z.resize(m);
  for (std::size_t j = 0; j < m; ++j) {
    std::uint32_t i = key[j].second;
    s.x[j] = q.x[i]; s.y[j] = q.y[i]; s.z[j] = q.z[i];
  }
  s.pack();
  return s;
}

#ifdef VSEG_HAVE_NANOFLANN
struct NfAdaptor {
  const double* xyz;
  std::size_t n;
  std::size_t kdtree_get_point_count() const { return n; }
  double kdtree_get_pt(std::size_t i, std::size_t d) const { return xyz[3 * i + d]; }
  template <class B>
  bool kdtree_get_bbox(B&) const { return false; }
};
using NfTree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, NfAdaptor>,
                                                   NfAdaptor, 3, std::uint32_t>;
#endif

struct Row {
  std::string input, method, order, phase;
  std::size_t n = 0, queries = 0;
  int threads = 1, leaf = 0;
  double seconds = 0;
  std::size_t mismatches = 0;
};

struct Ctx {
  std::string sha, date, cpu, compiler, flags;
  std::uint64_t seed = 12345;
  std::vector<Row> rows;
};

void print_csv(const Ctx& c, std::ostream& os) {
  os << "git_sha,date,cpu,compiler,flags,threads,seed,input,n,queries,method,order,leaf,phase,"
        "seconds,queries_per_s,dist_mismatches,peak_rss_mib\n";
  for (const Row& r : c.rows) {
    os << c.sha << ',' << c.date << ',' << c.cpu << ',' << c.compiler << ',' << c.flags << ','
       << r.threads << ',' << c.seed << ',' << r.input << ',' << r.n << ',' << r.queries << ','
       << r.method << ',' << r.order << ',' << r.leaf << ',' << r.phase << ',' << r.seconds
       << ',' << (r.queries ? double(r.queries) / r.seconds : 0.0) << ',' << r.mismatches
       << ',' << peak_rss_mib() << '\n';
  }
}

// Median of `runs` timed calls after one warm-up call.
double time_median(int runs, const std::function<void()>& f) {
  f();
  std::vector<double> t;
  for (int r = 0; r < runs; ++r) {
    double t0 = now();
    f();
    t.push_back(now() - t0);
  }
  return median(t);
}

// Peers timed in interleaved rounds (one warm-up call each, then `runs` rounds calling every
// method once), so a change of machine load hits all of them alike; medians per method.
std::vector<double> time_medians(int runs, const std::vector<std::function<void()>>& fs) {
  for (const auto& f : fs) f();
  std::vector<std::vector<double>> t(fs.size());
  for (int r = 0; r < runs; ++r)
    for (std::size_t k = 0; k < fs.size(); ++k) {
      double t0 = now();
      fs[k]();
      t[k].push_back(now() - t0);
    }
  std::vector<double> med;
  for (auto& v : t) med.push_back(median(v));
  return med;
}

void query_loop_ours(const KdTree& t, const Cloud& q, std::vector<Neighbor>& out, int threads) {
  std::size_t m = q.size();
#pragma omp parallel for schedule(dynamic, 1024) num_threads(threads)
  for (std::size_t i = 0; i < m; ++i) out[i] = t.nearest({q.x[i], q.y[i], q.z[i]});
}

#ifdef VSEG_HAVE_NANOFLANN
void query_loop_nf(const NfTree& t, const Cloud& q, std::vector<Neighbor>& out, int threads) {
  std::size_t m = q.size();
#pragma omp parallel for schedule(dynamic, 1024) num_threads(threads)
  for (std::size_t i = 0; i < m; ++i) {
    std::uint32_t id;
    double d2;
    nanoflann::KNNResultSet<double, std::uint32_t> rs(1);
    rs.init(&id, &d2);
    t.findNeighbors(rs, &q.xyz[3 * i], nanoflann::SearchParams());
    out[i] = {id, d2};
  }
}
#endif

std::size_t count_mismatch(const std::vector<Neighbor>& a, const std::vector<Neighbor>& b) {
  std::size_t bad = 0;
  for (std::size_t i = 0; i < a.size(); ++i) bad += a[i].d2 != b[i].d2;
  return bad;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    std::size_t n = 1000000, m = 10000000;
    int runs = 5, leaf = int(KdTreeOptions{}.leaf_size), nf_leaf = 10;
    bool sweep = false;
    std::string csv_path;
    for (int i = 1; i < argc; ++i) {
      std::string a = argv[i];
      auto next = [&]() -> std::string {
        if (i + 1 >= argc) throw Error("bench_kdtree: " + a + " needs a value");
        return argv[++i];
      };
      if (a == "--quick") { m = 1000000; runs = 3; }
      else if (a == "--n") n = std::stoull(next());
      else if (a == "--queries") m = std::stoull(next());
      else if (a == "--runs") runs = std::stoi(next());
      else if (a == "--leaf") leaf = std::stoi(next());
      else if (a == "--nf-leaf") nf_leaf = std::stoi(next());
      else if (a == "--sweep") sweep = true;
      else if (a == "--csv") csv_path = next();
      else throw Error("bench_kdtree: unknown argument " + a);
    }
    Ctx ctx;
    ctx.sha = shell_line(std::string("git -C ") + VSEG_SOURCE_DIR + " rev-parse --short HEAD 2>/dev/null");
    ctx.date = shell_line("date -u +%Y-%m-%dT%H:%M:%SZ");
    ctx.cpu = cpu_name();
    ctx.compiler = std::string("gcc ") + __VERSION__;
#ifdef NDEBUG
    ctx.flags = "-O3 -DNDEBUG -ffp-contract=off";
#else
    ctx.flags = "debug";
#endif
#ifndef VSEG_HAVE_NANOFLANN
    std::printf("nanoflann not found: only our tree is timed\n");
#endif
    std::printf("bench_kdtree: n=%zu queries=%zu runs=%d (median after warm-up) leaf=%d nanoflann leaf=%d\n",
                n, m, runs, leaf, nf_leaf);
    std::printf("%-10s %-11s %-8s %3s %12s %12s %9s\n", "input", "method", "order", "thr",
                "seconds", "queries/s", "mismatch");

    for (std::string input : {"uniform", "clustered"}) {
      Cloud pts = make_cloud(input, n, ctx.seed);
      Cloud qr = make_cloud(input, m, ctx.seed + 1);
      Cloud qs = morton_sorted(qr);
      std::vector<Neighbor> ref(m), got(m);

      // ---- build ----
      for (int thr : {1, 2}) {
        omp_set_num_threads(thr);
        double s = time_median(runs, [&] {
          KdTree t(pts.x.data(), pts.y.data(), pts.z.data(), n, KdTreeOptions{std::uint32_t(leaf)});
        });
        ctx.rows.push_back({input, "ours", "-", "build", n, 0, thr, leaf, s, 0});
        std::printf("%-10s %-11s %-8s %3d %12.4f %12s %9s\n", input.c_str(), "ours", "build", thr, s, "-", "-");
        std::fflush(stdout);
      }
#ifdef VSEG_HAVE_NANOFLANN
      NfAdaptor ad{pts.xyz.data(), n};
      {
        double s = time_median(runs, [&] {
          NfTree t(3, ad, nanoflann::KDTreeSingleIndexAdaptorParams(std::size_t(nf_leaf)));
        });
        ctx.rows.push_back({input, "nanoflann", "-", "build", n, 0, 1, nf_leaf, s, 0});
        std::printf("%-10s %-11s %-8s %3d %12.4f %12s %9s\n", input.c_str(), "nanoflann", "build", 1, s, "-", "-");
      }
#endif
      omp_set_num_threads(2);

      if (sweep && input == "uniform") {
        std::size_t ms = std::min<std::size_t>(m, 2000000);
        Cloud qsw;
        qsw.x.assign(qr.x.begin(), qr.x.begin() + std::ptrdiff_t(ms));
        qsw.y.assign(qr.y.begin(), qr.y.begin() + std::ptrdiff_t(ms));
        qsw.z.assign(qr.z.begin(), qr.z.begin() + std::ptrdiff_t(ms));
        qsw.pack();
        std::vector<Neighbor> o(ms);
        for (int L : {2, 4, 6, 8, 10, 12, 16, 24, 32}) {
          KdTree t(pts.x.data(), pts.y.data(), pts.z.data(), n, KdTreeOptions{std::uint32_t(L)});
          double s = time_median(runs, [&] { query_loop_ours(t, qsw, o, 1); });
          ctx.rows.push_back({input, "ours", "random", "sweep_query", n, ms, 1, L, s, 0});
          std::printf("sweep ours      leaf %2d  %10.0f queries/s\n", L, double(ms) / s);
        }
#ifdef VSEG_HAVE_NANOFLANN
        for (int L : {4, 8, 10, 12, 16, 20, 32}) {
          NfTree t(3, ad, nanoflann::KDTreeSingleIndexAdaptorParams(std::size_t(L)));
          double s = time_median(runs, [&] { query_loop_nf(t, qsw, o, 1); });
          ctx.rows.push_back({input, "nanoflann", "random", "sweep_query", n, ms, 1, L, s, 0});
          std::printf("sweep nanoflann leaf %2d  %10.0f queries/s\n", L, double(ms) / s);
        }
#endif
      }

      // ---- queries ----
      KdTree ours(pts.x.data(), pts.y.data(), pts.z.data(), n, KdTreeOptions{std::uint32_t(leaf)});
#ifdef VSEG_HAVE_NANOFLANN
      NfTree nf(3, ad, nanoflann::KDTreeSingleIndexAdaptorParams(std::size_t(nf_leaf)));
#endif
      for (const char* order : {"random", "spatial"}) {
        const Cloud& q = std::string(order) == "random" ? qr : qs;
        for (int thr : {1, 2}) {
          auto emit = [&](const char* method, int L, double s, std::size_t bad) {
            ctx.rows.push_back({input, method, order, "query", n, m, thr, L, s, bad});
            std::printf("%-10s %-11s %-8s %3d %12.4f %12.0f %9zu\n", input.c_str(), method, order,
                        thr, s, double(m) / s, bad);
            std::fflush(stdout);
          };
          std::vector<Neighbor> got_nf(m);
          std::vector<std::function<void()>> fs = {
              [&] { query_loop_ours(ours, q, ref, thr); },
              [&] { ours.nearest_batch(q.x.data(), q.y.data(), q.z.data(), m, got.data(), nullptr, thr); },
#ifdef VSEG_HAVE_NANOFLANN
              [&] { query_loop_nf(nf, q, got_nf, thr); },
#endif
          };
          std::vector<double> s = time_medians(runs, fs);
          emit("ours", leaf, s[0], 0);
          emit("ours_batch", leaf, s[1], count_mismatch(ref, got));
#ifdef VSEG_HAVE_NANOFLANN
          emit("nanoflann", nf_leaf, s[2], count_mismatch(ref, got_nf));
#endif
        }
      }
    }

    std::ostringstream csv;
    print_csv(ctx, csv);
    std::printf("\n%s", csv.str().c_str());
    if (!csv_path.empty()) write_file_atomic(csv_path, csv.str());
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 2;
  }
}
