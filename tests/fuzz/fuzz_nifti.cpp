// libFuzzer harness: read_nifti on .nii and gzip'd .nii.gz bytes.
#include "fuzz_common.hpp"
#include "io/nifti.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  // The reader gunzips by magic, so one file name covers .nii and .nii.gz inputs.
  const std::string path = vseg::fuzz::put_file("in.nii", data, size);
  vseg::fuzz::guarded([&] { vseg::read_nifti(path); });
  return 0;
}
