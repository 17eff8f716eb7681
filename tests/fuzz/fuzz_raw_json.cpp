// libFuzzer harness: read_raw_json on a sidecar and its voxel file.
//
// One input holds both files: the sidecar x.json is the bytes before the first NUL, the
// voxel file x.raw the bytes after it (JSON text never contains a raw NUL, so the split is
// unambiguous; an input without NUL gives an empty x.raw).
#include <cstring>

#include "fuzz_common.hpp"
#include "io/raw_json.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const void* nul = std::memchr(data, 0, size);
  const std::size_t json_size = nul ? std::size_t(static_cast<const std::uint8_t*>(nul) - data) : size;
  const std::size_t raw_at = nul ? json_size + 1 : size;
  const std::string path = vseg::fuzz::put_file("x.json", data, json_size);
  vseg::fuzz::put_file("x.raw", data + raw_at, size - raw_at);
  vseg::fuzz::guarded([&] { vseg::read_raw_json(path); });
  return 0;
}
