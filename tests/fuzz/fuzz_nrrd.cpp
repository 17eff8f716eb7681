// libFuzzer harness: read_nrrd on a .nrrd (attached data, any encoding).
#include "fuzz_common.hpp"
#include "io/nrrd.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = vseg::fuzz::put_file("in.nrrd", data, size);
  vseg::fuzz::guarded([&] { vseg::read_nrrd(path); });
  return 0;
}
