// libFuzzer harness: read_metaimage on a .mha (header + data, or a header naming a data file).
#include "fuzz_common.hpp"
#include "io/metaimage.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = vseg::fuzz::put_file("in.mha", data, size);
  vseg::fuzz::guarded([&] { vseg::read_metaimage(path); });
  return 0;
}
