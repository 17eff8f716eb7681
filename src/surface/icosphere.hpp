// A triangulated sphere for tests, benchmarks and labs: the regular icosahedron with each
// triangle split into four `levels` times (midpoints pushed onto the sphere), so
// 20 * 4^levels faces, 10 * 4^levels + 2 points, every face near-equilateral.
#pragma once
#include "core/mesh.hpp"
#include "core/vec3.hpp"

namespace vseg {

// Faces counter-clockwise seen from outside (outward normals by the right-hand rule).
// Throws Error for levels outside 0..10 or a radius that is not positive and finite.
TriMesh icosphere(int levels, double radius, Vec3 centre = {0, 0, 0});

}  // namespace vseg
