// Helpers of the experiment program: subprocesses, files, small statistics.
#include <fcntl.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <sstream>
#include <thread>

#include "core/error.hpp"
#include "core/file_util.hpp"
#include "experiment.hpp"
#include "io/png.hpp"

namespace vseg::experiment {

namespace {
// The run records of the task this thread is running (null outside a task).
thread_local std::vector<RunRecord>* tl_task_runs = nullptr;
}  // namespace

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
    // idle OpenMP threads sleep instead of spinning: on a loaded machine a spinning 2-thread team
    // took a 128^3 cone run 7.4 s wall / 4.9 s CPU against 2.5 s / 1.4 s passive (load 8)
    setenv("OMP_WAIT_POLICY", "passive", 0);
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
  (tl_task_runs ? *tl_task_runs : runs).push_back(r);
  return wall;
}

// ---- the job pool ------------------------------------------------------------------------

namespace {
struct Batch {
  std::size_t left = 0;
  std::condition_variable done;
};
struct Item {
  const std::function<void()>* fn = nullptr;
  double cost = 0;
  std::uint64_t seq = 0;
  Batch* batch = nullptr;
  std::vector<RunRecord> runs;
  std::exception_ptr error;
};
}  // namespace

struct JobPool::Impl {
  std::mutex mu;
  std::condition_variable work;
  std::vector<Item*> queue;  // picked by largest cost, then smallest seq
  std::uint64_t next_seq = 0;
  bool stop = false;
  std::vector<std::thread> workers;

  void loop() {
    for (;;) {
      Item* it = nullptr;
      {
        std::unique_lock<std::mutex> lk(mu);
        work.wait(lk, [&] { return stop || !queue.empty(); });
        if (queue.empty()) return;
        auto best = std::min_element(queue.begin(), queue.end(), [](const Item* a, const Item* b) {
          return a->cost != b->cost ? a->cost > b->cost : a->seq < b->seq;
        });
        it = *best;
        queue.erase(best);
      }
      tl_task_runs = &it->runs;
      try {
        (*it->fn)();
      } catch (...) {
        it->error = std::current_exception();
      }
      tl_task_runs = nullptr;
      std::lock_guard<std::mutex> lk(mu);
      if (--it->batch->left == 0) it->batch->done.notify_all();
    }
  }
};

JobPool::JobPool(int workers) : impl_(std::make_unique<Impl>()) {
  for (int i = 0; i < std::max(1, workers); ++i) impl_->workers.emplace_back([this] { impl_->loop(); });
}

JobPool::~JobPool() {
  {
    std::lock_guard<std::mutex> lk(impl_->mu);
    impl_->stop = true;
  }
  impl_->work.notify_all();
  for (std::thread& t : impl_->workers) t.join();
}

void Context::map(const std::vector<std::function<void()>>& tasks, const std::vector<double>& cost) {
  if (cost.size() != tasks.size()) throw Error("map: one cost per task");
  std::vector<Item> items(tasks.size());
  if (!pool || tl_task_runs) {  // no pool, or inside a task (a worker waiting on the pool could deadlock it)
    for (std::size_t i = 0; i < tasks.size(); ++i) {
      std::vector<RunRecord>* outer = tl_task_runs;
      tl_task_runs = &items[i].runs;
      try {
        tasks[i]();
      } catch (...) {
        items[i].error = std::current_exception();
      }
      tl_task_runs = outer;
      if (items[i].error) break;
    }
  } else {
    Batch batch;
    batch.left = tasks.size();
    JobPool::Impl& p = *pool->impl_;
    {
      std::lock_guard<std::mutex> lk(p.mu);
      for (std::size_t i = 0; i < tasks.size(); ++i) {
        items[i].fn = &tasks[i], items[i].cost = cost[i], items[i].seq = p.next_seq++, items[i].batch = &batch;
        p.queue.push_back(&items[i]);
      }
    }
    p.work.notify_all();
    std::unique_lock<std::mutex> lk(p.mu);
    batch.done.wait(lk, [&] { return batch.left == 0; });
  }
  std::vector<RunRecord>& dst = tl_task_runs ? *tl_task_runs : runs;
  for (Item& it : items) dst.insert(dst.end(), it.runs.begin(), it.runs.end());
  for (Item& it : items)
    if (it.error) std::rethrow_exception(it.error);
}

}  // namespace vseg::experiment
