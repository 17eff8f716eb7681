// libFuzzer harness: read_dicom_series on a directory holding one file.
#include "fuzz_common.hpp"
#include "io/dicom.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  // A directory holding one file: the series reader (grouping, sorting, geometry, voxels).
  vseg::fuzz::put_file("series/im0001.dcm", data, size);
  const std::string dir = (vseg::fuzz::scratch_dir() / "series").string();
  vseg::fuzz::guarded([&] { vseg::read_dicom_series(dir); });
  return 0;
}
