// Mesh file I/O, dispatched by file extension.
//
//   triangle meshes  write: .vtu .vtk .stl .ply .obj .off .mesh .msh     read: .stl .ply .obj .off .mesh .msh
//   tet meshes       write: .vtu .vtk .msh .mesh .node/.ele              read: .mesh .msh
//   point lists      .xyz: one point a line, three numbers separated by white space
//
// Per-tet region labels become VTK cell data "region", Gmsh physical tags, MEDIT references
// and TetGen element attributes. Failures throw vseg::Error naming the file; writes are atomic.
#pragma once
#include <string>

#include "core/mesh.hpp"

namespace vseg {

struct MeshWriteOptions {
  bool binary = true;        // STL, PLY, VTU appended data: binary; false = ASCII
  bool compress = false;     // VTU: zlib-compress the appended arrays
  int msh_version = 41;      // Gmsh: 41 (4.1) or 22 (2.2)
  std::string region_name = "region";  // VTU / VTK: the name of TetMesh::region's cell array
};

TriMesh read_tri_mesh(const std::string& path);
void write_tri_mesh(const std::string& path, const TriMesh& mesh, const MeshWriteOptions& options = {});

// A MEDIT or Gmsh file with triangles but no tetrahedra (a surface, as vseg convert writes
// one) gives an empty TetMesh (no points, no tets): read_tri_mesh reads it. Neither is an error.
TetMesh read_tet_mesh(const std::string& path);
// ".node" or ".ele" writes both OUT.node and OUT.ele.
void write_tet_mesh(const std::string& path, const TetMesh& mesh, const MeshWriteOptions& options = {});

Points read_points_xyz(const std::string& path);
void write_points_xyz(const std::string& path, const Points& points);

bool is_tri_mesh_path(const std::string& path);
bool is_tet_mesh_path(const std::string& path);

}  // namespace vseg
