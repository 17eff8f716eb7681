#include "cohort/workflow.hpp"

#include <cstdio>
#include <filesystem>

#include "core/error.hpp"
#include "core/file_util.hpp"

namespace vseg {

std::string cohort_snakefile() {
  return R"SNAKE(# The workflow of a study, written by `vseg cohort`; the study itself is config.yaml.
# One job per case: `vseg run` into cases/<name>/, then `vseg cohort-status`, which writes
# cases/<name>/status.json whether the run succeeded or not (a failed case is recorded with
# its error line and does not stop the others). The last rule writes summary.csv,
# summary.html and summary_timings.svg. Reruns follow Snakemake's triggers: nothing reruns
# when nothing changed; deleting cases/<name>/ reruns that case; changing run_options or
# threads or truth_legend reruns every case (they are params of the job).
import re
import shlex

configfile: "config.yaml"

VSEG = config["vseg"]
CASES = config["cases"]
SLURM = config.get("slurm") or {}
NAMES = sorted(CASES)

wildcard_constraints:
    name="|".join(re.escape(n) for n in NAMES) or "-"

localrules: all, summary


# Every case's status is a target itself: a deleted case folder reruns that case (an
# intermediate file missing below an up-to-date summary would not).
rule all:
    input:
        expand("cases/{name}/status.json", name=NAMES),
        "summary.csv",
        "summary.html",


def case_inputs(wildcards):
    c = CASES[wildcards.name]
    return [c["input"]] + ([c["truth"]] if c.get("truth") else [])


def truth_option(wildcards):
    t = CASES[wildcards.name].get("truth")
    return "--truth " + shlex.quote(t) if t else ""


rule case:
    input:
        case_inputs,
    output:
        "cases/{name}/status.json",
    params:
        vseg=VSEG,
        volume=lambda wildcards: shlex.quote(CASES[wildcards.name]["input"]),
        truth=truth_option,
        options=" ".join(shlex.quote(str(o)) for o in config["run_options"]),
        threads=config["threads"],
        legend=config.get("truth_legend", "head"),
    threads: config["threads"]
    resources:
        mem_mb=lambda wildcards: CASES[wildcards.name]["mem_mb"],
        runtime=SLURM.get("runtime", 60),
        slurm_partition=SLURM.get("partition", ""),
        slurm_account=SLURM.get("account", ""),
    shell:
        "d=cases/{wildcards.name}; mkdir -p $d; rm -f $d/report.json; rc=0; "
        "OMP_NUM_THREADS={params.threads} {params.vseg:q} run {params.volume} -o $d -q {params.truth} {params.options} "
        ">$d/stdout.txt 2>$d/stderr.txt || rc=$?; "
        "{params.vseg:q} cohort-status $d --exit-code $rc --input {params.volume} {params.truth} --truth-legend {params.legend}"


rule summary:
    input:
        expand("cases/{name}/status.json", name=NAMES),
    output:
        "summary.csv",
        "summary.html",
        "summary_timings.svg",
    params:
        vseg=VSEG,
        dirs=" ".join(shlex.quote("cases/" + n) for n in NAMES),
    shell:
        "{params.vseg:q} cohort-summary {params.dirs} -o ."
)SNAKE";
}

std::string yaml_quote(const std::string& s) {
  std::string q = "\"";
  for (unsigned char ch : s) {
    if (ch == '"' || ch == '\\') {
      q += '\\';
      q += char(ch);
    } else if (ch < 0x20 || ch == 0x7f) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\x%02x", ch);
      q += buf;
    } else {
      q += char(ch);
    }
  }
  return q + "\"";
}

std::string cohort_config_yaml(const CohortConfig& c) {
  std::string y;
  y += "# A study for the Snakefile beside it, written by `vseg cohort`.\n";
  y += "# Changing run_options or threads reruns every case; mem_mb is the memory a case's job\n";
  y += "# asks for (256 MB + 100 bytes per voxel), runtime its wall time on Slurm (minutes).\n";
  y += "vseg: " + yaml_quote(c.vseg) + "\n";
  y += "threads: " + std::to_string(c.threads) + "\n";
  y += "# head: truth labels are the head phantom's (vseg phantom head); overlap: any labels, each\n";
  y += "# to the tissue it overlaps most (optimistic).\n";
  y += "truth_legend: " + yaml_quote(c.truth_legend) + "\n";
  y += "run_options: [";
  for (std::size_t i = 0; i < c.run_options.size(); ++i) y += (i ? ", " : "") + yaml_quote(c.run_options[i]);
  y += "]\n";
  y += "slurm:\n";
  y += "  runtime: " + std::to_string(c.runtime_min) + "\n";
  y += "  partition: " + yaml_quote(c.partition) + "\n";
  y += "  account: " + yaml_quote(c.account) + "\n";
  y += "cases:\n";
  for (const CohortCase& k : c.cases) {
    y += "  " + yaml_quote(k.name) + ":\n";
    y += "    input: " + yaml_quote(k.input) + "\n";
    if (!k.truth.empty()) y += "    truth: " + yaml_quote(k.truth) + "\n";
    y += "    voxels: " + std::to_string(k.voxels) + (k.voxels_from_header ? "" : "  # estimated from the bytes on disk") + "\n";
    y += "    mem_mb: " + std::to_string(k.mem_mb) + "\n";
  }
  return y;
}

void write_cohort_workflow(const std::string& outdir, const CohortConfig& c) {
  std::error_code ec;
  std::filesystem::create_directories(outdir, ec);
  if (ec) fail(outdir, "cannot create the directory: " + ec.message());
  write_file_atomic((std::filesystem::path(outdir) / "config.yaml").string(), cohort_config_yaml(c));
  write_file_atomic((std::filesystem::path(outdir) / "Snakefile").string(), cohort_snakefile());
}

}  // namespace vseg
