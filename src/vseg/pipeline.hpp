// The vseg pipeline (thesis ch. 5) as far as it is built: the stages of vseg/stages.hpp in
// order, their outputs in OUTDIR, and report.json assembled from their results.
#pragma once
#include <string>

#include "io/json.hpp"
#include "vseg/stages.hpp"

namespace vseg {

// Runs the pipeline on `input` (a volume file, a DICOM directory or "phantom:head"), writes
// into `outdir` (created if needed) and returns the report (also written as
// outdir/report.json).
Json run_pipeline(const std::string& input, const std::string& outdir, const PipelineParams& params);

}  // namespace vseg
