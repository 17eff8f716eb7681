// Per-stage wall time and progress reporting on stderr.
//
//   StageTimer t("canny");   ... work ...   // on destruction prints "  canny  1.234 s"
//   Progress bar("insert", n);  bar.advance(k);  // one-line bar, only when stderr is a tty
//
// Every finished stage is also appended to a process-wide log (stage_log()) that tools
// write into report.json. set_quiet(true) silences all stderr output of this file.
#pragma once
#include <atomic>
#include <chrono>
#include <cstdint>
#include <string>
#include <vector>

namespace vseg {

void set_quiet(bool quiet);
bool is_quiet();

// Wall-clock seconds since an arbitrary fixed point.
double wall_seconds();

struct StageTime {
  std::string name;
  double seconds = 0;
};
// All stages finished so far in this process, in finishing order.
std::vector<StageTime> stage_log();
void clear_stage_log();

class StageTimer {
 public:
  explicit StageTimer(std::string name);
  ~StageTimer();
  StageTimer(const StageTimer&) = delete;
  StageTimer& operator=(const StageTimer&) = delete;
  double elapsed() const;
  // Ends the stage now (prints and logs it once); returns its seconds.
  double stop();

 private:
  std::string name_;
  double start_;
  int exceptions_at_start_;  // a stage ended by an exception is neither printed nor logged
  bool stopped_ = false;
  double seconds_ = 0;
};

// A one-line progress bar on stderr; thread-safe advance(); redraws at most ~10 times/s.
class Progress {
 public:
  Progress(std::string label, std::uint64_t total);
  ~Progress();
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;
  void advance(std::uint64_t n = 1);
  void finish();

 private:
  void draw(std::uint64_t done);
  std::string label_;
  std::uint64_t total_;
  std::atomic<std::uint64_t> done_{0};
  std::atomic<double> last_draw_{0};
  bool enabled_;
  bool finished_ = false;
};

}  // namespace vseg
