// Finite inputs and results of the image stages (issue 16: no silent non-finite results).
//
// The image stages (filter, edges, corners, sizing, slice, surface, fcm, cut) compute in
// float32. read_stage_volume refuses a volume with NaN or infinite voxels, or with values
// beyond the float32 range, with one line naming the file and the first such voxel, instead
// of converting them to inf. require_finite_result refuses a result that left the float range
// anyway (differences or squares of values near 3.4e38 overflow): the command exits 2 and
// writes nothing rather than a volume of inf and NaN.
#pragma once
#include <algorithm>
#include <cfloat>
#include <cmath>
#include <cstdio>
#include <string>
#include <type_traits>
#include <variant>

#include "core/error.hpp"
#include "core/mesh.hpp"
#include "io/volume_io.hpp"
#include "surface/mesh_topology.hpp"

namespace vseg::cli {

// voxel_at and require_float_range: io/volume_io.hpp (the pipeline uses them too).

// read_volume + require_float_range + conversion to float.
inline Volume<float> read_stage_volume(const std::string& path) {
  AnyVolume any = read_volume(path);
  require_float_range(any, path);
  return convert_volume<float>(any);
}

// Throws naming the input when the stage's result holds NaN or infinite voxels.
inline void require_finite_result(const Volume<float>& r, const std::string& in, const char* stage) {
  std::size_t bad = 0, first = 0;
  for (std::size_t i = 0; i < r.data.size(); ++i)
    if (!std::isfinite(r.data[i]))
      if (bad++ == 0) first = i;
  if (bad == 0) return;
  fail(in, std::string(stage) + " overflowed: " + std::to_string(bad) + " voxel(s) of the result are " +
               "NaN or infinite, the first at " + voxel_at(r, first) + " (the input's values are too large; rescale them)");
}

// Throws naming the input when a point the stage found has a NaN or infinite coordinate.
inline void require_finite_points(const Points& p, const std::string& in, const char* stage) {
  for (std::size_t i = 0; i < p.size(); ++i)
    if (!std::isfinite(p.x[i]) || !std::isfinite(p.y[i]) || !std::isfinite(p.z[i]))
      fail(in, std::string(stage) + " overflowed: point " + std::to_string(i + 1) + " of " +
                   std::to_string(p.size()) + " is not finite (the input's values are too large; rescale them)");
}

// Coordinates near the double range (the mesh readers accept any finite value) make a
// triangle's area (|cross|, from squared cross products: coordinates^4) or the enclosed
// volume overflow; the surface measures, sampling and distances then turn into inf or NaN
// (vseg eval used to loop forever). Throws naming `path` when either is not finite.
inline void require_finite_measures(const std::string& path, const TriMesh& m) {
  const double area = surface_area(m), vol = signed_volume(m);
  if (std::isfinite(area) && std::isfinite(vol)) return;
  double peak = 0;
  for (std::size_t v = 0; v < m.num_points(); ++v)
    peak = std::max({peak, std::abs(m.points.x[v]), std::abs(m.points.y[v]), std::abs(m.points.z[v])});
  char b[160];
  std::snprintf(b, sizeof b, "coordinates up to %.6g make the %s overflow double", peak,
                std::isfinite(area) ? "enclosed volume" : "surface area");
  fail(path, b);
}

}  // namespace vseg::cli
