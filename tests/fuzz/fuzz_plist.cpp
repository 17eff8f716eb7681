// libFuzzer harness: parse_plist (XML property lists, main.plist of .inv3) on text in memory.
#include "fuzz_common.hpp"
#include "io/plist.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  vseg::fuzz::guarded([&] { vseg::parse_plist(vseg::fuzz::as_text(data, size), "main.plist"); });
  return 0;
}
