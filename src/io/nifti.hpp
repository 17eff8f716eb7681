// NIfTI-1 single-file volumes (.nii, .nii.gz): read and write.
//
// ---- World frames ---------------------------------------------------------------------------
// NIfTI world coordinates are RAS+ (x to the Right, y Anterior, z Superior); vseg's are LPS+
// (volume/volume.hpp). With F = diag(-1, -1, 1):
//     P_lps = F * P_ras,   so   origin_lps = F * t_ras,   direction_lps = F * R_ras
// and the same F converts back on write. The voxel-centre convention is shared: NIfTI's
// affine maps the integer index (i, j, k) to the centre of that voxel, like vseg's grid.
//
// ---- Which transform is read ------------------------------------------------------------
//   sform_code > 0:  P_ras = S * (i, j, k, 1)^T with S the 3x4 srow_x/y/z matrix (preferred,
//                    it is the more general affine). spacing_c = |column c of S|, direction
//                    column c = column c / spacing_c, origin = column 3. A degenerate sform
//                    (a zero column or a singular matrix) gives way to a valid qform.
//   else qform_code > 0 ("method 2"): quaternion (b, c, d), a = sqrt(1 - b^2 - c^2 - d^2),
//                    R = [[a²+b²-c²-d², 2(bc-ad),    2(bd+ac)   ],
//                         [2(bc+ad),    a²+c²-b²-d², 2(cd-ab)   ],
//                         [2(bd-ac),    2(cd+ab),    a²+d²-b²-c²]],
//                    its third column multiplied by qfac = pixdim[0] (0 read as 1);
//                    spacing = |pixdim[1..3]|, origin = (qoffset_x, y, z).
//   else ("method 1", Analyze-style): spacing = pixdim, origin 0, R = identity in RAS, i.e.
//                    direction diag(-1, -1, 1) in LPS (as ITK and 3D Slicer read it).
// Spatial units (xyzt_units & 7): metres and micrometres are converted to mm; unknown = mm.
//
// ---- Voxels ---------------------------------------------------------------------------------
// datatypes uint8 (2), int16 (4), int32 (8), float32 (16), float64 (64), int8 (256),
// uint16 (512), uint32 (768), int64 (1024), uint64 (1280); int8 and the 32/64-bit unsigned
// and int64 types are widened as volume_io.hpp says. Other datatypes (complex, RGB, ...)
// are rejected. Both byte orders are read (detected from sizeof_hdr). scl_slope/scl_inter
// are applied by apply_intensity_scaling (raw_json.hpp): slope 0 means none.
// 4-D files are accepted only when dim[4..7] are all 1. NIfTI-2 (sizeof_hdr 540) and
// header/image pairs (magic "ni1") are rejected with a clear message.
//
// ---- Writing and exact geometry ----------------------------------------------------------
// The writer stores little-endian "n+1" files, datatype = the volume's type, both the sform
// and the qform (sform_code = qform_code = 1, scanner), pixdim = spacing, xyzt_units = mm.
// The header stores geometry as float32, which cannot hold arbitrary doubles. So the writer
// also adds one header extension (ecode 6, "comment") holding the exact double geometry as
// text: "vseg-geometry {json}". The reader uses it only when rounding its values to float32
// reproduces the stored srow_x/y/z bit for bit (so a file whose header was edited by another
// tool falls back to the header); other readers ignore the extension.
#pragma once
#include <string>

#include "volume/volume.hpp"

namespace vseg {

struct NiftiInfo {
  int datatype = 0;             // NIfTI datatype code as stored
  bool big_endian = false;      // file byte order
  int sform_code = 0, qform_code = 0;
  const char* transform = "";   // "sform", "qform" or "pixdim": which geometry was used
  bool exact_geometry = false;  // the vseg-geometry extension matched and was used
  double scl_slope = 0, scl_inter = 0;
};

AnyVolume read_nifti(const std::string& path, NiftiInfo* info = nullptr);

struct NiftiWriteOptions {
  bool exact_geometry_extension = true;  // add the "vseg-geometry" extension (see above)
  int gzip_level = 6;                    // .gz: zlib level 0 (stored) .. 9
};
// Writes .nii, or gzip'd when the path ends in .gz: the header one gzip member, the voxels
// pieces of 4 MiB deflated in parallel, each its own member (io/gzip.hpp gzip_members; a
// multi-member .nii.gz is a valid gzip file: zlib's gzread, hence ITK / 3D Slicer, and
// Python's gzip, hence nibabel, read it whole). The voxels are written from the volume's
// memory (no copy on a little-endian host).
void write_nifti(const std::string& path, const AnyVolume& v, const NiftiWriteOptions& opt = {});
template <class T>
void write_nifti(const std::string& path, const Volume<T>& v, const NiftiWriteOptions& opt = {});

}  // namespace vseg
