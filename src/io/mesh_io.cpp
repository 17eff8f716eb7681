// Mesh I/O dispatch by file extension, and the checks every writer relies on.
//
//   extension      triangles        tets             implemented in
//   .vtu           write            write            vtk_io.cpp
//   .vtk           write            write            vtk_io.cpp
//   .msh           read/write       read/write       gmsh_io.cpp
//   .mesh          read/write       read/write       medit_io.cpp
//   .node/.ele     -                write            tetgen_io.cpp
//   .stl           read/write       -                stl_io.cpp
//   .ply           read/write       -                ply_io.cpp
//   .obj           read/write       -                obj_io.cpp
//   .off           read/write       -                off_io.cpp
//   .xyz           point lists: read_points_xyz / write_points_xyz (xyz_io.cpp)
#include <cmath>
#include <string>

#include "io/mesh_io.hpp"
#include "io/mesh_io_detail.hpp"

namespace vseg {

namespace {

const char* kTriWrite = ".vtu .vtk .stl .ply .obj .off .mesh .msh";
const char* kTriRead = ".stl .ply .obj .off .mesh .msh";
const char* kTetWrite = ".vtu .vtk .msh .mesh .node/.ele";
const char* kTetRead = ".mesh .msh";

[[noreturn]] void unsupported(const std::string& path, const char* what, const char* list) {
  std::string ext = file_extension(path);
  fail(path, "unsupported " + std::string(what) + " format '" + (ext.empty() ? std::string("(no extension)") : ext) +
                 "' (supported: " + list + ")");
}

void validate_points(const std::string& path, const Points& p) {
  if (p.y.size() != p.x.size() || p.z.size() != p.x.size())
    fail(path, "cannot write: point arrays x, y, z differ in length");
  if (p.size() > 0xffffffffull) fail(path, "cannot write: more than 2^32 - 1 points");
  for (std::size_t v = 0; v < p.size(); ++v)
    if (!std::isfinite(p.x[v]) || !std::isfinite(p.y[v]) || !std::isfinite(p.z[v]))
      fail(path, "cannot write: point " + std::to_string(v) + " has a non-finite coordinate");
}

void validate_cells(const std::string& path, const std::vector<std::uint32_t>& cells, int k, std::size_t nv,
                    const char* name) {
  if (cells.size() % std::size_t(k) != 0)
    fail(path, "cannot write: " + std::string(name) + " array length " + std::to_string(cells.size()) +
                   " is not a multiple of " + std::to_string(k));
  for (std::size_t i = 0; i < cells.size(); ++i)
    if (cells[i] >= nv)
      fail(path, "cannot write: " + std::string(name) + " " + std::to_string(i / k) + " references point " +
                     std::to_string(cells[i]) + " but the mesh has " + std::to_string(nv) + " points");
}

}  // namespace

namespace meshio {

void validate_tri_mesh(const std::string& path, const TriMesh& m) {
  validate_points(path, m.points);
  validate_cells(path, m.tri, 3, m.points.size(), "triangle");
  if (!m.face_label.empty() && m.face_label.size() != m.num_faces())
    fail(path, "cannot write: face_label has " + std::to_string(m.face_label.size()) + " entries for " +
                   std::to_string(m.num_faces()) + " triangles");
}

void validate_tet_mesh(const std::string& path, const TetMesh& m) {
  validate_points(path, m.points);
  validate_cells(path, m.tet, 4, m.points.size(), "tet");
  if (!m.region.empty() && m.region.size() != m.num_tets())
    fail(path, "cannot write: region has " + std::to_string(m.region.size()) + " entries for " +
                   std::to_string(m.num_tets()) + " tets");
  for (const auto& f : m.cell_scalars)
    if (f.values.size() != m.num_tets())
      fail(path, "cannot write: cell scalar '" + f.name + "' has " + std::to_string(f.values.size()) +
                     " values for " + std::to_string(m.num_tets()) + " tets");
}

}  // namespace meshio

TriMesh read_tri_mesh(const std::string& path) {
  std::string ext = file_extension(path);
  if (ext == ".stl") return meshio::read_stl(path);
  if (ext == ".ply") return meshio::read_ply(path);
  if (ext == ".obj") return meshio::read_obj(path);
  if (ext == ".off") return meshio::read_off(path);
  if (ext == ".mesh") return meshio::read_medit_tri(path);
  if (ext == ".msh") return meshio::read_msh_tri(path);
  unsupported(path, "triangle mesh input", kTriRead);
}

void write_tri_mesh(const std::string& path, const TriMesh& mesh, const MeshWriteOptions& options) {
  std::string ext = file_extension(path);
  auto check = [&] { meshio::validate_tri_mesh(path, mesh); };
  if (ext == ".vtu") return check(), meshio::write_vtu(path, mesh, options);
  if (ext == ".vtk") return check(), meshio::write_vtk_legacy(path, mesh, options);
  if (ext == ".stl") return check(), meshio::write_stl(path, mesh, options.binary);
  if (ext == ".ply") return check(), meshio::write_ply(path, mesh, options.binary);
  if (ext == ".obj") return check(), meshio::write_obj(path, mesh);
  if (ext == ".off") return check(), meshio::write_off(path, mesh);
  if (ext == ".mesh") return check(), meshio::write_medit(path, mesh);
  if (ext == ".msh") return check(), meshio::write_msh(path, mesh, options);
  unsupported(path, "triangle mesh output", kTriWrite);
}

TetMesh read_tet_mesh(const std::string& path) {
  std::string ext = file_extension(path);
  if (ext == ".mesh") return meshio::read_medit_tet(path);
  if (ext == ".msh") return meshio::read_msh_tet(path);
  unsupported(path, "tet mesh input", kTetRead);
}

void write_tet_mesh(const std::string& path, const TetMesh& mesh, const MeshWriteOptions& options) {
  std::string ext = file_extension(path);
  auto check = [&] { meshio::validate_tet_mesh(path, mesh); };
  if (ext == ".vtu") return check(), meshio::write_vtu(path, mesh, options);
  if (ext == ".vtk") return check(), meshio::write_vtk_legacy(path, mesh, options);
  if (ext == ".msh") return check(), meshio::write_msh(path, mesh, options);
  if (ext == ".mesh") return check(), meshio::write_medit(path, mesh);
  if (ext == ".node" || ext == ".ele") return check(), meshio::write_tetgen(path, mesh);
  unsupported(path, "tet mesh output", kTetWrite);
}

bool is_tri_mesh_path(const std::string& path) {
  std::string e = file_extension(path);
  return e == ".vtu" || e == ".vtk" || e == ".stl" || e == ".ply" || e == ".obj" || e == ".off" || e == ".mesh" ||
         e == ".msh";
}

bool is_tet_mesh_path(const std::string& path) {
  std::string e = file_extension(path);
  return e == ".vtu" || e == ".vtk" || e == ".msh" || e == ".mesh" || e == ".node" || e == ".ele";
}

}  // namespace vseg
