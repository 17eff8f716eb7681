// Round trips (issue 16): a mesh file vseg convert writes, vseg info and vseg convert read
// back, with the same counts. A triangle-only MEDIT or Gmsh file used to be refused with
// "no Tetrahedra in the file". (.vtu, .vtk and TetGen files have no reader yet.)
#include <doctest/doctest.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <unistd.h>

#include "cli_runner.hpp"
#include "io/mesh_io.hpp"
#include "scratch_dir.hpp"

using namespace vseg;
using vseg::testing::Scratch;
using vseg::testing::run_vseg;
using vseg::testing::shell_quote;
namespace fs = std::filesystem;

namespace {

}  // namespace

TEST_CASE("vseg convert writes a surface in every readable format; vseg info and vseg convert read it back") {
  Scratch tmp("vseg_roundtrip");
  // A closed octahedron: 6 points, 8 triangles.
  std::ofstream(tmp("o.off")) << "OFF\n6 8 0\n1 0 0\n-1 0 0\n0 1 0\n0 -1 0\n0 0 1\n0 0 -1\n"
                                 "3 0 2 4\n3 2 1 4\n3 1 3 4\n3 3 0 4\n3 2 0 5\n3 1 2 5\n3 3 1 5\n3 0 3 5\n";
  for (const char* ext : {".stl", ".ply", ".obj", ".off", ".mesh", ".msh"}) {
    for (const char* opt : {"", "--ascii", "--msh-version 2.2"}) {
      if (std::string(opt) == "--msh-version 2.2" && std::string(ext) != ".msh") continue;
      CAPTURE(ext);
      CAPTURE(opt);
      const std::string f = tmp(std::string("s") + ext);
      auto w = run_vseg("convert " + shell_quote(tmp("o.off")) + " " + shell_quote(f) + " " + opt + " -q");
      REQUIRE(w.code == 0);
      auto i = run_vseg("info " + shell_quote(f));
      CHECK_MESSAGE(i.code == 0, i.out);
      CHECK(i.out.find("triangles:   8") != std::string::npos);
      CHECK(i.out.find("closed 2-manifold") != std::string::npos);
      auto c = run_vseg("convert " + shell_quote(f) + " " + shell_quote(tmp("back.off")) + " -q");
      CHECK_MESSAGE(c.code == 0, c.out);
      const TriMesh back = read_tri_mesh(tmp("back.off"));
      CHECK(back.num_faces() == 8);
      // read_tet_mesh: a surface file is no error, and no tets.
      if (std::string(ext) == ".mesh" || std::string(ext) == ".msh") CHECK(read_tet_mesh(f).num_tets() == 0);
    }
  }
}
