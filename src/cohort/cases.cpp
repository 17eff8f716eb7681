#include "cohort/cases.hpp"

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "core/error.hpp"
#include "core/file_util.hpp"
#include "io/gzip.hpp"
#include "io/volume_io.hpp"

namespace vseg {
namespace {

namespace fs = std::filesystem;

// The read extensions of io/volume_io.hpp that name a file (a directory is DICOM).
const char* const kVolumeExts[] = {".nii.gz", ".inr.gz", ".nii", ".mha", ".mhd", ".inr", ".nrrd", ".nhdr", ".raw", ".inv3"};

// The volume extension of a file name ("" when it has none of them).
std::string volume_ext(const std::string& name) {
  for (const char* e : kVolumeExts)
    if (ends_with_nocase(name, e) && name.size() > std::strlen(e)) return name.substr(name.size() - std::strlen(e));
  return "";
}

std::string strip_ext(const std::string& name) { return name.substr(0, name.size() - volume_ext(name).size()); }

bool is_dicom_dir(const fs::path& dir) {
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    if (!e.is_regular_file(ec)) continue;
    if (ends_with_nocase(e.path().filename().string(), ".dcm")) return true;
    std::ifstream f(e.path(), std::ios::binary);
    char buf[132];
    if (f.read(buf, 132) && std::memcmp(buf + 128, "DICM", 4) == 0) return true;
  }
  return false;
}

std::string absolute_path(const fs::path& p) { return fs::absolute(p).lexically_normal().string(); }

CohortCase make_case(const std::string& path) {
  CohortCase c;
  c.input = absolute_path(path);
  c.name = cohort_case_name(c.input);
  c.truth = truth_beside(c.input);
  c.voxels = estimate_voxels(c.input, &c.voxels_from_header);
  c.mem_mb = cohort_mem_mb(c.voxels);
  return c;
}

std::uint64_t bytes_on_disk(const fs::path& p) {
  std::error_code ec;
  if (fs::is_directory(p, ec)) {
    std::uint64_t n = 0;
    for (const auto& e : fs::directory_iterator(p, ec))
      if (e.is_regular_file(ec)) n += e.file_size(ec);
    return n;
  }
  const auto n = fs::file_size(p, ec);
  return ec ? 0 : n;
}

// dim[1..3] of a NIfTI-1 header (either byte order); 0 when the bytes are not one.
std::uint64_t nifti_voxels(const std::vector<std::uint8_t>& h) {
  if (h.size() < 348) return 0;
  auto i32 = [&](std::size_t o, bool swap) {
    std::uint32_t v;
    std::memcpy(&v, h.data() + o, 4);
    if (swap) v = __builtin_bswap32(v);
    return std::int32_t(v);
  };
  auto i16 = [&](std::size_t o, bool swap) {
    std::uint16_t v;
    std::memcpy(&v, h.data() + o, 2);
    if (swap) v = __builtin_bswap16(v);
    return std::int16_t(v);
  };
  bool swap = false;
  if (i32(0, false) != 348) {
    if (i32(0, true) != 348) return 0;
    swap = true;
  }
  std::uint64_t n = 1;
  for (int d = 1; d <= 3; ++d) {
    const int v = i16(40 + 2 * std::size_t(d), swap);
    if (v < 1) return 0;
    n *= std::uint64_t(v);
  }
  return n;
}

}  // namespace

std::string cohort_case_name(const std::string& path) {
  fs::path p(path);
  std::string name = p.filename().string();
  if (name.empty()) name = p.parent_path().filename().string();  // "dir/"
  name = strip_ext(name);
  for (char& ch : name)
    if (!(std::isalnum(static_cast<unsigned char>(ch)) || ch == '.' || ch == '_' || ch == '-')) ch = '_';
  return name.empty() ? "case" : name;
}

std::string truth_beside(const std::string& path) {
  std::string stem = path;
  while (stem.size() > 1 && stem.back() == '/') stem.pop_back();
  stem = strip_ext(stem);
  std::error_code ec;
  for (const char* e : kVolumeExts) {
    const std::string t = stem + "_labels" + e;
    if (fs::is_regular_file(t, ec)) return absolute_path(t);
  }
  return "";
}

std::uint64_t estimate_voxels(const std::string& path, bool* from_header) {
  if (from_header) *from_header = false;
  const std::string ext = volume_ext(fs::path(path).filename().string());
  if (ext == ".nii" || ext == ".nii.gz") {
    try {
      std::ifstream f(path, std::ios::binary);
      std::vector<std::uint8_t> head(64 * 1024);
      f.read(reinterpret_cast<char*>(head.data()), std::streamsize(head.size()));
      head.resize(std::size_t(f.gcount()));
      if (is_gzip(head.data(), head.size())) head = gunzip_prefix(head.data(), head.size(), path, 348);
      if (const std::uint64_t n = nifti_voxels(head)) {
        if (from_header) *from_header = true;
        return n;
      }
    } catch (const Error&) {
      // not a readable header: the estimate from its size below
    }
  }
  const std::uint64_t bytes = bytes_on_disk(path);
  // why: int16 CT is 2 bytes a voxel, and .inv3 and DICOM files hold about that (plus their
  // headers); gzip'd CT shrinks to about half.
  return ends_with_nocase(path, ".gz") ? bytes : bytes / 2;
}

int cohort_mem_mb(std::uint64_t voxels) {
  const double mb = 256 + double(voxels) * 100 / (1 << 20);
  return int(std::min(mb, 2.0e9));
}

CaseList find_cohort_cases(const std::string& inputs, const std::string& skip_dir) {
  CaseList out;
  std::error_code ec;
  if (fs::is_directory(inputs, ec)) {
    std::vector<fs::path> entries;
    for (const auto& e : fs::directory_iterator(inputs, ec)) entries.push_back(e.path());
    if (ec) fail(inputs, "cannot list the directory: " + ec.message());
    std::sort(entries.begin(), entries.end());
    std::map<std::string, bool> stems;  // stems of the case candidates (for truth and .raw pairing)
    std::vector<fs::path> candidates;
    const std::string skip = skip_dir.empty() ? "" : absolute_path(skip_dir);
    for (const fs::path& p : entries) {
      const std::string name = p.filename().string();
      if (name.empty() || name[0] == '.') continue;
      if (fs::is_directory(p, ec)) {
        if (!skip.empty() && absolute_path(p) == skip) continue;
        if (is_dicom_dir(p))
          candidates.push_back(p);
        else
          out.skipped.push_back(p.string() + ": a directory without DICOM files");
        continue;
      }
      if (ends_with_nocase(name, ".json")) continue;  // a .raw's sidecar
      if (volume_ext(name).empty()) {
        out.skipped.push_back(p.string() + ": not a volume file");
        continue;
      }
      candidates.push_back(p);
    }
    for (const fs::path& p : candidates) stems[(p.parent_path() / strip_ext(p.filename().string())).string()] = true;
    for (const fs::path& p : candidates) {
      const std::string name = p.filename().string();
      const std::string stem = (p.parent_path() / strip_ext(name)).string();
      if (ends_with_nocase(name, ".raw") &&
          (fs::exists(stem + ".mhd", ec) || fs::exists(stem + ".nhdr", ec) || fs::exists(stem + ".MHD", ec)))
        continue;  // the data file of a header beside it
      const std::string suffix = "_labels";
      if (stem.size() > suffix.size() && stem.compare(stem.size() - suffix.size(), suffix.size(), suffix) == 0 &&
          stems.count(stem.substr(0, stem.size() - suffix.size())))
        continue;  // the truth of another case
      out.cases.push_back(make_case(p.string()));
    }
  } else {
    std::ifstream f(inputs);
    if (!f) fail(inputs, "neither a directory nor a readable list file");
    if (!volume_ext(fs::path(inputs).filename().string()).empty())
      fail(inputs, "a volume file: INPUTS is a directory of cases or a text file listing them");
    const fs::path base = fs::path(inputs).parent_path();
    std::string line;
    int n = 0;
    while (std::getline(f, line)) {
      ++n;
      const auto b = line.find_first_not_of(" \t\r");
      if (b == std::string::npos || line[b] == '#') continue;
      const auto e = line.find_last_not_of(" \t\r");
      fs::path p = line.substr(b, e - b + 1);
      if (p.is_relative()) p = base / p;
      if (!fs::exists(p, ec)) fail(inputs, "line " + std::to_string(n) + ": no such file or directory '" + p.string() + "'");
      out.cases.push_back(make_case(p.string()));
    }
  }
  std::sort(out.cases.begin(), out.cases.end(), [](const CohortCase& a, const CohortCase& b) { return a.name < b.name; });
  for (std::size_t i = 1; i < out.cases.size(); ++i)
    if (out.cases[i].name == out.cases[i - 1].name)
      fail(inputs, "two cases named '" + out.cases[i].name + "': " + out.cases[i - 1].input + " and " + out.cases[i].input);
  if (out.cases.empty()) fail(inputs, "no case found (volume files or DICOM series directories)");
  return out;
}

}  // namespace vseg
