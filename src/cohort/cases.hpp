// The cases of a study (`vseg cohort`): found in a directory or read from a list file, each
// with its name, its input, the truth labels beside it (if any) and an estimate of its size
// that sets the memory its job asks for.
//
// A directory: every volume file (io/volume_io.hpp's read formats) and every DICOM series
// directory in it (a subdirectory holding a file with the DICM preamble or a .dcm name) is
// a case. Not cases: hidden entries, .json files (sidecars), a .raw whose .mhd or .nhdr
// header sits beside it, and a <stem>_labels.<ext> file when <stem> is a case: that file is
// the case's truth. A list file: one path per line (relative paths from the list's folder;
// blank lines and lines starting with '#' skipped); a missing path is an error.
// The case name is the file name without its volume extension (the folder name for DICOM),
// characters other than [A-Za-z0-9._-] replaced by '_'; two cases of one name are an error.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

namespace vseg {

struct CohortCase {
  std::string name;            // unique, [A-Za-z0-9._-]+
  std::string input;           // absolute path: volume file or DICOM directory
  std::string truth;           // absolute path of the labels beside it; "" when none
  std::uint64_t voxels = 0;    // from the NIfTI header, else estimated from the bytes on disk
  bool voxels_from_header = false;
  int mem_mb = 0;              // cohort_mem_mb(voxels)
};

struct CaseList {
  std::vector<CohortCase> cases;  // sorted by name
  std::vector<std::string> skipped;  // "path: why", entries of a directory that are not cases
};

// Throws vseg::Error naming the path: INPUTS neither a directory nor a readable list file,
// a listed path missing, two cases of one name, no case at all.
CaseList find_cohort_cases(const std::string& inputs, const std::string& skip_dir = "");

std::string cohort_case_name(const std::string& path);  // "a/ct 01.nii.gz" -> "ct_01"
// "<stem>_labels<ext>" beside a volume file (any read extension), "" when there is none.
std::string truth_beside(const std::string& path);
// Voxel count: NIfTI dims from the (gzip'd) header; otherwise the bytes on disk (all files
// of a DICOM directory) / 2, or the bytes themselves for a .gz file. Never throws: a file
// whose header cannot be read gets the estimate from its size (its job will fail and say why).
std::uint64_t estimate_voxels(const std::string& path, bool* from_header = nullptr);
// Memory a `vseg run` of that many voxels asks for: 256 MB + 100 bytes per voxel
// (above the peak_rss_mib of report.json's pipeline steps on the sample CT and DICOM series
// and on the phantoms of tools/test_cohort.sh: the margin covers meshes denser than theirs).
int cohort_mem_mb(std::uint64_t voxels);

}  // namespace vseg
