// Volume I/O dispatch by file extension (see volume_io.hpp).
#include "io/volume_io.hpp"

#include <sys/stat.h>

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <cstdio>
#include <limits>
#include <new>
#include <type_traits>
#include <variant>

#include "core/error.hpp"
#include "core/file_util.hpp"
#include "io/dicom.hpp"
#include "io/inrimage.hpp"
#include "io/metaimage.hpp"
#include "io/nifti.hpp"
#include "io/nrrd.hpp"
#include "io/raw_json.hpp"

namespace vseg {

namespace {

const char* const kReadExts[] = {".nii", ".nii.gz", ".mha", ".mhd", ".inr", ".inr.gz", ".nrrd", ".nhdr", ".raw", ".json", ".inv3"};
const char* const kWriteExts[] = {".nii", ".nii.gz", ".mha", ".mhd", ".inr", ".inr.gz", ".raw", ".json"};

bool is_directory(const std::string& path) {
  struct stat st;
  return ::stat(path.c_str(), &st) == 0 && S_ISDIR(st.st_mode);
}

[[noreturn]] void unsupported(const std::string& path, const std::string& ext, bool writing) {
  std::string list;
  const char* const* b = writing ? std::begin(kWriteExts) : std::begin(kReadExts);
  const char* const* e = writing ? std::end(kWriteExts) : std::end(kReadExts);
  for (auto p = b; p != e; ++p) list += std::string(p == b ? "" : " ") + *p;
  fail(path, std::string("unsupported volume format '") + (ext.empty() ? "(no extension)" : ext) + "' for " +
                 (writing ? "writing" : "reading") + " (supported: " + list + ")");
}

}  // namespace

namespace {

AnyVolume read_by_extension(const std::string& path) {
  const std::string ext = file_extension(path);
  if (is_directory(path)) return read_dicom_series(path);
  if (ext == ".inv3") return read_inv3(path);
  if (ext == ".nii" || ext == ".nii.gz") return read_nifti(path);
  if (ext == ".mha" || ext == ".mhd") return read_metaimage(path);
  if (ext == ".inr" || ext == ".inr.gz") return read_inrimage(path);
  if (ext == ".nrrd" || ext == ".nhdr") return read_nrrd(path);
  if (ext == ".raw" || ext == ".json") return read_raw_json(path);
  unsupported(path, ext, false);
}

}  // namespace

std::string voxel_at(const Grid& g, std::size_t idx) {
  const std::size_t nx = std::size_t(g.dims[0]), ny = std::size_t(g.dims[1]);
  return "(" + std::to_string(idx % nx) + ", " + std::to_string(idx / nx % ny) + ", " + std::to_string(idx / (nx * ny)) + ")";
}

void require_float_range(const AnyVolume& any, const std::string& path) {
  std::visit(
      [&](const auto& v) {
        using T = typename std::decay_t<decltype(v)>::value_type;
        if constexpr (std::is_floating_point_v<T>) {
          std::size_t bad = 0, first = 0;
          for (std::size_t i = 0; i < v.data.size(); ++i)
            if (!(std::abs(double(v.data[i])) <= double(FLT_MAX)))
              if (bad++ == 0) first = i;
          if (bad == 0) return;
          char b[96];
          std::snprintf(b, sizeof b, "%.6g", double(v.data[first]));
          const bool nonfinite = !std::isfinite(double(v.data[first]));
          fail(path, std::to_string(bad) + " voxel(s) " + (nonfinite ? "are NaN or infinite" : "exceed the float32 range") +
                         ", the first " + b + " at " + voxel_at(v, first) +
                         ": this stage computes in float32 and needs finite values within +-3.4e38");
        }
      },
      any);
}

AnyVolume read_volume(const std::string& path) {
  try {
    AnyVolume v = read_by_extension(path);
    check_grid_range(grid_of(v), path);
    return v;
  } catch (const std::bad_alloc&) {
    fail(path, "out of memory while reading the volume");
  }
}

void check_grid_range(const Grid& g, const std::string& what) {
  // The voxel box, index -0.5 .. dims - 0.5 on each axis, in world mm.
  double peak = 0;
  for (int c = 0; c < 8; ++c) {
    const Vec3 ijk{c & 1 ? double(g.dims[0]) - 0.5 : -0.5, c & 2 ? double(g.dims[1]) - 0.5 : -0.5,
                   c & 4 ? double(g.dims[2]) - 0.5 : -0.5};
    const Vec3 p = g.index_to_world(ijk);
    for (double x : {p.x, p.y, p.z}) peak = std::isfinite(x) ? std::max(peak, std::abs(x)) : HUGE_VAL;
  }
  // Squared distances between two points of the box: 3 (2 peak)^2 must be finite.
  const double bound = std::sqrt(std::numeric_limits<double>::max() / 12);
  if (!(peak <= bound)) {
    char b[256];
    std::snprintf(b, sizeof b,
                  "the grid reaches world coordinate %.6g mm (spacing %.6g x %.6g x %.6g mm, %lld x %lld x %lld voxels, "
                  "origin %.6g %.6g %.6g): beyond %.3g mm squared distances overflow",
                  peak, g.spacing.x, g.spacing.y, g.spacing.z, (long long)g.dims[0], (long long)g.dims[1],
                  (long long)g.dims[2], g.origin.x, g.origin.y, g.origin.z, bound);
    fail(what, b);
  }
}

void write_volume(const std::string& path, const AnyVolume& volume) {
  const std::string ext = file_extension(path);
  if (ext == ".nii" || ext == ".nii.gz") return write_nifti(path, volume);
  if (ext == ".mha" || ext == ".mhd") return write_metaimage(path, volume);
  if (ext == ".inr" || ext == ".inr.gz") return write_inrimage(path, volume);
  if (ext == ".raw" || ext == ".json") return write_raw_json(path, volume);
  unsupported(path, ext, true);
}

bool is_volume_path(const std::string& path) {
  const std::string ext = file_extension(path);
  for (const char* e : kReadExts)
    if (ext == e) return true;
  return is_directory(path);  // a DICOM series
}

}  // namespace vseg
