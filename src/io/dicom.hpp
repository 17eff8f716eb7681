// DICOM series and InVesalius project readers.
#pragma once
#include <string>
#include <vector>

#include "volume/volume.hpp"

namespace vseg {

struct DicomSeriesInfo {
  std::string series_uid, modality, transfer_syntax;
  std::size_t num_files = 0;
  std::vector<double> slice_positions;  // mm along the slice normal, sorted
  double min_slice_spacing = 0, max_slice_spacing = 0;
  bool uniform_spacing = true;          // max - min within 1% of the mean
};

// Reads every DICOM file of one series in `dir` (implicit / explicit VR little endian),
// sorted along the ImageOrientationPatient normal. Values carry RescaleSlope/Intercept
// (int16 when they stay integral, float otherwise). Non-uniform slice spacing is reported in
// `info` and by a warning on stderr (unless quiet); the volume uses the mean spacing.
AnyVolume read_dicom_series(const std::string& dir, DicomSeriesInfo* info = nullptr);

// InVesalius 3 project (.inv3: gzip'd tar holding main.plist and the raw matrix).
AnyVolume read_inv3(const std::string& path);

}  // namespace vseg
