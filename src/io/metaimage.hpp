// MetaImage (ITK/VTK) volumes: .mha (header + data in one file) and .mhd (header; data in a
// separate file). Read and write.
//
// The header is text, one "Key = Value" per line, ending with the ElementDataFile line.
// Keys read (case-insensitive; unknown keys are ignored):
//   ObjectType (Image), NDims (1..3), DimSize, ElementSpacing (else ElementSize, else 1),
//   Offset | Origin | Position (world position of voxel (0,0,0)'s centre, LPS mm),
//   TransformMatrix | Orientation | Rotation (NDims^2 numbers: the direction matrix listed
//   COLUMN BY COLUMN, i.e. the first NDims numbers are the world direction of the i axis -
//   ITK's convention), ElementType (MET_UCHAR MET_CHAR MET_USHORT MET_SHORT MET_UINT MET_INT
//   MET_ULONG MET_LONG (4 bytes) MET_ULONG_LONG MET_LONG_LONG MET_FLOAT MET_DOUBLE),
//   ElementNumberOfChannels (must be 1), BinaryData (must be True),
//   BinaryDataByteOrderMSB | ElementByteOrderMSB, CompressedData (zlib stream),
//   CompressedDataSize, HeaderSize (bytes to skip in a separate data file; -1 = the data
//   is at the end of the file), ElementDataFile (LOCAL = data follows the header line;
//   otherwise a file name relative to the header's folder; LIST and %d patterns are
//   rejected). AnatomicalOrientation, CenterOfRotation and the like are accepted and ignored:
//   the geometry is fully given by Offset and TransformMatrix.
// MetaImage's world frame is LPS, like vseg's, so no axis flip is applied.
//
// Writing: .mha puts the data after the header; .mhd writes the data beside it as
// <stem>.raw (or <stem>.zraw when compressed), the data file first, then the header, each
// atomically; if the header fails the data file is removed. Numbers use up to 17
// significant digits, so geometry round-trips exactly.
#pragma once
#include <string>

#include "volume/volume.hpp"

namespace vseg {

AnyVolume read_metaimage(const std::string& path);

struct MetaImageWriteOptions {
  bool compress = false;  // CompressedData = True (zlib)
};
void write_metaimage(const std::string& path, const AnyVolume& v, const MetaImageWriteOptions& opt = {});

}  // namespace vseg
