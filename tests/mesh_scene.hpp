// A small image scene for the mesher's tests: a solid of volume/phantom_solids.hpp on n^3
// voxels, its Canny edges and SUSAN corners, and the control space of eq. 4.5 / 5.1
// (L_min = the spacing). Shared by test_mesh_adapt, test_mesh_growth and test_mesh_mesher.
#pragma once
#include <cstdint>

#include "core/report.hpp"
#include "volume/canny3d.hpp"
#include "volume/phantom_solids.hpp"
#include "volume/sizing.hpp"
#include "volume/susan3d.hpp"

namespace vseg::test {

struct Scene {
  Volume<float> image;
  CannyResult edges;
  SusanResult corners;
  ControlSpace cs;
};

inline Scene solid_scene(SolidKind kind, std::int64_t n, double spacing, double T_avg) {
  set_quiet(true);
  Grid g;
  g.dims = {n, n, n};
  g.spacing = {spacing, spacing, spacing};
  Scene s;
  s.image = rasterize_solid(default_solid(kind, g), g);
  CannyParams cp;
  cp.sigma_mm = spacing;
  cp.low = 0.05 / spacing;
  cp.high = 0.15 / spacing;
  s.edges = canny_3d(s.image, cp);
  SusanParams sp;
  sp.radius_mm = 3 * spacing;
  sp.t = 0.2;
  s.corners = susan_3d(s.image, sp);
  SizingParams zp;
  zp.T_avg = T_avg;
  zp.L_min = spacing;
  s.cs = control_space(s.edges.edges, zp);
  return s;
}

}  // namespace vseg::test
