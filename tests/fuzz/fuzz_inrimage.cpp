// libFuzzer harness: read_inrimage on .inr and gzip'd .inr.gz bytes.
#include "fuzz_common.hpp"
#include "io/inrimage.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  // The reader gunzips by magic, so one file name covers .inr and .inr.gz inputs.
  const std::string path = vseg::fuzz::put_file("in.inr", data, size);
  vseg::fuzz::guarded([&] { vseg::read_inrimage(path); });
  return 0;
}
