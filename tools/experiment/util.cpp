// Helpers of the experiment program: subprocesses, files, small statistics.
#include <fcntl.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/error.hpp"
#include "core/file_util.hpp"
#include "experiment.hpp"
#include "io/png.hpp"

namespace vseg::experiment {

std::string num(double v, int decimals) {
  if (!std::isfinite(v)) return "-";
  char b[64];
  std::snprintf(b, sizeof b, "%.*f", decimals, v);
  return b;
}

std::string pct(double fraction, int decimals) { return std::isfinite(fraction) ? num(100 * fraction, decimals) + "%" : "-"; }

void make_dirs(const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw Error(dir + ": cannot create the directory (" + ec.message() + ")");
}

bool file_exists(const std::string& path) { return std::filesystem::exists(path); }

void write_text(const std::string& path, const std::string& text) {
  make_dirs(std::filesystem::path(path).parent_path().string());
  const std::string tmp = path + ".tmp";
  {
    std::ofstream f(tmp, std::ios::binary);
    f << text;
    if (!f) throw Error(path + ": cannot write");
  }
  std::filesystem::rename(tmp, path);
}

void write_table(Context& c, const std::string& name, const report::Table& t) { write_text(c.path(name + ".csv"), t.csv()); }

void write_svg(Context& c, const std::string& name, const std::string& svg) { write_text(c.path(name + ".svg"), svg); }

void write_png_image(const std::string& path, const RgbImage& image) {
  make_dirs(std::filesystem::path(path).parent_path().string());
  write_png(path, image.width, image.height, 3, image.rgb);
}

Json read_json(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw Error(path + ": cannot open");
  std::stringstream ss;
  ss << f.rdbuf();
  return Json::parse(ss.str(), path);
}

double median(std::vector<double> v) { return percentile(std::move(v), 0.5); }

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return std::nan("");
  const std::size_t k = std::min(v.size() - 1, std::size_t(q * double(v.size() - 1) + 0.5));
  std::nth_element(v.begin(), v.begin() + std::ptrdiff_t(k), v.end());
  return v[k];
}

std::vector<double> histogram_fractions(const std::vector<double>& values, double lo, double hi, std::size_t bins) {
  std::vector<double> h(bins, 0.0);
  std::size_t n = 0;
  for (double v : values) {
    if (!std::isfinite(v)) continue;
    const double t = (v - lo) / (hi - lo) * double(bins);
    const std::size_t b = t < 0 ? 0 : std::min(bins - 1, std::size_t(t));
    h[b] += 1, ++n;
  }
  if (n > 0)
    for (double& x : h) x /= double(n);
  return h;
}

std::string shell_output(const std::string& command) {
  FILE* p = popen(command.c_str(), "r");
  if (!p) return "";
  std::string out;
  char buf[4096];
  while (std::size_t n = std::fread(buf, 1, sizeof buf, p)) out.append(buf, n);
  if (pclose(p) != 0) return "";
  while (!out.empty() && (out.back() == '\n' || out.back() == '\r')) out.pop_back();
  return out;
}

double Context::vseg_run(const std::string& part, const std::string& log, const std::vector<std::string>& args,
                         const std::string& report_json) {
  const std::string log_path = path("logs/" + log + ".log");
  make_dirs(std::filesystem::path(log_path).parent_path().string());
  std::string shown = "vseg";
  for (const std::string& a : args) shown += " " + a;
  std::fprintf(stderr, "run_experiment: %s\n", shown.c_str());
  const auto t0 = std::chrono::steady_clock::now();
  const pid_t pid = fork();
  if (pid < 0) throw Error("fork failed for: " + shown);
  if (pid == 0) {
    const int fd = ::open(log_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd >= 0) {
      dup2(fd, 1);
      dup2(fd, 2);
      ::close(fd);
    }
    const std::string t = std::to_string(threads);
    setenv("OMP_NUM_THREADS", t.c_str(), 1);
    std::vector<char*> argv;
    argv.push_back(const_cast<char*>(vseg.c_str()));
    for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    execv(vseg.c_str(), argv.data());
    _exit(127);
  }
  int status = 0;
  struct rusage ru {};
  if (wait4(pid, &status, 0, &ru) < 0) throw Error("wait failed for: " + shown);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0)
    throw Error("'" + shown + "' failed (exit " + std::to_string(WIFEXITED(status) ? WEXITSTATUS(status) : -1) +
                "); its output: " + log_path);
  RunRecord r;
  r.part = part, r.name = log, r.wall_s = wall;
  r.cpu_s = double(ru.ru_utime.tv_sec + ru.ru_stime.tv_sec) + 1e-6 * double(ru.ru_utime.tv_usec + ru.ru_stime.tv_usec);
  if (!report_json.empty() && file_exists(report_json)) {
    const Json j = read_json(report_json);
    if (const Json* s = j.find("stage_seconds")) r.stage_seconds = *s;
  }
  runs.push_back(r);
  return wall;
}

}  // namespace vseg::experiment
