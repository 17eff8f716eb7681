// libFuzzer harness: read_tri_mesh and read_tet_mesh on a Gmsh .msh file.
#include "fuzz_common.hpp"
#include "io/mesh_io.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  // Gmsh .msh 2.2 or 4.1: both the triangle and the tetrahedron reader.
  const std::string path = vseg::fuzz::put_file("in.msh", data, size);
  vseg::fuzz::guarded([&] { vseg::read_tri_mesh(path); });
  vseg::fuzz::guarded([&] { vseg::read_tet_mesh(path); });
  return 0;
}
