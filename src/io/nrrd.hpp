// NRRD volumes: .nrrd (header + data) and .nhdr (detached header). Read only.
//
// The header starts with the magic "NRRD000N" (N = 1..5), then "field: value" lines
// ("#" comments and "key:=value" pairs are skipped) up to an empty line; attached data
// follows that line. Fields used:
//   dimension (3, or 2 -> nz = 1), type (every NRRD spelling of the 8/16/32/64-bit integer
//   and float types: "uchar", "unsigned char", "uint8", "uint8_t", "short", "signed short int",
//   "int16", "ushort", ..., "longlong", "ulonglong", "float", "double"; "block" is rejected),
//   sizes, endian (little/big), encoding (raw, gzip/gz, ascii/text/txt; bzip2 and hex are
//   rejected), byte skip (raw: -1 = data at the end of the file; gzip: applied after
//   decompression), line skip, data file / datafile (a file name relative to the header's
//   folder; "LIST" and "%d" patterns are rejected),
//   space: left-posterior-superior | LPS, right-anterior-superior | RAS,
//          left-anterior-superior | LAS, scanner-xyz and 3D-right-handed (taken as LPS),
//   space dimension (3), space directions "(x,y,z) (x,y,z) (x,y,z)" (each vector = the world
//   step of one index axis, so spacing = its length and direction = it normalised),
//   space origin "(x,y,z)", and - when there are no space directions - spacings (default 1).
// RAS and LAS coordinates are converted to vseg's LPS by negating x (and y for RAS).
// "centers"/"kinds"/"thicknesses"/"measurement frame" are accepted and ignored; a
// non-spatial axis (space direction "none") is rejected because only scalar 3-D volumes are
// supported.
#pragma once
#include <string>

#include "volume/volume.hpp"

namespace vseg {

AnyVolume read_nrrd(const std::string& path);

}  // namespace vseg
