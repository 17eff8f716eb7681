// Medial axis of the image-edge distance transform [thesis 5.2, control space steps 1-2].
//
// Input: the edge mask E, its distance transform D(p) = min_{e in E} |p - e| (mm) and the
// nearest-edge map F(p) (edt.hpp). A voxel p with D(p) > r_min = min_radius_vox * max_a s_a
// is a medial-axis voxel when either
//  (a) ridge criterion (theta-medial axis, after Attali & Lachaud's lambda/theta axes):
//      for some 6-neighbour q with D(p) >= D(q), the nearest edge points of p and q are seen
//      from p under an angle larger than theta:
//          angle( F(p) - p, F(q) - p ) > theta        (default theta = 120 degrees);
//      this marks the voxels where the nearest-edge map jumps across the bisector of two
//      distinct edge sheets; D(p) >= D(q) keeps the one of the pair farther from the edges.
//      Ridges of bends sharper than theta (e.g. the 90-degree bisector sheets of a convex box
//      edge) are excluded, which keeps the axis stable under edge noise. theta = 120: on
//      digitised sphere shells (r = 7..16 voxels) 90 degrees leaves 70-270 spurious voxels
//      in the staircase pockets next to the shell, 120 degrees none (only the centre);
//  (b) local maximum: p is not on the volume border and D(p) >= D(q) for all 26
//      neighbours q ("local maxima of the distance transform", thesis 5.2 step 2).
// r_min (default one voxel) keeps voxels touching the edge sheet out: in the concave steps of
// a digital surface (a voxel with edge voxels on two or three perpendicular sides) the
// nearest-edge map jumps by up to 135 degrees although no second sheet is there. The price: a gap
// of at most two voxels between two edge sheets has no medial axis, so its lfs comes from
// the next medial voxel (larger); L_min bounds the sizing there anyway.
// Output: a mask on the grid of D, 1 = medial voxel. OpenMP over slices; deterministic.
#pragma once
#include <cstdint>
#include <vector>

#include "volume/volume.hpp"

namespace vseg {

struct MedialAxisParams {
  double theta_deg = 120;       // ridge angle threshold, (0, 180)
  double min_radius_vox = 1.0;  // medial voxels need D > min_radius_vox * (largest spacing)
};

// dist: #voxels edge distance (mm) from edt(); nearest: #voxels nearest edge voxel indices
// from the same call. Throws Error when the sizes disagree or theta is out of range.
Volume<std::uint8_t> medial_axis(const Volume<float>& dist, const std::vector<std::uint32_t>& nearest,
                                 const MedialAxisParams& params = {});

}  // namespace vseg
