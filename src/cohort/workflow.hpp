// The workflow of a study for Snakemake (`vseg cohort`): OUTDIR/Snakefile, which is the same
// text for every study, and OUTDIR/config.yaml, which holds the study: the vseg binary, the
// `vseg run` options, the threads per case, the Slurm defaults and the cases (input, truth,
// voxels, mem_mb). The Snakefile runs one job per case, `vseg run` into cases/<name>/ followed
// by `vseg cohort-status` (status.json either way, so a failed case does not stop the others),
// and a last rule `vseg cohort-summary` (summary.csv, summary.html, summary_timings.svg).
// Snakemake's rerun triggers (file times, params, the shell code) make reruns incremental:
// nothing reruns when nothing changed, deleting cases/<name>/ reruns that case (and the
// summary), changing run_options or threads in config.yaml reruns every case.
#pragma once
#include <string>
#include <vector>

#include "cohort/cases.hpp"

namespace vseg {

struct CohortConfig {
  std::string vseg;                      // absolute path of the vseg binary the jobs run
  std::vector<std::string> run_options;  // `vseg run` options, one argument per entry
  int threads = 2;                       // per case (Snakemake threads, OMP_NUM_THREADS)
  std::string truth_legend = "head";     // how cohort-status groups truth labels (summary.hpp)
  int runtime_min = 60;                  // Slurm: wall time per case (sbatch -t)
  std::string partition;                 // Slurm: "" = the cluster's default partition
  std::string account;                   // Slurm: "" = Snakemake guesses (or none)
  std::vector<CohortCase> cases;
};

std::string cohort_snakefile();
std::string cohort_config_yaml(const CohortConfig& c);
// A YAML double-quoted scalar ("a \"b\"\\c"), valid for any UTF-8 text.
std::string yaml_quote(const std::string& s);
// Writes OUTDIR/Snakefile and OUTDIR/config.yaml (each atomically), creating OUTDIR.
void write_cohort_workflow(const std::string& outdir, const CohortConfig& c);

}  // namespace vseg
