// libFuzzer harness: read_inv3 on an InVesalius project (tar, plist, npy).
#include "fuzz_common.hpp"
#include "io/dicom.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  // gzip'd or plain tar; main.plist, matrix.dat and its optional .npy header inside.
  const std::string path = vseg::fuzz::put_file("in.inv3", data, size);
  vseg::fuzz::guarded([&] { vseg::read_inv3(path); });
  return 0;
}
