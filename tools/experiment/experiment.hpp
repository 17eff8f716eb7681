// tools/run_experiment's program (issue 15): the thesis's chapter 6 rerun on this machine.
// Parts: surface (6.1 accuracy and 6.2 quality, from the same runs), segmented (6.3, meshing
// labelled data), ct (6.3, CT segmentation). Each part calls the `vseg` binary for the
// method's runs (`vseg phantom`, `vseg run`, `vseg mesh`), measures their outputs with the
// project's own code (surface distances, quality, label scores), writes its CSVs, figures
// (SVG plots of src/report, PNG renders of surface/render) and a section of the report.
#pragma once
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "core/mesh.hpp"
#include "io/json.hpp"
#include "report/document.hpp"
#include "report/svg_plot.hpp"
#include "surface/render.hpp"

namespace vseg::experiment {

// One claim of chapter 6 set against what this run measured.
struct Claim {
  std::string claim, thesis, ours, verdict;  // verdict: reproduced / not reproduced / beaten / not measured
};

// One `vseg` subprocess: what it was, its wall and CPU time, its report's stage times.
struct RunRecord {
  std::string part, name;
  double wall_s = 0, cpu_s = 0;
  Json stage_seconds;  // object or null
};

class JobPool;

struct Context {
  std::string vseg;          // the vseg binary
  std::string out;           // DIR
  std::string source;        // the source tree (data/, git)
  bool quick = false;
  int threads = 1;           // OpenMP threads of every vseg run and of the in-process measures of a task
  int jobs = 2;              // tasks (vseg runs with their measures) at a time
  JobPool* pool = nullptr;   // shared by the parts; null: every task runs in the caller, one after the other
  std::uint64_t seed = 1;
  std::vector<Claim> claims;
  std::vector<RunRecord> runs;
  std::vector<std::string> notes;  // lines for the report's header (skipped inputs, ...)

  std::string path(const std::string& rel) const { return out + "/" + rel; }
  // Runs `vseg ARGS` with OMP_NUM_THREADS = threads, stdout and stderr to DIR/logs/<log>.log;
  // throws Error naming the command and the log when it fails. Returns the wall seconds. Its
  // record goes to `runs`, or, inside a task of map(), to that task's list (appended to `runs`
  // in task order when the batch ends: the runtime table's order does not depend on timing).
  double vseg_run(const std::string& part, const std::string& log, const std::vector<std::string>& args,
                  const std::string& report_json = "");
  // Runs the independent tasks of one part on the pool (at most `jobs` at a time, across all
  // parts; the largest cost first, ties in task order), waits for all of them, then rethrows
  // the exception of the first failing task by index. A task writes its results into its own
  // slot: nothing a task computes depends on which tasks run beside it.
  void map(const std::vector<std::function<void()>>& tasks, const std::vector<double>& cost);
};

// Workers shared by the parts' drivers (each part runs in a thread of its own and hands its
// tasks to the pool, so that one part's long tail overlaps another's runs).
class JobPool {
 public:
  explicit JobPool(int workers);
  ~JobPool();
  JobPool(const JobPool&) = delete;
  JobPool& operator=(const JobPool&) = delete;
  struct Impl;

 private:
  friend struct Context;
  std::unique_ptr<Impl> impl_;
};

struct Section {
  report::Document doc;
};


Section run_surface_part(Context& c);
Section run_segmented_part(Context& c);
Section run_ct_part(Context& c);

// ---- helpers (util.cpp) ------------------------------------------------------------------
std::string num(double v, int decimals = 3);        // fixed decimals, "-" for NaN
std::string pct(double fraction, int decimals = 1);  // 0.123 -> "12.3%"
void write_text(const std::string& path, const std::string& text);  // atomic
void write_table(Context& c, const std::string& name, const report::Table& t);  // DIR/name.csv
void write_svg(Context& c, const std::string& name, const std::string& svg);   // DIR/name.svg
void write_png_image(const std::string& path, const RgbImage& image);
Json read_json(const std::string& path);
void make_dirs(const std::string& dir);
bool file_exists(const std::string& path);
double median(std::vector<double> v);
double percentile(std::vector<double> v, double q);  // q in [0, 1], nearest rank
// Fractions per bin of `values` over [lo, hi] (values beyond go to the end bins).
std::vector<double> histogram_fractions(const std::vector<double>& values, double lo, double hi, std::size_t bins);
// The output of a shell command (for git and the machine header); "" on failure.
std::string shell_output(const std::string& command);

}  // namespace vseg::experiment
