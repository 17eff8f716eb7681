// INRIMAGE-4 volumes (.inr, .inr.gz; the format of Inria's tools, CGAL and MEDIT): read and
// write.
//
// Layout: a text header of a multiple of 256 bytes,
//     #INRIMAGE-4#{
//     XDIM=128            (also YDIM, ZDIM; VDIM = values per voxel, must be 1)
//     TYPE=unsigned fixed (or "signed fixed", "float")
//     PIXSIZE=16 bits     (8, 16, 32, 64)
//     SCALE=2**0          (ignored)
//     CPU=decm            (byte order: decm, alpha, pc = little endian; sun, sgi = big)
//     VX=0.5              (also VY, VZ: voxel size in mm)
//     XO=0                (also YO, ZO: optional origin, an extension several tools write)
//     <newline padding>
//     ##}
// then the voxels, x fastest. The whole file may be gzip'd (.inr.gz).
//
// Geometry: INRIMAGE-4's core has no orientation. The reader takes direction = identity
// unless the file carries vseg's comment line "#VSEG_DIRECTION=d00 d01 ... d22" (row-major,
// 17 significant digits; "#" lines are comments to every other reader), and origin = (XO, YO,
// ZO) when present (else 0). The writer always writes VX/VY/VZ, XO/YO/ZO and the direction
// comment, so vseg round-trips exactly while other readers see an axis-aligned image.
#pragma once
#include <string>

#include "volume/volume.hpp"

namespace vseg {

AnyVolume read_inrimage(const std::string& path);
// gzip'd when the path ends in .gz.
void write_inrimage(const std::string& path, const AnyVolume& v);

}  // namespace vseg
