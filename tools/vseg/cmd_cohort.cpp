// vseg cohort INPUTS -o OUTDIR [--threads N] [--run [--cores N] [--slurm [--jobs N]]] [-- RUN OPTIONS]
// A study of many scans as a Snakemake workflow (src/cohort/): the cases of INPUTS (a
// directory or a list file, cohort/cases.hpp) become OUTDIR/config.yaml, beside the
// Snakefile that runs `vseg run` on each into OUTDIR/cases/<name>/ and ends with the summary.
// --run starts Snakemake in OUTDIR (--slurm: its Slurm executor). vseg schedules nothing
// itself, and only this command needs Snakemake.
//
// vseg cohort-status CASEDIR --exit-code N --input IN [--truth T]   (the case rule's last step)
// vseg cohort-summary CASEDIR... -o OUTDIR                          (the summary rule)
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <sys/wait.h>
#include <vector>

#include "cli.hpp"
#include "cohort/cases.hpp"
#include "cohort/summary.hpp"
#include "cohort/workflow.hpp"
#include "core/error.hpp"
#include "core/file_util.hpp"
#include "core/report.hpp"

namespace vseg {
namespace {

namespace fs = std::filesystem;

std::string self_path() {
  std::error_code ec;
  const fs::path p = fs::read_symlink("/proc/self/exe", ec);
  if (ec) throw Error("cannot find the vseg binary's path (/proc/self/exe): " + ec.message());
  return p.string();
}

std::string shell_quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

// The `vseg run` options after "--": parsed against run's own table (so a misspelt option
// fails now, not in every job); -o/--output and --truth are the cohort's to set.
std::vector<std::string> check_run_options(const std::vector<std::string>& opts) {
  const cli::Command* run = nullptr;
  for (const cli::Command& c : cli::commands())
    if (c.name == "run") run = &c;
  if (!run) throw Error("this vseg has no run command");
  for (const std::string& o : opts) {
    const std::string name = o.substr(0, o.find('='));
    if (name == "-o" || name == "--output" || name == "--truth")
      throw Error("vseg run option " + name + ": the cohort sets it (cases/<name>/, the truth beside the case)");
    if (name == "--help" || name == "-h") throw Error("vseg run option " + name + " is not for a cohort");
  }
  try {
    cli::Args a(*run, opts);
    if (auto p = a.positional_opt()) throw Error("unexpected argument '" + *p + "'");
  } catch (const cli::TableError&) {
    throw;
  } catch (const Error& e) {
    throw Error(std::string("vseg run options: ") + e.what());
  }
  return opts;
}

int exit_status(int status) { return status != -1 && WIFEXITED(status) ? WEXITSTATUS(status) : -1; }

int run_cohort(cli::Args& a) {
  const std::string inputs = a.positional("INPUTS");
  std::vector<std::string> run_options;
  while (auto p = a.positional_opt()) run_options.push_back(*p);
  const std::string out = a.take_string("--output");
  CohortConfig c;
  c.threads = int(a.take_int("--threads"));
  c.truth_legend = truth_legend_name(parse_truth_legend(a.take_string("--truth-legend")));
  c.runtime_min = int(a.take_int("--runtime"));
  c.partition = a.take_or("--partition", "");
  c.account = a.take_or("--account", "");
  const bool run = a.take_flag("--run");
  const long long cores = a.take_int("--cores");
  const bool slurm = a.take_flag("--slurm");
  const long long jobs = a.take_int("--jobs");
  a.finish();
  if (c.threads < 1 || c.threads > 1024) throw Error("--threads: must be in 1..1024");
  if (c.runtime_min < 1) throw Error("--runtime: must be >= 1 minute");
  if (cores < 1) throw Error("--cores: must be >= 1");
  if (jobs < 1) throw Error("--jobs: must be >= 1");
  if (slurm && !run) throw Error("--slurm needs --run");
  c.run_options = check_run_options(run_options);
  c.vseg = self_path();
  const CaseList list = find_cohort_cases(inputs, out);
  c.cases = list.cases;
  write_cohort_workflow(out, c);
  if (!is_quiet()) {
    for (const std::string& s : list.skipped) std::fprintf(stderr, "vseg cohort: skipped %s\n", s.c_str());
    int truths = 0;
    for (const CohortCase& k : c.cases) truths += !k.truth.empty();
    std::printf("vseg cohort: %zu cases (%d with a truth beside them) -> %s/Snakefile, %s/config.yaml\n", c.cases.size(),
                truths, out.c_str(), out.c_str());
  }
  if (!run) return 0;
  if (std::system("command -v snakemake >/dev/null 2>&1") != 0)
    throw Error("--run: snakemake is not on PATH (it is needed only by vseg cohort; Debian: apt-get install snakemake)");
  std::string cmd = "cd " + shell_quote(out) + " && snakemake --cores " + std::to_string(cores) + " --keep-going";
  if (slurm) cmd += " --slurm --jobs " + std::to_string(jobs);
  if (!is_quiet()) std::printf("vseg cohort: running in %s: %s\n", out.c_str(), cmd.substr(cmd.find("snakemake")).c_str());
  std::fflush(stdout);
  const int code = exit_status(std::system(cmd.c_str()));
  if (code != 0)
    throw Error("snakemake exited with status " + std::to_string(code) + " (its log: " + out + "/.snakemake/log/)");
  std::vector<std::string> dirs;
  for (const CohortCase& k : c.cases) dirs.push_back((fs::path(out) / "cases" / k.name).string());
  const CohortSummary s = cohort_summary(dirs, "summary_timings.svg");
  std::printf("vseg cohort: %d done, %d failed, %d without a status: %s/summary.html\n", s.done, s.failed, s.missing,
              out.c_str());
  return 0;
}

int run_cohort_status(cli::Args& a) {
  const std::string dir = a.positional("CASEDIR");
  const long long code = a.take_int("--exit-code");
  const std::string input = a.take_string("--input");
  const std::string truth = a.take_or("--truth", "");
  const TruthLegend legend = parse_truth_legend(a.take_string("--truth-legend"));
  a.finish();
  if (!fs::is_directory(dir)) fail(dir, "not a directory");
  const Json s = cohort_case_status(dir, int(code), input, truth, legend);
  write_file_atomic((fs::path(dir) / "status.json").string(), s.dump(2) + "\n");
  return 0;
}

int run_cohort_summary(cli::Args& a) {
  std::vector<std::string> dirs;
  while (auto p = a.positional_opt()) dirs.push_back(*p);
  const std::string out = a.take_string("--output");
  a.finish();
  if (dirs.empty()) throw Error("no case directory given (vseg cohort-summary CASEDIR... -o OUTDIR)");
  const CohortSummary s = cohort_summary(dirs, "summary_timings.svg");
  std::error_code ec;
  fs::create_directories(out, ec);
  const fs::path o(out);
  write_file_atomic((o / "summary_timings.svg").string(), s.svg);
  write_file_atomic((o / "summary.html").string(), s.html);
  write_file_atomic((o / "summary.csv").string(), s.csv);
  if (!is_quiet()) std::printf("vseg cohort-summary: %d done, %d failed, %d without a status\n", s.done, s.failed, s.missing);
  return 0;
}

const cli::Registrar reg_cohort{{
    .name = "cohort",
    .stage = cli::Stage::pipeline,
    .rank = 3,
    .usage = "INPUTS",
    .summary = "a study of many scans as a Snakemake workflow (Snakefile, config.yaml), run here or on Slurm",
    .options =
        {
            cli::required("-o, --output", "DIR", "the workflow's directory: Snakefile, config.yaml, cases/<name>/, summary.*"),
            cli::option("--threads", "N", "2", "threads of each case's vseg run (the job's declared threads)"),
            cli::option("--truth-legend", "NAME", "head",
                        "the truths' labels: head (vseg phantom head's) or overlap (any: each to the tissue it overlaps most)"),
            cli::flag("--run", "run snakemake --keep-going in OUTDIR once the workflow is written"),
            cli::option("--cores", "N", "2", "--run: snakemake --cores N (on Slurm: the cores of the local summary rule)"),
            cli::flag("--slurm", "--run: submit every case to Slurm (Snakemake's --slurm executor)"),
            cli::option("--jobs", "N", "100", "--slurm: at most N jobs queued at once"),
            cli::option("--runtime", "MIN", "60", "Slurm: wall time of each case's job, minutes (config.yaml slurm.runtime)"),
            cli::described("--partition", "NAME", "the cluster's default", "Slurm: partition (config.yaml slurm.partition)"),
            cli::described("--account", "NAME", "none", "Slurm: account (config.yaml slurm.account)"),
        },
    .run = run_cohort,
    .details =
        {"INPUTS: a directory (every volume file and DICOM series folder in it is a case, a",
         "<stem>_labels.<ext> beside a case its truth) or a text file listing paths, one a line.",
         "vseg cohort INPUTS -o DIR [options] -- [vseg run options]: the options after -- go to",
         "every case's vseg run (checked against vseg run --help now, not in every job).",
         "Each case's job asks for mem_mb from its voxel count; config.yaml may be edited; a",
         "rerun redoes only what changed (a deleted case folder, changed run options)."},
}};

const cli::Registrar reg_cohort_status{{
    .name = "cohort-status",
    .stage = cli::Stage::pipeline,
    .rank = 4,
    .usage = "CASEDIR",
    .summary = "a cohort case's status.json after its vseg run (done, or failed with its error line)",
    .options =
        {
            cli::required("--exit-code", "N", "the shell's exit status of the case's vseg run"),
            cli::required("--input", "IN", "the case's input (recorded)"),
            cli::described("--truth", "LABELS", "none", "the truth beside the case: F-measures of soft tissue and bone"),
            cli::option("--truth-legend", "NAME", "head", "the truth's labels: head (the head phantom's) or overlap (any)"),
        },
    .run = run_cohort_status,
}};

const cli::Registrar reg_cohort_summary{{
    .name = "cohort-summary",
    .stage = cli::Stage::pipeline,
    .rank = 5,
    .usage = "CASEDIR...",
    .summary = "summary.csv, summary.html and summary_timings.svg of a cohort's cases",
    .options = {cli::required("-o, --output", "DIR", "where the summary files go")},
    .run = run_cohort_summary,
}};

}  // namespace
}  // namespace vseg
