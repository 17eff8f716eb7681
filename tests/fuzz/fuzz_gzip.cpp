// libFuzzer harness: gunzip and zlib_decompress on bytes in memory.
#include "fuzz_common.hpp"
#include "io/gzip.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  // In memory: gzip members (the .nii.gz / .inr.gz / .inv3 / NRRD gzip path) and zlib
  // streams (MetaImage CompressedData) from the same bytes.
  vseg::fuzz::guarded([&] { vseg::gunzip(data, size, "in.gz"); });
  vseg::fuzz::guarded([&] { vseg::zlib_decompress(data, size, "in.zraw"); });
  return 0;
}
