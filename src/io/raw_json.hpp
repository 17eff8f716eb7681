// Raw voxel data with a JSON sidecar, and the voxel codec every volume format shares.
//
// ---- Sidecar format --------------------------------------------------------------------
// A volume FILE.raw (voxels only, x fastest: data[i + nx*(j + ny*k)]) is described by
// FILE.json beside it:
//   {
//     "format": "vseg-raw",              // optional on read, always written
//     "version": 1,                      // optional on read; > 1 is rejected
//     "dims": [nx, ny, nz],              // positive integers
//     "spacing": [sx, sy, sz],           // mm, > 0 (optional, default [1, 1, 1])
//     "origin": [ox, oy, oz],            // LPS mm of the centre of voxel (0,0,0) (default 0)
//     "direction": [d00, d01, d02,       // 3x3 ROW-MAJOR: column c is the world direction of
//                   d10, d11, d12,       // index axis c (default identity)
//                   d20, d21, d22],
//     "dtype": "int16",                  // uint8 int8 uint16 int16 uint32 int32 uint64 int64
//                                        // float32 float64 ("float"/"double" also accepted)
//     "byte_order": "little",            // "little" or "big" (default "little")
//     "data_file": "FILE.raw",           // optional; relative to the sidecar's folder
//     "header_bytes": 0                  // optional; bytes to skip at the start of the data file
//   }
// Numbers are written with 17 significant digits where needed, so geometry round-trips
// exactly. Either FILE.raw or FILE.json may be given to read_raw_json / write_raw_json.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "volume/volume.hpp"

namespace vseg {

// ---- Voxel codec --------------------------------------------------------------------------
// The voxel types files hold; Volume keeps six of them and widens the rest (volume_io.hpp):
// int8 -> int16, uint32/int64/uint64 -> int32 when every value fits, else float64.
enum class RawType : std::uint8_t { u8, i8, u16, i16, u32, i32, u64, i64, f32, f64 };

const char* raw_type_name(RawType t);  // "uint8", "int8", ..., "float32", "float64"
std::size_t raw_type_size(RawType t);
// Accepts raw_type_name() spellings plus "float" and "double"; false when unknown.
bool parse_raw_type(const std::string& name, RawType* out);
RawType raw_type_of(DType t);
bool host_is_big_endian();

// Decodes g.num_voxels() values of type t in the given byte order from data[0, n) into a
// volume with geometry g (widening as above). Throws Error("<what>: truncated file ...")
// when n is too small; surplus bytes are ignored.
AnyVolume decode_voxels(const Grid& g, RawType t, bool big_endian, const std::uint8_t* data, std::size_t n,
                        const std::string& what);
// The voxel bytes of v in its own type and the given byte order.
std::vector<std::uint8_t> encode_voxels(const AnyVolume& v, bool big_endian = false);
// Intensity scaling y = slope * x + intercept (NIfTI scl_*, DICOM Rescale*). slope == 0 or
// (slope == 1 and intercept == 0) means none and returns v unchanged. With an integral slope
// and intercept on integer voxels whose scaled range fits int16 (else int32) the result stays
// integral; otherwise it is float32 (float64 when the input is float64).
AnyVolume apply_intensity_scaling(AnyVolume v, double slope, double intercept);

// ---- Raw + JSON sidecar ----------------------------------------------------------------
// Paths: "x.raw" or "x.json" both name the pair (x.raw, x.json).
AnyVolume read_raw_json(const std::string& path);
// Writes x.raw then x.json, each atomically; if the sidecar fails the .raw is removed.
void write_raw_json(const std::string& path, const AnyVolume& v, bool big_endian = false);

// Helpers shared by the readers: the path with its last extension replaced, and a path
// relative to the folder of `base` (absolute `rel` is returned unchanged).
std::string replace_extension(const std::string& path, const std::string& new_ext);
std::string sibling_path(const std::string& base, const std::string& rel);
// Reads bytes [offset, offset + n) of a file; n == SIZE_MAX means to the end. Throws
// Error("<path>: truncated ...") when the file is shorter than offset (+ n). Only those n
// bytes are read (the size is checked first); a FIFO or a device is refused, unopened.
std::vector<std::uint8_t> read_file_range(const std::string& path, std::size_t offset, std::size_t n);

}  // namespace vseg
