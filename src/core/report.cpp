#include "core/report.hpp"

#include <unistd.h>

#include <cstdio>
#include <exception>
#include <mutex>

namespace vseg {
namespace {
std::atomic<bool> g_quiet{false};
std::mutex g_log_mutex;
std::vector<StageTime> g_log;
}  // namespace

void set_quiet(bool quiet) { g_quiet = quiet; }
bool is_quiet() { return g_quiet; }

double wall_seconds() {
  using clock = std::chrono::steady_clock;
  return std::chrono::duration<double>(clock::now().time_since_epoch()).count();
}

std::vector<StageTime> stage_log() {
  std::lock_guard<std::mutex> lock(g_log_mutex);
  return g_log;
}
void clear_stage_log() {
  std::lock_guard<std::mutex> lock(g_log_mutex);
  g_log.clear();
}

StageTimer::StageTimer(std::string name)
    : name_(std::move(name)), start_(wall_seconds()), exceptions_at_start_(std::uncaught_exceptions()) {}
StageTimer::~StageTimer() {
  // Unwinding from an error: the tool prints that error as its one line; no stage line.
  if (std::uncaught_exceptions() > exceptions_at_start_) return;
  stop();
}
double StageTimer::elapsed() const { return stopped_ ? seconds_ : wall_seconds() - start_; }
double StageTimer::stop() {
  if (stopped_) return seconds_;
  stopped_ = true;
  seconds_ = wall_seconds() - start_;
  {
    std::lock_guard<std::mutex> lock(g_log_mutex);
    g_log.push_back({name_, seconds_});
  }
  if (!is_quiet()) std::fprintf(stderr, "  %-28s %9.3f s\n", name_.c_str(), seconds_);
  return seconds_;
}

Progress::Progress(std::string label, std::uint64_t total)
    : label_(std::move(label)), total_(total), enabled_(!is_quiet() && isatty(STDERR_FILENO)) {}
Progress::~Progress() { finish(); }

void Progress::advance(std::uint64_t n) {
  std::uint64_t done = done_.fetch_add(n) + n;
  if (!enabled_) return;
  double now = wall_seconds();
  double last = last_draw_.load();
  if (now - last < 0.1 && done < total_) return;
  if (!last_draw_.compare_exchange_strong(last, now)) return;  // another thread draws
  draw(done);
}

void Progress::draw(std::uint64_t done) {
  constexpr int width = 30;
  double frac = total_ ? double(done) / double(total_) : 1.0;
  if (frac > 1) frac = 1;
  int filled = int(frac * width);
  char bar[width + 1];
  for (int i = 0; i < width; ++i) bar[i] = i < filled ? '#' : '.';
  bar[width] = 0;
  std::fprintf(stderr, "\r  %-20s [%s] %5.1f%%", label_.c_str(), bar, 100 * frac);
  std::fflush(stderr);
}

void Progress::finish() {
  if (finished_) return;
  finished_ = true;
  if (!enabled_) return;
  draw(total_);
  std::fprintf(stderr, "\r\033[K");  // clear the line: the stage timer prints the result
  std::fflush(stderr);
}

}  // namespace vseg
