#include "mesh/params.hpp"

#include <cmath>
#include <limits>

#include "core/error.hpp"

namespace vseg {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kMaxCount = 9007199254740992.0;  // 2^53: every count a JSON number holds exactly

// One row per member: key, unit, meaning, range, integral, accessors.
#define VSEG_FIELD(member, unit, meaning, lo, hi, integer)                                              \
  MeshParamField {                                                                                      \
    #member, unit, meaning, lo, hi, integer, [](const MeshParams& p) { return double(p.member); },      \
        [](MeshParams& p, double v) { p.member = decltype(p.member)(v); }                               \
  }

}  // namespace

const std::vector<MeshParamField>& mesh_param_fields() {
  static const std::vector<MeshParamField> fields = {
      VSEG_FIELD(K, "", "gradation of the sizing field, eq. 4.5 (0: uniform)", 0, kInf, false),
      VSEG_FIELD(T_avg, "mm", "desired mean edge length, eq. 5.1", 1e-6, kInf, false),
      VSEG_FIELD(L_min, "mm", "minimal edge length, §5.2 (a guard on every new vertex)", 1e-6, kInf, false),
      VSEG_FIELD(alpha, "deg", "edges within alpha of parallel to an image edge are not split, §5.2", 0, 90, false),
      // T >= 0.001: the halving's work per edge grows as 1 / T (0.001: 4x the default's time on
      // a small phantom; 1e-6 did not finish in two minutes).
      VSEG_FIELD(T, "", "split threshold of eq. 4.2: sub-edges halved until l_H < T", 1e-3, 1, false),
      VSEG_FIELD(min_metric_spacing, "", "new points closer than this in the control-space metric (eq. 4.1) are dropped",
                 0, kInf, false),
      VSEG_FIELD(alpha_min, "deg",
                 "a new point whose insertion would create a tet of smaller min dihedral angle is dropped, §5.2 "
                 "(0: no guard)",
                 0, 70, false),
      VSEG_FIELD(corner_weight, "", "weight of a SUSAN corner against an edge point in the boundary attraction, §5.2",
                 1, kInf, false),
      VSEG_FIELD(attraction_slab, "voxel",
                 "boundary vertices move to the mean of their edge points within this slab of the nearest edge "
                 "point's tangent plane, projected onto it (0: the thesis's distance-weighted mean), §5.2",
                 0, 1e6, false),
      VSEG_FIELD(depth_tolerance, "voxel",
                 "a tet holding an edge point deeper than this inside it gets its deepest one as a vertex "
                 "(mesh/depth_refine.hpp; 0: off)",
                 0, 1e6, false),
      VSEG_FIELD(iterations, "", "at most this many adaptation iterations, §5.2", 0, 1e6, true),
      VSEG_FIELD(max_vertices, "", "grow the mesh to this many vertices, +-10%, by scaling the sizing field (0: the field decides), §5.2", 0,
                 kMaxCount, true),
      VSEG_FIELD(tolerance, "", "converged when an iteration adds fewer than tolerance x #vertices", 0, 1, false),
  };
  return fields;
}

#undef VSEG_FIELD

Json MeshParams::to_json() const {
  Json j = Json::object();
  for (const MeshParamField& f : mesh_param_fields()) {
    const double v = f.get(*this);
    if (f.integer)
      j.set(f.key, (long long)v);
    else
      j.set(f.key, v);
  }
  return j;
}

void MeshParams::validate(const std::string& what) const {
  for (const MeshParamField& f : mesh_param_fields()) {
    const double v = f.get(*this);
    if (!(v >= f.lo && v <= f.hi))  // also rejects NaN
      throw Error(what + ": " + f.key + " = " + std::to_string(v) + " is outside [" + std::to_string(f.lo) + ", " +
                  (std::isinf(f.hi) ? std::string("inf") : std::to_string(f.hi)) + "]");
  }
}

MeshParams MeshParams::from_json(const Json& j, const std::string& what) {
  if (!j.is_object()) throw Error(what + ": expected a JSON object of mesh parameters");
  MeshParams p;
  for (const auto& [key, value] : j.members()) {
    const MeshParamField* field = nullptr;
    for (const MeshParamField& f : mesh_param_fields())
      if (key == f.key) field = &f;
    if (!field) throw Error(what + ": unknown mesh parameter '" + key + "'");
    if (!value.is_number()) throw Error(what + ": " + key + " must be a number");
    const double v = value.as_number();
    if (field->integer && v != std::floor(v)) throw Error(what + ": " + key + " must be an integer");
    if (!(v >= field->lo && v <= field->hi))
      throw Error(what + ": " + key + " = " + value.dump(-1) + " is outside its range");
    field->set(p, v);
  }
  return p;
}

}  // namespace vseg
