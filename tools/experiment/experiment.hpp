// tools/run_experiment's program (issue 15): the thesis's chapter 6 rerun on this machine.
// Parts: surface (6.1 accuracy and 6.2 quality, from the same runs), segmented (6.3, meshing
// labelled data), ct (6.3, CT segmentation). Each part calls the `vseg` binary for the
// method's runs (`vseg phantom`, `vseg run`, `vseg mesh`), measures their outputs with the
// project's own code (surface distances, quality, label scores), writes its CSVs, figures
// (SVG plots of src/report, PNG renders of surface/render) and a section of the report.
#pragma once
#include <cstdint>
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

struct Context {
  std::string vseg;          // the vseg binary
  std::string out;           // DIR
  std::string source;        // the source tree (data/, git)
  bool quick = false;
  int threads = 2;
  std::uint64_t seed = 1;
  std::vector<Claim> claims;
  std::vector<RunRecord> runs;
  std::vector<std::string> notes;  // lines for the report's header (skipped inputs, ...)

  std::string path(const std::string& rel) const { return out + "/" + rel; }
  // Runs `vseg ARGS` with OMP_NUM_THREADS = threads, stdout and stderr to DIR/logs/<log>.log;
  // throws Error naming the command and the log when it fails. Returns the wall seconds.
  double vseg_run(const std::string& part, const std::string& log, const std::vector<std::string>& args,
                  const std::string& report_json = "");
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
