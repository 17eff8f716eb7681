// Benchmark of the whole `vseg run` at clinical sizes (issue 19): a CT resampled to several
// grids, one `vseg run` process per grid, each step's wall time, its time per voxel and the
// peak resident set after it, so that a step that does not scale linearly shows.
//
//   bench_pipeline [--input FILE (default data/Cranium.inv3)]
//                  [--sizes 256x256x108,512x512x216,512x512x432] [--interpolation linear]
//                  [--work DIR (default a fresh directory under /tmp)] [--keep]
//                  [--vseg PATH (default the vseg next to this program)] [-- VSEG-RUN-OPTIONS...]
//
// Wall times on a shared machine follow its load; the CPU seconds (user + system, all
// threads) of each step are the steadier figure, and the load average is printed.
// For each size the input is resampled over its image box (volume/resample.hpp; the input's
// own size is used as read), written as an uncompressed NIfTI of the input's voxel type, and
// `vseg run FILE -o DIR OPTIONS` runs as a child process (stdout and stderr to DIR.log). The
// child's peak RSS and CPU time come from wait4(); the steps from report.json's
// "pipeline_steps" (vseg/pipeline.cpp), and the leaf stages from its "stage_seconds".
// "image + outputs" is every step except the mesher's (initial mesh, adapted mesh, their .vtu
// included) and the classifier's (mesh segmentation): issue 19's 30 s budget.
// Prints the load average before and after (the machine is shared), a table per size set,
// and CSV rows (bench_common.hpp).
#include <sys/resource.h>
#include <sys/wait.h>
#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <filesystem>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "bench_common.hpp"
#include "core/file_util.hpp"
#include "io/json.hpp"
#include "io/volume_io.hpp"
#include "volume/resample.hpp"

using namespace vseg;
using namespace vseg::bench;
namespace fs = std::filesystem;

namespace {

struct RunResult {
  std::array<std::int64_t, 3> dims{};
  double voxels = 0;
  double wall = 0, cpu = 0, peak_mib = 0;
  int status = 0;
  std::vector<std::pair<std::string, double>> steps;       // pipeline_steps: name, seconds
  std::vector<std::pair<std::string, double>> step_peak;   // name, peak RSS MiB after it
  std::vector<std::pair<std::string, double>> step_cpu;    // name, CPU seconds (user + sys)
  std::vector<std::pair<std::string, double>> stages;      // stage_seconds
};

std::array<std::int64_t, 3> parse_dims(const std::string& s) {
  std::array<std::int64_t, 3> d{};
  if (std::sscanf(s.c_str(), "%lldx%lldx%lld", (long long*)&d[0], (long long*)&d[1], (long long*)&d[2]) != 3 ||
      d[0] < 1 || d[1] < 1 || d[2] < 1)
    throw Error("--sizes: expected NXxNYxNZ, got '" + s + "'");
  return d;
}

std::string dims_name(const std::array<std::int64_t, 3>& d) {
  return std::to_string(d[0]) + "x" + std::to_string(d[1]) + "x" + std::to_string(d[2]);
}

template <class T>
void write_as(const std::string& path, const Volume<float>& v) {
  if constexpr (std::is_same_v<T, float>)
    write_volume(path, v);
  else
    write_volume(path, convert_volume<T>(v));
}

// The input resampled to `dims` (or as read when dims are its own), as `path`.
void prepare_input(const AnyVolume& in, const std::array<std::int64_t, 3>& dims, ResampleKernel kernel,
                   const std::string& path) {
  if (grid_of(in).dims == dims) {
    write_volume(path, in);
    return;
  }
  const Volume<float> f = convert_volume<float>(in);
  const Volume<float> r = resample(f, resampled_grid_by_size(f, dims), kernel);
  switch (dtype_of(in)) {
    case DType::u8: write_as<std::uint8_t>(path, r); break;
    case DType::i16: write_as<std::int16_t>(path, r); break;
    case DType::u16: write_as<std::uint16_t>(path, r); break;
    case DType::i32: write_as<std::int32_t>(path, r); break;
    case DType::f32: write_as<float>(path, r); break;
    case DType::f64: write_as<double>(path, r); break;
  }
}

RunResult run_child(const std::string& vseg, const std::string& input, const std::string& outdir,
                    const std::vector<std::string>& extra) {
  RunResult res;
  std::vector<std::string> args = {vseg, "run", input, "-o", outdir};
  args.insert(args.end(), extra.begin(), extra.end());
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  const std::string log = outdir + ".log";
  std::fflush(stdout);
  const double t0 = now_seconds();
  const pid_t pid = fork();
  if (pid < 0) throw Error("fork failed");
  if (pid == 0) {
    const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd >= 0) {
      dup2(fd, 1);
      dup2(fd, 2);
    }
    execv(argv[0], argv.data());
    _exit(127);
  }
  int status = 0;
  rusage ru{};
  wait4(pid, &status, 0, &ru);
  res.wall = now_seconds() - t0;
  res.status = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  res.cpu = double(ru.ru_utime.tv_sec + ru.ru_stime.tv_sec) + 1e-6 * double(ru.ru_utime.tv_usec + ru.ru_stime.tv_usec);
  res.peak_mib = double(ru.ru_maxrss) / 1024.0;
  if (res.status != 0) return res;
  const Json report = Json::parse(read_file_text(outdir + "/report.json"), outdir + "/report.json");
  for (const Json& s : report.at("pipeline_steps").items()) {
    res.steps.emplace_back(s.at("step").as_string(), s.at("seconds").as_number());
    res.step_peak.emplace_back(s.at("step").as_string(), s.at("peak_rss_mib").as_number());
    res.step_cpu.emplace_back(s.at("step").as_string(), s.find("cpu_seconds") ? s.at("cpu_seconds").as_number() : -1);
  }
  for (const auto& [k, v] : report.at("stage_seconds").members()) res.stages.emplace_back(k, v.as_number());
  return res;
}

bool is_method_step(const std::string& s) {
  return s == "initial mesh" || s == "adapted mesh" || s == "mesh segmentation" || s == "sliver removal";
}

double lookup(const std::vector<std::pair<std::string, double>>& v, const std::string& k, double def = -1) {
  for (const auto& [n, x] : v)
    if (n == k) return x;
  return def;
}

}  // namespace

int main(int argc, char** argv) {
  std::string input = std::string(VSEG_SOURCE_DIR) + "/data/Cranium.inv3";
  std::string sizes = "256x256x108,512x512x216,512x512x432";
  std::string work, vseg_path, interp = "linear";
  bool keep = false;
  std::vector<std::string> extra;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "bench_pipeline: %s needs a value\n", a.c_str());
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--input") input = value();
    else if (a == "--sizes") sizes = value();
    else if (a == "--work") work = value();
    else if (a == "--vseg") vseg_path = value();
    else if (a == "--interpolation") interp = value();
    else if (a == "--keep") keep = true;
    else if (a == "--") {
      for (++i; i < argc; ++i) extra.push_back(argv[i]);
    } else {
      std::fprintf(stderr, "bench_pipeline: unknown option %s\n", a.c_str());
      return 2;
    }
  }
  if (vseg_path.empty()) vseg_path = (fs::read_symlink("/proc/self/exe").parent_path() / "vseg").string();
  if (work.empty()) work = (fs::temp_directory_path() / ("bench_pipeline_" + std::to_string(getpid()))).string();
  fs::create_directories(work);
  const bool own_work = !keep;
  try {
    const ResampleKernel kernel = parse_resample_kernel(interp);
    std::vector<std::array<std::int64_t, 3>> dims;
    std::stringstream ss(sizes);
    for (std::string s; std::getline(ss, s, ',');) dims.push_back(parse_dims(s));
    std::printf("bench_pipeline: %s, sizes %s (%s), vseg run options:", input.c_str(), sizes.c_str(), interp.c_str());
    for (const std::string& e : extra) std::printf(" %s", e.c_str());
    std::printf("\nload before: %s\n", shell_line("cat /proc/loadavg").c_str());
    std::vector<RunResult> runs;
    {
      for (const auto& d : dims) {
        const std::string name = dims_name(d);
        const std::string file = work + "/in_" + name + ".nii";
        {
          const AnyVolume in = read_volume(input);
          prepare_input(in, d, kernel, file);
        }
        std::printf("running vseg run on %s ...\n", name.c_str());
        RunResult r = run_child(vseg_path, file, work + "/run_" + name, extra);
        r.dims = d;
        r.voxels = double(d[0]) * double(d[1]) * double(d[2]);
        if (r.status != 0) std::printf("  vseg run exited %d (log: %s/run_%s.log)\n", r.status, work.c_str(), name.c_str());
        runs.push_back(std::move(r));
        std::error_code ec;
        fs::remove(file, ec);
      }
    }
    std::printf("load after: %s\n\n", shell_line("cat /proc/loadavg").c_str());

    // Steps: wall and CPU seconds, CPU ns per voxel and the peak RSS after the step, per size.
    std::printf("%-24s", "step");
    for (const RunResult& r : runs) std::printf(" | %-37s", dims_name(r.dims).c_str());
    std::printf("\n%-24s", "");
    for (std::size_t q = 0; q < runs.size(); ++q) std::printf(" | %7s %7s %10s %9s", "wall s", "CPU s", "CPU ns/vox", "peak MiB");
    std::printf("\n");
    std::vector<std::string> names;
    for (const RunResult& r : runs)
      for (const auto& [n, s] : r.steps)
        if (std::find(names.begin(), names.end(), n) == names.end()) names.push_back(n);
    for (const std::string& n : names) {
      std::printf("%-24s", n.c_str());
      for (const RunResult& r : runs) {
        const double s = lookup(r.steps, n), c = lookup(r.step_cpu, n);
        if (s < 0) std::printf(" | %37s", "-");
        else std::printf(" | %7.2f %7.2f %10.1f %9.0f", s, c, 1e9 * c / r.voxels, lookup(r.step_peak, n));
      }
      std::printf("\n");
    }
    std::printf("%-24s", "image + outputs");
    for (const RunResult& r : runs) {
      double s = 0, c = 0;
      for (const auto& [n, x] : r.steps)
        if (!is_method_step(n)) s += x, c += lookup(r.step_cpu, n);
      std::printf(" | %7.2f %7.2f %10.1f %9s", s, c, 1e9 * c / r.voxels, "");
    }
    std::printf("\n%-24s", "whole run");
    for (const RunResult& r : runs) std::printf(" | %7.2f %7.2f %10.1f %9.0f", r.wall, r.cpu, 1e9 * r.cpu / r.voxels, r.peak_mib);
    std::printf("\n%-24s", "peak bytes / voxel");
    for (const RunResult& r : runs) std::printf(" | %37.1f", r.peak_mib * 1048576.0 / r.voxels);
    std::printf("\n\nleaf stages (report.json stage_seconds; nested stages are inside their parents):\n");
    std::vector<std::string> st;
    for (const RunResult& r : runs)
      for (const auto& [n, s] : r.stages)
        if (std::find(st.begin(), st.end(), n) == st.end()) st.push_back(n);
    for (const std::string& n : st) {
      std::printf("  %-28s", n.c_str());
      for (const RunResult& r : runs) {
        const double s = lookup(r.stages, n);
        if (s < 0) std::printf(" | %19s", "-");
        else std::printf(" | %8.2f %9.1f ns", s, 1e9 * s / r.voxels);
      }
      std::printf("\n");
    }
    std::printf("\n");
    print_csv_header();
    for (const RunResult& r : runs) {
      const std::string in = fs::path(input).filename().string() + "@" + dims_name(r.dims);
      const Context& c = context();
      auto row = [&](const std::string& phase, double sec, double mib) {
        std::printf("csv,%s,%s,\"%s\",\"%s\",-O3,%s,0,%s,%.0f,bench_pipeline/%s,%.6f,%.1f\n", c.sha.c_str(),
                    c.date.c_str(), c.cpu.c_str(), c.compiler.c_str(), shell_line("nproc").c_str(), in.c_str(),
                    r.voxels, phase.c_str(), sec, mib);
      };
      for (std::size_t q = 0; q < r.steps.size(); ++q) row(r.steps[q].first, r.steps[q].second, r.step_peak[q].second);
      row("whole run", r.wall, r.peak_mib);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_pipeline: %s\n", e.what());
    return 2;
  }
  if (own_work) {
    std::error_code ec;
    fs::remove_all(work, ec);
  }
  return 0;
}
