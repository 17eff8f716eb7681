// libFuzzer harness: read_tri_mesh on a .off file.
#include "fuzz_common.hpp"
#include "io/mesh_io.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = vseg::fuzz::put_file("in.off", data, size);
  vseg::fuzz::guarded([&] { vseg::read_tri_mesh(path); });
  return 0;
}
