// Mesh files for the CLI: a file read as tets when it holds any, else as triangles.
#pragma once
#include <string>

#include "core/mesh.hpp"

namespace vseg::cli {

struct AnyMesh {
  bool has_tets = false;
  TetMesh tets;
  TriMesh tris;
};

// .mesh / .msh may hold tetrahedra (read as TetMesh when they do); every other mesh format
// is read as a triangle mesh.
AnyMesh read_any_mesh(const std::string& path);
bool is_mesh_path(const std::string& path);

// "12345 points, 6789 tets, regions {1: 100, 2: 50}" style one-line summary plus bounds.
void print_mesh_info(const std::string& path, const AnyMesh& m);

}  // namespace vseg::cli
