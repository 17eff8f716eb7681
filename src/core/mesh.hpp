// Plain mesh containers shared by every module (no algorithms here).
//
//   TriMesh: #V points (x, y, z in mm), #F triangles tri[3f + 0..2] (counter-clockwise seen
//            from outside for closed surfaces), optional face_label[#F].
//   TetMesh: #V points, #T tets tet[4t + 0..3] with positive orientation
//            (orient3d(p0, p1, p2, p3) > 0, i.e. p3 on the positive side of the plane
//            p0 p1 p2 under the right-hand rule), optional region[#T] and named per-tet
//            scalar fields cell_scalars[name][#T].
// 32-bit indices cap a mesh at 2^32 - 1 points and elements.
#pragma once
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "core/vec3.hpp"

namespace vseg {

struct Points {
  std::vector<double> x, y, z;
  std::size_t size() const { return x.size(); }
  void reserve(std::size_t n) { x.reserve(n); y.reserve(n); z.reserve(n); }
  void resize(std::size_t n) { x.resize(n); y.resize(n); z.resize(n); }
  void clear() { x.clear(); y.clear(); z.clear(); }
  void push_back(Vec3 p) { x.push_back(p.x); y.push_back(p.y); z.push_back(p.z); }
  Vec3 operator[](std::size_t i) const { return {x[i], y[i], z[i]}; }
  void set(std::size_t i, Vec3 p) { x[i] = p.x; y[i] = p.y; z[i] = p.z; }
};

struct ScalarField {
  std::string name;
  std::vector<double> values;
};

struct TriMesh {
  Points points;
  std::vector<std::uint32_t> tri;        // 3 * #F
  std::vector<std::int32_t> face_label;  // empty or #F
  std::size_t num_faces() const { return tri.size() / 3; }
  std::size_t num_points() const { return points.size(); }
};

struct TetMesh {
  Points points;
  std::vector<std::uint32_t> tet;      // 4 * #T
  std::vector<std::int32_t> region;    // empty or #T
  std::vector<ScalarField> cell_scalars;  // each #T values
  std::size_t num_tets() const { return tet.size() / 4; }
  std::size_t num_points() const { return points.size(); }
};

}  // namespace vseg
