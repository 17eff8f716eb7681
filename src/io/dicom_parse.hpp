// DICOM file parsing: one file's data set -> the attributes a volume reader needs.
//
// Supported encodings (DICOM PS3.5 §7, §A):
//   - Part-10 files: 128-byte preamble, "DICM", then the File Meta group (0002,xxxx), which is
//     always explicit VR little endian, then the data set in the transfer syntax named by
//     (0002,0010);
//   - files without the preamble (the meta group starts at byte 0), and bare data sets without
//     any meta group (implicit VR little endian, the DICOM default, unless the first element
//     carries a valid explicit VR);
//   - transfer syntaxes 1.2.840.10008.1.2 (implicit VR LE) and 1.2.840.10008.1.2.1 (explicit
//     VR LE). Every other one (JPEG, JPEG-LS, JPEG 2000, RLE, deflate, big endian, MPEG/HEVC)
//     throws Error("<file>: unsupported transfer syntax <UID> (<name>)").
// Sequences of defined or undefined length, items of either kind and UN elements of undefined
// length (implicit VR inside, PS3.5 §6.2.2) are skipped structurally; only top-level attributes
// are taken, so a Rows inside an icon-image sequence never overrides the image's own.
#pragma once
#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace vseg {

namespace dicom_uid {
inline constexpr const char* implicit_le = "1.2.840.10008.1.2";
inline constexpr const char* explicit_le = "1.2.840.10008.1.2.1";
}  // namespace dicom_uid

// Human-readable name of a transfer syntax UID ("JPEG Baseline (Process 1)"), "unknown" if
// the UID is not a transfer syntax this table knows.
const char* transfer_syntax_name(const std::string& uid);

// The attributes of one image file. `has_*` flags tell which optional ones were present.
struct DicomImageHeader {
  std::string path;
  std::string transfer_syntax;      // (0002,0010); implicit LE when the file has no meta group
  std::string sop_class_uid;        // (0008,0016), or (0002,0002) when absent
  std::string series_uid;           // (0020,000E)
  std::string modality;             // (0008,0060)
  int rows = 0, columns = 0;        // (0028,0010), (0028,0011)
  int bits_allocated = 0;           // (0028,0100)
  int bits_stored = 0;              // (0028,0101); defaults to bits_allocated
  int pixel_representation = 0;     // (0028,0103): 0 unsigned, 1 two's complement
  int samples_per_pixel = 1;        // (0028,0002)
  int number_of_frames = 1;         // (0028,0008)
  int instance_number = 0;          // (0020,0013)
  std::array<double, 2> pixel_spacing{1, 1};  // (0028,0030): [between rows, between columns] mm
  double slice_thickness = 0;       // (0018,0050)
  double spacing_between_slices = 0;// (0018,0088)
  std::array<double, 3> position{0, 0, 0};            // (0020,0032) ImagePositionPatient, mm LPS
  std::array<double, 6> orientation{1, 0, 0, 0, 1, 0};// (0020,0037) row cosine, column cosine
  double rescale_slope = 1, rescale_intercept = 0;    // (0028,1053), (0028,1052)
  bool has_pixel_spacing = false, has_position = false, has_orientation = false;
  bool has_pixel_data = false;
  std::size_t pixel_offset = 0;     // byte offset of the PixelData value in the file
  std::size_t pixel_length = 0;     // its declared length in bytes
  std::size_t file_size = 0;
  // Stored-value range over the first frame (after masking to bits_stored and sign
  // extension), filled by parse_dicom_image when the pixel data is present.
  std::int64_t raw_min = 0, raw_max = 0;
};

// Quick test: does this look like a DICOM file at all (Part-10 magic, or a meta group or a
// plausible group-0008 element at byte 0)? Never throws.
bool looks_like_dicom(const std::uint8_t* data, std::size_t n);

// Parses an image file held in memory. Throws Error("<path>: ...") for a truncated or
// malformed file, an unsupported transfer syntax, a missing PixelData in an image, pixel
// data shorter than Rows*Columns*BitsAllocated/8, SamplesPerPixel != 1, BitsAllocated not in
// {8, 16, 32}, or more than one frame. Returns false (without throwing) when the file is a
// DICOM object without an image (no Rows/Columns and no PixelData: DICOMDIR, SR, ...).
bool parse_dicom_image(const std::uint8_t* data, std::size_t n, const std::string& path,
                       DicomImageHeader& out);

// Decodes the first frame's stored values into out[0 .. rows*columns): masked to
// bits_stored and sign-extended when pixel_representation == 1 (no rescale applied).
// `file_data` is the same file the header was parsed from.
void decode_dicom_frame(const DicomImageHeader& h, const std::uint8_t* file_data, std::int64_t* out);

}  // namespace vseg
