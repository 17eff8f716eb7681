// Volume<T>: a 3-D image with its physical geometry.
//
// Storage: x fastest, data[i + nx*(j + ny*k)].
// Geometry (voxel-centre convention): the integer index (i, j, k) is the CENTRE of a voxel,
// which covers [i - 1/2, i + 1/2] x ... in index space. Its world position in mm is
//     P = origin + direction * diag(spacing) * (i, j, k)^T
// so `origin` is the centre of voxel (0, 0, 0) and the columns of `direction` are the unit
// world directions of the i, j and k axes.
// World frame: LPS (x to the patient's Left, y Posterior, z Superior), as in DICOM, ITK,
// MetaImage and NRRD "left-posterior-superior". Readers of RAS formats (NIfTI) negate the
// first two world axes on the way in, writers on the way out.
#pragma once
#include <algorithm>
#include <array>
#include <cstdint>
#include <limits>
#include <memory>
#include <new>
#include <string>
#include <type_traits>
#include <utility>
#include <variant>
#include <vector>

#include "core/error.hpp"
#include "core/uninit_vector.hpp"
#include "core/vec3.hpp"

namespace vseg {

enum class DType : std::uint8_t { u8, i16, u16, i32, f32, f64 };

template <class T> constexpr DType dtype_of();
template <> constexpr DType dtype_of<std::uint8_t>() { return DType::u8; }
template <> constexpr DType dtype_of<std::int16_t>() { return DType::i16; }
template <> constexpr DType dtype_of<std::uint16_t>() { return DType::u16; }
template <> constexpr DType dtype_of<std::int32_t>() { return DType::i32; }
template <> constexpr DType dtype_of<float>() { return DType::f32; }
template <> constexpr DType dtype_of<double>() { return DType::f64; }

const char* dtype_name(DType t);     // "uint8", "int16", ...
std::size_t dtype_size(DType t);     // bytes per voxel

// Geometry of a grid, separate from its values so it can be compared and copied alone.
struct Grid {
  std::array<std::int64_t, 3> dims{0, 0, 0};  // nx, ny, nz
  Vec3 spacing{1, 1, 1};                      // mm, all > 0
  Vec3 origin{0, 0, 0};                       // mm, world position of voxel (0,0,0) centre
  Mat3 direction = Mat3::identity();          // columns: world directions of i, j, k

  std::int64_t nx() const { return dims[0]; }
  std::int64_t ny() const { return dims[1]; }
  std::int64_t nz() const { return dims[2]; }
  std::size_t num_voxels() const { return std::size_t(dims[0] * dims[1] * dims[2]); }
  std::size_t index(std::int64_t i, std::int64_t j, std::int64_t k) const {
    return std::size_t(i + dims[0] * (j + dims[1] * k));
  }
  // Continuous index (i, j, k) -> world mm.
  Vec3 index_to_world(Vec3 ijk) const {
    return origin + direction * Vec3{ijk.x * spacing.x, ijk.y * spacing.y, ijk.z * spacing.z};
  }
  // World mm -> continuous index (exact inverse of index_to_world for orthonormal direction).
  Vec3 world_to_index(Vec3 p) const {
    Vec3 q = inverse(direction) * (p - origin);
    return {q.x / spacing.x, q.y / spacing.y, q.z / spacing.z};
  }
  // A world point clamped, in index space, into the box of the voxel centres (index 0 .. n - 1
  // along each axis).
  Vec3 clamp_to_box(Vec3 p) const {
    const Vec3 q = world_to_index(p);
    return index_to_world({std::clamp(q.x, 0.0, double(dims[0] - 1)), std::clamp(q.y, 0.0, double(dims[1] - 1)),
                           std::clamp(q.z, 0.0, double(dims[2] - 1))});
  }
  // Index -> world as one matrix-vector product: world = A * ijk + origin, A = D * diag(s).
  Mat3 index_to_world_matrix() const {
    Mat3 a = direction;
    for (int r = 0; r < 3; ++r) {
      a(r, 0) *= spacing.x;
      a(r, 1) *= spacing.y;
      a(r, 2) *= spacing.z;
    }
    return a;
  }
  bool same_geometry(const Grid& o) const {
    return dims == o.dims && spacing == o.spacing && origin == o.origin && direction == o.direction;
  }
};

// Throws Error("<what>: ...") when dims are not positive, their product overflows or exceeds
// max_voxels, or spacing is zero, negative or not finite. `what` names the file or source.
void validate_grid(const Grid& g, const std::string& what,
                   std::size_t max_voxels = std::size_t(1) << 34);

// Allocator of voxel storage (core/uninit_vector.hpp): value-less construction (vector(n),
// resize(n)) leaves arithmetic voxels unwritten, so a kernel that writes every voxel of its
// output allocates it without a serial zero pass and first touches its pages inside its own
// parallel loop (a serial zero fill of a large volume costs about as much as a 2-thread
// Gaussian of it; figures: paper/measurements_from_code_comments.md); blocks of >= 4 MiB are
// on 2 MiB transparent huge pages, so a fresh volume is faulted in far fewer pages
// (bench_volume's "probe: new 64 MiB" times that first touch).
template <class T>
using VoxelAllocator = DefaultInitAllocator<T>;

// Voxel storage; NOTE: data.resize(n) leaves new voxels unwritten (VoxelAllocator).
template <class T>
using VoxelVector = std::vector<T, VoxelAllocator<T>>;

// Voxels compare equal to a plain vector of the same values (tests write expected voxels so).
template <class T>
bool operator==(const VoxelVector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() && std::equal(a.begin(), a.end(), b.begin());
}

// Tag of the constructor that leaves the voxels unwritten (the caller writes every voxel).
struct Uninitialized {};
inline constexpr Uninitialized uninitialized{};

template <class T>
struct Volume : Grid {
  static_assert(std::is_arithmetic_v<T>);
  using value_type = T;
  VoxelVector<T> data;  // #voxels, x fastest

  Volume() = default;
  explicit Volume(const Grid& g, T fill = T(0)) : Grid(g), data(g.num_voxels(), fill) {}
  // Voxels unwritten: for outputs that a (parallel) kernel writes in full, so that the pages
  // are first touched by the threads of that kernel instead of a serial fill.
  Volume(const Grid& g, Uninitialized) : Grid(g), data(g.num_voxels()) {}
  Volume(std::int64_t nx, std::int64_t ny, std::int64_t nz, T fill = T(0)) {
    dims = {nx, ny, nz};
    data.assign(num_voxels(), fill);
  }
  const Grid& grid() const { return *this; }
  T& operator()(std::int64_t i, std::int64_t j, std::int64_t k) { return data[index(i, j, k)]; }
  T operator()(std::int64_t i, std::int64_t j, std::int64_t k) const { return data[index(i, j, k)]; }
  static constexpr DType dtype() { return dtype_of<T>(); }
};

// A volume of any supported voxel type, as files deliver them.
using AnyVolume = std::variant<Volume<std::uint8_t>, Volume<std::int16_t>, Volume<std::uint16_t>,
                               Volume<std::int32_t>, Volume<float>, Volume<double>>;

const Grid& grid_of(const AnyVolume& v);
DType dtype_of(const AnyVolume& v);

// Value conversion keeping the geometry. Narrowing conversions round to nearest and
// saturate at the limits of U.
template <class U, class T>
Volume<U> convert_volume(const Volume<T>& in) {
  Volume<U> out;
  static_cast<Grid&>(out) = in.grid();
  out.data.resize(in.data.size());
  for (std::size_t n = 0; n < in.data.size(); ++n) {
    if constexpr (std::is_floating_point_v<U>) {
      out.data[n] = U(in.data[n]);
    } else {
      double v = double(in.data[n]);
      if constexpr (std::is_floating_point_v<T>) v = std::nearbyint(v);
      if (!(v >= double(std::numeric_limits<U>::lowest()))) v = double(std::numeric_limits<U>::lowest());
      if (v > double(std::numeric_limits<U>::max())) v = double(std::numeric_limits<U>::max());
      out.data[n] = U(v);
    }
  }
  return out;
}

template <class U>
Volume<U> convert_volume(const AnyVolume& in) {
  return std::visit([](const auto& v) { return convert_volume<U>(v); }, in);
}

}  // namespace vseg
