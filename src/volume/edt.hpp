// Exact Euclidean distance transform with anisotropic spacing [Felzenszwalb & Huttenlocher,
// "Distance transforms of sampled functions", 2012; Saito & Toriwaki's separability].
//
// For the feature set F (non-zero voxels of `features`) the squared distance
//   D^2(p) = min_{f in F} sum_a (s_a (p_a - f_a))^2
// separates into three 1-D passes, one per axis a, each a lower envelope of parabolas:
//   D_a(q) = min_r [ s_a^2 (q - r)^2 + D_{a-1}(r) ],  D_{-1} = 0 on F, +inf elsewhere.
// The lower envelope of the parabolas rooted at r (intersection of those rooted at r < q:
//   x* = ((D(q) + s^2 q^2) - (D(r) + s^2 r^2)) / (2 s^2 (q - r)) )
// is built in one sweep and read back in a second one: O(n) per line, O(N) in total.
// The argmin r of each pass carries the index of the nearest feature voxel along, so the
// transform also returns the nearest-feature map. Squared distances are computed in double:
// on a fixed spacing every D^2 is summed in the order x, y, z, the same as the brute-force
// oracle in the tests, so results agree bit for bit.
//
// Layout: the x pass works on contiguous lines and is fused with the y pass per z-slice (the
// slice of doubles stays in cache between the two, in a per-thread buffer); only the
// nearest-feature index of the x+y passes is stored for the whole volume, and the z pass
// recomputes each input D^2 from it with the same operations (bit for bit), so the
// transform holds 4 bytes a voxel besides its output (issue 19: memory at clinical sizes).
// The y and z passes gather 16 neighbouring columns (x-adjacent, one cache line of 16 u32)
// into a small block so every cache line fetched is used in full, run the 1-D pass per
// column and scatter back; edt() takes the square root as the z pass scatters, into the
// float output.
// OpenMP over slices/blocks; results do not depend on the number of threads.
#pragma once
#include <cstdint>
#include <limits>
#include <vector>

#include "volume/volume.hpp"

namespace vseg {

inline constexpr std::uint32_t NO_FEATURE = std::numeric_limits<std::uint32_t>::max();

// Squared distance (mm^2) from every voxel centre to the nearest non-zero voxel centre of
// `features`; +inf everywhere when there is none. When `nearest` is given it receives
// #voxels linear indices of a nearest feature voxel (NO_FEATURE when there is none; ties
// broken deterministically). Same grid as the input; 32-bit indices cap it at 2^32-1 voxels.
Volume<double> edt_squared(const Volume<std::uint8_t>& features, std::vector<std::uint32_t>* nearest = nullptr);
// The same into D, reused when it already has the right size (no allocation and serial
// first touch of a new volume: for repeated transforms).
void edt_squared(const Volume<std::uint8_t>& features, Volume<double>& D, std::vector<std::uint32_t>* nearest = nullptr);

// sqrt of edt_squared, in mm, as float.
Volume<float> edt(const Volume<std::uint8_t>& features, std::vector<std::uint32_t>* nearest = nullptr);

}  // namespace vseg
