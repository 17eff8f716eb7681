#include "volume/volume.hpp"

#include <cmath>
#include <cstdlib>
#include <new>


namespace vseg {

const char* dtype_name(DType t) {
  switch (t) {
    case DType::u8: return "uint8";
    case DType::i16: return "int16";
    case DType::u16: return "uint16";
    case DType::i32: return "int32";
    case DType::f32: return "float32";
    case DType::f64: return "float64";
  }
  return "?";
}

std::size_t dtype_size(DType t) {
  switch (t) {
    case DType::u8: return 1;
    case DType::i16: case DType::u16: return 2;
    case DType::i32: case DType::f32: return 4;
    case DType::f64: return 8;
  }
  return 0;
}

void validate_grid(const Grid& g, const std::string& what, std::size_t max_voxels) {
  std::size_t total = 1;
  for (int a = 0; a < 3; ++a) {
    if (g.dims[a] <= 0)
      fail(what, "invalid dimensions " + std::to_string(g.dims[0]) + "x" + std::to_string(g.dims[1]) +
                     "x" + std::to_string(g.dims[2]) + " (each must be positive)");
    if (__builtin_mul_overflow(total, std::size_t(g.dims[a]), &total))
      fail(what, "dimensions overflow: product of " + std::to_string(g.dims[0]) + "x" +
                     std::to_string(g.dims[1]) + "x" + std::to_string(g.dims[2]) + " does not fit 64 bits");
  }
  if (total > max_voxels)
    fail(what, "dimensions " + std::to_string(g.dims[0]) + "x" + std::to_string(g.dims[1]) + "x" +
                   std::to_string(g.dims[2]) + " exceed the memory limit (" + std::to_string(total) +
                   " voxels > " + std::to_string(max_voxels) + ")");
  for (int a = 0; a < 3; ++a) {
    double s = g.spacing[a];
    if (!std::isfinite(s) || s <= 0)
      fail(what, "invalid spacing " + std::to_string(g.spacing.x) + " x " + std::to_string(g.spacing.y) +
                     " x " + std::to_string(g.spacing.z) + " (each must be positive and finite)");
  }
  for (int a = 0; a < 3; ++a)
    if (!std::isfinite(g.origin[a])) fail(what, "origin is not finite");
  for (double d : g.direction.m)
    if (!std::isfinite(d)) fail(what, "direction matrix is not finite");
  if (std::abs(determinant(g.direction)) < 1e-6) fail(what, "direction matrix is singular");
}

const Grid& grid_of(const AnyVolume& v) {
  return std::visit([](const auto& x) -> const Grid& { return x; }, v);
}
DType dtype_of(const AnyVolume& v) {
  return std::visit([](const auto& x) { return x.dtype(); }, v);
}

}  // namespace vseg
