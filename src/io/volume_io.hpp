// Volume file I/O, dispatched by file extension (or a directory for DICOM series).
//
//   read:  .nii .nii.gz .mha .mhd .inr .inr.gz .nrrd .nhdr .raw/.json sidecar .inv3, DICOM dir
//   write: .nii .nii.gz .mha .mhd .inr .inr.gz .raw (+ .json sidecar)
//
// Readers keep the file's voxel type where it is one of Volume's six types (others are
// widened: int8 -> int16, uint32/int64/uint64 -> double unless the values fit int32), apply
// intensity scaling (NIfTI scl_slope/inter, DICOM RescaleSlope/Intercept) and return the
// geometry in vseg's LPS world frame (see volume/volume.hpp). Every failure throws
// vseg::Error naming the file and the problem; writers never leave a partial file.
#pragma once
#include <string>

#include "volume/volume.hpp"

namespace vseg {

AnyVolume read_volume(const std::string& path);

// "(i, j, k)" of the linear voxel index idx on g.
std::string voxel_at(const Grid& g, std::size_t idx);
// Throws naming `path` when a voxel of a floating-point volume is NaN, infinite, or beyond
// the float32 range (integer volumes always fit): for the stages that compute in float32.
void require_float_range(const AnyVolume& any, const std::string& path);
void write_volume(const std::string& path, const AnyVolume& volume);

template <class T>
void write_volume(const std::string& path, const Volume<T>& volume) {
  write_volume(path, AnyVolume(volume));
}

// Throws vseg::Error naming `what` when the world box of the grid reaches coordinates whose
// squared distances overflow double (|x| > sqrt(DBL_MAX / 12), about 3.9e153 mm): a spacing
// or origin of 1e308 is refused instead of turning into inf later. read_volume applies it.
void check_grid_range(const Grid& g, const std::string& what);

// True when the path names a format read_volume / write_volume understands.
bool is_volume_path(const std::string& path);

}  // namespace vseg
