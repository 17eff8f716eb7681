// The results of a study (`vseg cohort`): one status.json per case, written after its
// `vseg run` (`vseg cohort-status`), and the study's summary.csv / summary.html /
// summary_timings.svg over all of them (`vseg cohort-summary`).
//
// status.json: case, input, truth, status ("done" or "failed"), exit_code, error (the run's
// last error line, "" when done), and when done: soft_mm3 and bone_mm3 (voxels of tissues.nii.gz
// labelled soft / bone times the voxel volume), vertices and tets of the final mesh, the
// run's pipeline steps with their wall seconds, seconds_total (their sum), and with a truth
// f_soft / f_bone: the F-measure (Dice) of the tissue against the truth's labels grouped into
// tissues by the legend (TruthLegend).
#pragma once
#include <string>
#include <vector>

#include "io/json.hpp"

namespace vseg {

enum class TruthLegend {
  head,     // the head phantom's labels (HeadLabel), grouped as vseg run scores phantom:head
            // (vseg/stages.hpp head_truth_tissues: air and sinus air, cortical and diploe bone)
  overlap,  // any labels: each to the tissue it overlaps most (volume/label_metrics.hpp's
            // match_labels from the truth's side); optimistic: a truth label the segmentation
            // got wrong moves to the wrong tissue instead of counting against it
};
TruthLegend parse_truth_legend(const std::string& name);  // "head" | "overlap"
const char* truth_legend_name(TruthLegend l);

// The status of the run in case_dir (which holds report.json, tissues.nii.gz, stderr.txt):
// exit_code is the shell's status of `vseg run` (> 128: killed by signal exit_code - 128).
// Never throws for a bad case: a problem reading its outputs makes it "failed" with that error.
Json cohort_case_status(const std::string& case_dir, int exit_code, const std::string& input,
                        const std::string& truth, TruthLegend legend = TruthLegend::head);

struct CohortSummary {
  std::string csv, html, svg;  // summary.csv, summary.html, summary_timings.svg
  int done = 0, failed = 0, missing = 0;
};

// From the status.json of each case directory (a directory without one: status "missing").
// svg_name is the file name summary.html links for the plot.
CohortSummary cohort_summary(const std::vector<std::string>& case_dirs, const std::string& svg_name);

}  // namespace vseg
