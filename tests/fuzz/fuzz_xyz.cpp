// libFuzzer harness: read_points_xyz on a .xyz point list.
#include "fuzz_common.hpp"
#include "io/mesh_io.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = vseg::fuzz::put_file("in.xyz", data, size);
  vseg::fuzz::guarded([&] { vseg::read_points_xyz(path); });
  return 0;
}
