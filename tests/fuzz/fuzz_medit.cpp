// libFuzzer harness: read_tri_mesh and read_tet_mesh on a MEDIT .mesh file.
#include "fuzz_common.hpp"
#include "io/mesh_io.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  // MEDIT .mesh: both the triangle and the tetrahedron reader.
  const std::string path = vseg::fuzz::put_file("in.mesh", data, size);
  vseg::fuzz::guarded([&] { vseg::read_tri_mesh(path); });
  vseg::fuzz::guarded([&] { vseg::read_tet_mesh(path); });
  return 0;
}
