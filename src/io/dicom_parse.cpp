// DICOM data-set parsing (PS3.5 §7 data elements, §7.5 sequences, §A transfer syntaxes).
//
// Element header layouts (little endian):
//   implicit VR:               tag(4) length(4) value
//   explicit VR, short form:   tag(4) VR(2) length(2) value
//   explicit VR, long form:    tag(4) VR(2) 0000 length(4) value   for OB OD OF OL OV OW SQ
//                                                                      UC UN UR UT SV UV
//   item / delimiters:         (FFFE,E000|E00D|E0DD) length(4), never a VR
// A length of FFFFFFFF is "undefined": the value is a sequence of items closed by a sequence
// delimitation item (FFFE,E0DD); an item of undefined length is closed by (FFFE,E00D).
#include "io/dicom_parse.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string_view>

#include "core/error.hpp"

namespace vseg {
namespace {

constexpr std::uint32_t kUndefined = 0xFFFFFFFFu;
constexpr int kMaxDepth = 64;  // nesting guard against hostile files

constexpr std::uint32_t tag_of(std::uint16_t g, std::uint16_t e) { return (std::uint32_t(g) << 16) | e; }

constexpr std::uint32_t kItem = tag_of(0xFFFE, 0xE000);
constexpr std::uint32_t kItemDelim = tag_of(0xFFFE, 0xE00D);
constexpr std::uint32_t kSeqDelim = tag_of(0xFFFE, 0xE0DD);
constexpr std::uint32_t kPixelData = tag_of(0x7FE0, 0x0010);

std::string tag_str(std::uint32_t t) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "(%04X,%04X)", unsigned(t >> 16), unsigned(t & 0xFFFF));
  return buf;
}

bool is_vr_char(std::uint8_t c) { return c >= 'A' && c <= 'Z'; }
bool long_form_vr(const char vr[2]) {
  static const char* longs[] = {"OB", "OD", "OF", "OL", "OV", "OW", "SQ", "UC", "UN", "UR", "UT", "SV", "UV"};
  for (const char* l : longs)
    if (vr[0] == l[0] && vr[1] == l[1]) return true;
  return false;
}

struct Element {
  std::uint32_t tag = 0;
  char vr[2] = {0, 0};       // "\0\0" when implicit or an item tag
  std::uint32_t length = 0;
  std::size_t value = 0;     // offset of the value
  bool undefined() const { return length == kUndefined; }
};

class Parser {
 public:
  Parser(const std::uint8_t* d, std::size_t n, const std::string& path) : d_(d), n_(n), path_(path) {}

  std::uint16_t u16(std::size_t o) const { return std::uint16_t(d_[o] | (d_[o + 1] << 8)); }
  std::uint32_t u32(std::size_t o) const {
    return std::uint32_t(d_[o]) | (std::uint32_t(d_[o + 1]) << 8) | (std::uint32_t(d_[o + 2]) << 16) |
           (std::uint32_t(d_[o + 3]) << 24);
  }

  [[noreturn]] void truncated(std::size_t at, const std::string& what) const {
    fail(path_, "truncated file (" + what + " at byte " + std::to_string(at) + ", file has " +
                    std::to_string(n_) + " bytes)");
  }

  // Reads the element header at `pos`; explicit selects the VR encoding.
  Element read_header(std::size_t pos, bool explicit_vr) const {
    if (n_ - pos < 8) truncated(pos, "element header");
    Element e;
    e.tag = tag_of(u16(pos), u16(pos + 2));
    if ((e.tag >> 16) == 0xFFFE || !explicit_vr) {
      e.length = u32(pos + 4);
      e.value = pos + 8;
      return e;
    }
    e.vr[0] = char(d_[pos + 4]);
    e.vr[1] = char(d_[pos + 5]);
    if (!is_vr_char(d_[pos + 4]) || !is_vr_char(d_[pos + 5]))
      fail(path_, "malformed element " + tag_str(e.tag) + " at byte " + std::to_string(pos) +
                      ": invalid explicit VR bytes");
    if (long_form_vr(e.vr)) {
      if (n_ - pos < 12) truncated(pos, "element header");
      e.length = u32(pos + 8);
      e.value = pos + 12;
    } else {
      e.length = u16(pos + 6);
      e.value = pos + 8;
    }
    return e;
  }

  // Position just past a defined-length value, bounds-checked.
  std::size_t end_of(const Element& e) const {
    if (e.value > n_ || n_ - e.value < e.length)
      truncated(e.value, "element " + tag_str(e.tag) + " declares " + std::to_string(e.length) + " bytes");
    return e.value + e.length;
  }

  // Skips a sequence value of undefined length starting at `pos`; returns the position after
  // its sequence delimitation item. Items may have defined or undefined length.
  std::size_t skip_sequence(std::size_t pos, bool explicit_vr, int depth) const {
    if (depth > kMaxDepth) fail(path_, "sequences nested deeper than " + std::to_string(kMaxDepth));
    for (;;) {
      Element it = read_header(pos, explicit_vr);
      if (it.tag == kSeqDelim) return it.value;
      if (it.tag != kItem)
        fail(path_, "malformed sequence: expected an item tag at byte " + std::to_string(pos) + ", found " +
                        tag_str(it.tag));
      pos = it.undefined() ? skip_item(it.value, explicit_vr, depth + 1) : end_of(it);
    }
  }

  // Skips the elements of an item of undefined length; returns the position after (FFFE,E00D).
  std::size_t skip_item(std::size_t pos, bool explicit_vr, int depth) const {
    if (depth > kMaxDepth) fail(path_, "sequences nested deeper than " + std::to_string(kMaxDepth));
    for (;;) {
      Element e = read_header(pos, explicit_vr);
      if (e.tag == kItemDelim) return e.value;
      pos = skip_value(e, explicit_vr, depth);
    }
  }

  // Position after the element's value, skipping nested sequences of undefined length.
  std::size_t skip_value(const Element& e, bool explicit_vr, int depth) const {
    if (!e.undefined()) return end_of(e);
    if (e.tag == kPixelData) return skip_sequence(e.value, explicit_vr, depth + 1);  // fragments
    // An explicit-VR UN of undefined length holds implicit-VR items (PS3.5 §6.2.2 note).
    bool inner_explicit = explicit_vr && !(e.vr[0] == 'U' && e.vr[1] == 'N');
    return skip_sequence(e.value, inner_explicit, depth + 1);
  }

  // An element of undefined length (0xFFFFFFFF) has no text: its length is a marker, not a
  // byte count (fuzz_dicom crash-9194da68: a file-meta element of undefined length was read
  // 4 GB past the buffer).
  std::string_view text(const Element& e) const {
    if (e.undefined()) return {};
    std::string_view s(reinterpret_cast<const char*>(d_ + e.value), e.length);
    while (!s.empty() && (s.back() == ' ' || s.back() == '\0')) s.remove_suffix(1);
    while (!s.empty() && s.front() == ' ') s.remove_prefix(1);
    return s;
  }

  int us(const Element& e, const char* name) const {
    if (e.length < 2) fail(path_, std::string(name) + " " + tag_str(e.tag) + " has length " + std::to_string(e.length));
    return u16(e.value);
  }

  // Backslash-separated decimal strings (DS / IS) -> exactly `count` numbers.
  template <std::size_t N>
  void numbers(const Element& e, const char* name, std::array<double, N>& out) const {
    std::string_view s = text(e);
    std::size_t k = 0;
    while (true) {
      std::size_t cut = s.find('\\');
      std::string_view part = s.substr(0, cut);
      while (!part.empty() && (part.back() == ' ' || part.back() == '\0')) part.remove_suffix(1);
      while (!part.empty() && (part.front() == ' ' || part.front() == '+')) part.remove_prefix(1);
      double v = 0;
      auto [p, ec] = std::from_chars(part.data(), part.data() + part.size(), v);
      if (k >= N || ec != std::errc() || p != part.data() + part.size() || !std::isfinite(v))
        fail(path_, std::string("invalid ") + name + " " + tag_str(e.tag) + " value '" + std::string(text(e)) +
                        "' (expected " + std::to_string(N) + " number" + (N > 1 ? "s" : "") + ")");
      out[k++] = v;
      if (cut == std::string_view::npos) break;
      s.remove_prefix(cut + 1);
    }
    if (k != N)
      fail(path_, std::string("invalid ") + name + " " + tag_str(e.tag) + " value '" + std::string(text(e)) +
                      "' (expected " + std::to_string(N) + " numbers)");
  }
  double number(const Element& e, const char* name) const {
    std::array<double, 1> v{};
    numbers(e, name, v);
    return v[0];
  }
  int integer(const Element& e, const char* name) const {
    double v = number(e, name);
    if (!(std::abs(v) < 2147483647.0) || v != std::nearbyint(v))
      fail(path_, std::string("invalid ") + name + " " + tag_str(e.tag) + " value '" + std::string(text(e)) + "'");
    return int(v);
  }

 private:
  const std::uint8_t* d_;
  std::size_t n_;
  const std::string& path_;
};

bool native_syntax(const std::string& ts) { return ts == dicom_uid::implicit_le || ts == dicom_uid::explicit_le; }

// Encapsulated syntaxes keep an explicit-VR LE data set, so the header can still be read
// (to learn the series) before the syntax is refused.
bool encapsulated_syntax(const std::string& ts) {
  return ts.rfind("1.2.840.10008.1.2.4.", 0) == 0 || ts == "1.2.840.10008.1.2.5";
}

}  // namespace

const char* transfer_syntax_name(const std::string& uid) {
  struct Entry {
    const char* uid;
    const char* name;
  };
  static const Entry table[] = {
      {"1.2.840.10008.1.2", "Implicit VR Little Endian"},
      {"1.2.840.10008.1.2.1", "Explicit VR Little Endian"},
      {"1.2.840.10008.1.2.1.98", "Encapsulated Uncompressed Explicit VR Little Endian"},
      {"1.2.840.10008.1.2.1.99", "Deflated Explicit VR Little Endian"},
      {"1.2.840.10008.1.2.2", "Explicit VR Big Endian"},
      {"1.2.840.10008.1.2.4.50", "JPEG Baseline (Process 1)"},
      {"1.2.840.10008.1.2.4.51", "JPEG Extended (Process 2 & 4)"},
      {"1.2.840.10008.1.2.4.57", "JPEG Lossless, Non-Hierarchical (Process 14)"},
      {"1.2.840.10008.1.2.4.70", "JPEG Lossless, Non-Hierarchical, First-Order Prediction (Process 14 [Selection Value 1])"},
      {"1.2.840.10008.1.2.4.80", "JPEG-LS Lossless Image Compression"},
      {"1.2.840.10008.1.2.4.81", "JPEG-LS Lossy (Near-Lossless) Image Compression"},
      {"1.2.840.10008.1.2.4.90", "JPEG 2000 Image Compression (Lossless Only)"},
      {"1.2.840.10008.1.2.4.91", "JPEG 2000 Image Compression"},
      {"1.2.840.10008.1.2.4.92", "JPEG 2000 Part 2 Multi-component Image Compression (Lossless Only)"},
      {"1.2.840.10008.1.2.4.93", "JPEG 2000 Part 2 Multi-component Image Compression"},
      {"1.2.840.10008.1.2.4.94", "JPIP Referenced"},
      {"1.2.840.10008.1.2.4.95", "JPIP Referenced Deflate"},
      {"1.2.840.10008.1.2.4.100", "MPEG2 Main Profile / Main Level"},
      {"1.2.840.10008.1.2.4.101", "MPEG2 Main Profile / High Level"},
      {"1.2.840.10008.1.2.4.102", "MPEG-4 AVC/H.264 High Profile / Level 4.1"},
      {"1.2.840.10008.1.2.4.103", "MPEG-4 AVC/H.264 BD-compatible High Profile / Level 4.1"},
      {"1.2.840.10008.1.2.4.104", "MPEG-4 AVC/H.264 High Profile / Level 4.2 For 2D Video"},
      {"1.2.840.10008.1.2.4.105", "MPEG-4 AVC/H.264 High Profile / Level 4.2 For 3D Video"},
      {"1.2.840.10008.1.2.4.106", "MPEG-4 AVC/H.264 Stereo High Profile / Level 4.2"},
      {"1.2.840.10008.1.2.4.107", "HEVC/H.265 Main Profile / Level 5.1"},
      {"1.2.840.10008.1.2.4.108", "HEVC/H.265 Main 10 Profile / Level 5.1"},
      {"1.2.840.10008.1.2.4.201", "High-Throughput JPEG 2000 Image Compression (Lossless Only)"},
      {"1.2.840.10008.1.2.4.202", "High-Throughput JPEG 2000 with RPCL Options Image Compression (Lossless Only)"},
      {"1.2.840.10008.1.2.4.203", "High-Throughput JPEG 2000 Image Compression"},
      {"1.2.840.10008.1.2.5", "RLE Lossless"},
  };
  for (const Entry& e : table)
    if (uid == e.uid) return e.name;
  return "unknown";
}

bool looks_like_dicom(const std::uint8_t* d, std::size_t n) {
  if (n >= 132 && std::memcmp(d + 128, "DICM", 4) == 0) return true;
  if (n < 8) return false;
  std::uint16_t group = std::uint16_t(d[0] | (d[1] << 8));
  std::uint16_t elem = std::uint16_t(d[2] | (d[3] << 8));
  if (group == 0x0002) return is_vr_char(d[4]) && is_vr_char(d[5]);  // meta group, explicit VR
  if (group != 0x0008) return false;
  // A bare data set: explicit VR letters, or an implicit length that fits the file.
  if (is_vr_char(d[4]) && is_vr_char(d[5])) return true;
  std::uint32_t len = std::uint32_t(d[4]) | (std::uint32_t(d[5]) << 8) | (std::uint32_t(d[6]) << 16) |
                      (std::uint32_t(d[7]) << 24);
  return elem <= 0x0100 && len != kUndefined && len <= n - 8 && len < 1024;
}

bool parse_dicom_image(const std::uint8_t* d, std::size_t n, const std::string& path, DicomImageHeader& h) {
  h = DicomImageHeader{};
  h.path = path;
  h.file_size = n;
  Parser p(d, n, path);

  std::size_t pos = 0;
  if (n >= 132 && std::memcmp(d + 128, "DICM", 4) == 0) {
    pos = 132;
  } else if (!looks_like_dicom(d, n)) {
    fail(path, "not a DICOM file (no DICM magic and no DICOM element at byte 0)");
  }

  // File Meta group: always explicit VR little endian (PS3.10 §7.1).
  std::string media_sop;
  while (n - pos >= 8 && p.u16(pos) == 0x0002) {
    // Some old writers encode the meta group with implicit VR; the VR bytes tell.
    bool ex = is_vr_char(d[pos + 4]) && is_vr_char(d[pos + 5]);
    Element e = p.read_header(pos, ex);
    std::size_t next = p.skip_value(e, ex, 0);
    if (e.tag == tag_of(0x0002, 0x0010)) h.transfer_syntax = std::string(p.text(e));
    if (e.tag == tag_of(0x0002, 0x0002)) media_sop = std::string(p.text(e));
    pos = next;
  }
  if (h.transfer_syntax.empty()) {
    // No meta group (or no syntax in it): the default is implicit VR LE, but some writers
    // emit explicit VR without saying so; the first element's VR bytes tell.
    bool explicit_guess = n - pos >= 8 && is_vr_char(d[pos + 4]) && is_vr_char(d[pos + 5]);
    h.transfer_syntax = explicit_guess ? dicom_uid::explicit_le : dicom_uid::implicit_le;
  }
  const std::string& ts = h.transfer_syntax;
  const bool native = native_syntax(ts);
  if (!native && !encapsulated_syntax(ts))
    fail(path, "unsupported transfer syntax " + ts + " (" + transfer_syntax_name(ts) + ")");
  const bool explicit_vr = ts != dicom_uid::implicit_le;

  bool has_rows = false, has_cols = false;
  while (pos < n) {
    if (n - pos < 8) {
      bool zeros = true;
      for (std::size_t q = pos; q < n; ++q) zeros = zeros && d[q] == 0;
      if (zeros) break;  // trailing padding
      p.truncated(pos, "element header");
    }
    Element e = p.read_header(pos, explicit_vr);
    if (e.tag == kSeqDelim || e.tag == kItemDelim) {  // stray delimiter at top level
      pos = e.value;
      continue;
    }
    if (e.tag == kPixelData) {
      h.has_pixel_data = true;
      if (e.undefined()) {
        if (native) fail(path, "encapsulated PixelData in native transfer syntax " + ts);
        break;  // compressed fragments: refused below
      }
      h.pixel_offset = e.value;
      h.pixel_length = e.length;
      if (e.value > n || n - e.value < e.length)
        fail(path, "truncated file (PixelData declares " + std::to_string(e.length) + " bytes at byte " +
                       std::to_string(e.value) + ", only " + std::to_string(e.value > n ? 0 : n - e.value) +
                       " present)");
      break;  // anything after the pixels (padding, signatures) is not needed
    }
    std::size_t next = p.skip_value(e, explicit_vr, 0);
    if (!e.undefined()) {
      switch (e.tag) {
        case tag_of(0x0008, 0x0016): h.sop_class_uid = std::string(p.text(e)); break;
        case tag_of(0x0008, 0x0060): h.modality = std::string(p.text(e)); break;
        case tag_of(0x0018, 0x0050): if (!p.text(e).empty()) h.slice_thickness = p.number(e, "SliceThickness"); break;
        case tag_of(0x0018, 0x0088):
          if (!p.text(e).empty()) h.spacing_between_slices = p.number(e, "SpacingBetweenSlices");
          break;
        case tag_of(0x0020, 0x000E): h.series_uid = std::string(p.text(e)); break;
        case tag_of(0x0020, 0x0013):
          if (!p.text(e).empty()) h.instance_number = p.integer(e, "InstanceNumber");
          break;
        case tag_of(0x0020, 0x0032):
          if (!p.text(e).empty()) { p.numbers(e, "ImagePositionPatient", h.position); h.has_position = true; }
          break;
        case tag_of(0x0020, 0x0037):
          if (!p.text(e).empty()) { p.numbers(e, "ImageOrientationPatient", h.orientation); h.has_orientation = true; }
          break;
        case tag_of(0x0028, 0x0002): h.samples_per_pixel = p.us(e, "SamplesPerPixel"); break;
        case tag_of(0x0028, 0x0008):
          if (!p.text(e).empty()) h.number_of_frames = p.integer(e, "NumberOfFrames");
          break;
        case tag_of(0x0028, 0x0010): h.rows = p.us(e, "Rows"); has_rows = true; break;
        case tag_of(0x0028, 0x0011): h.columns = p.us(e, "Columns"); has_cols = true; break;
        case tag_of(0x0028, 0x0030):
          if (!p.text(e).empty()) { p.numbers(e, "PixelSpacing", h.pixel_spacing); h.has_pixel_spacing = true; }
          break;
        case tag_of(0x0028, 0x0100): h.bits_allocated = p.us(e, "BitsAllocated"); break;
        case tag_of(0x0028, 0x0101): h.bits_stored = p.us(e, "BitsStored"); break;
        case tag_of(0x0028, 0x0103): h.pixel_representation = p.us(e, "PixelRepresentation"); break;
        case tag_of(0x0028, 0x1052): if (!p.text(e).empty()) h.rescale_intercept = p.number(e, "RescaleIntercept"); break;
        case tag_of(0x0028, 0x1053): if (!p.text(e).empty()) h.rescale_slope = p.number(e, "RescaleSlope"); break;
        default: break;
      }
    }
    pos = next;
  }
  if (h.sop_class_uid.empty()) h.sop_class_uid = media_sop;

  if (!has_rows && !has_cols && !h.has_pixel_data) return false;  // not an image object
  if (!native) fail(path, "unsupported transfer syntax " + ts + " (" + transfer_syntax_name(ts) + ")");
  if (!has_rows || !has_cols || h.rows <= 0 || h.columns <= 0)
    fail(path, "missing or zero Rows/Columns (Rows = " + std::to_string(h.rows) + ", Columns = " +
                   std::to_string(h.columns) + ")");
  if (!h.has_pixel_data) fail(path, "no PixelData element (7FE0,0010)");
  if (h.samples_per_pixel != 1)
    fail(path, "SamplesPerPixel = " + std::to_string(h.samples_per_pixel) +
                   " (colour images are not supported; only one sample per pixel)");
  if (h.number_of_frames > 1)
    fail(path, "multi-frame images are not supported (NumberOfFrames = " + std::to_string(h.number_of_frames) + ")");
  if (h.bits_allocated != 8 && h.bits_allocated != 16 && h.bits_allocated != 32)
    fail(path, "unsupported BitsAllocated = " + std::to_string(h.bits_allocated) + " (expected 8, 16 or 32)");
  if (h.bits_stored == 0) h.bits_stored = h.bits_allocated;
  if (h.bits_stored < 1 || h.bits_stored > h.bits_allocated)
    fail(path, "BitsStored = " + std::to_string(h.bits_stored) + " is not in 1.." + std::to_string(h.bits_allocated));
  if (h.pixel_representation != 0 && h.pixel_representation != 1)
    fail(path, "invalid PixelRepresentation = " + std::to_string(h.pixel_representation));
  if (h.rescale_slope == 0) fail(path, "RescaleSlope is 0");
  std::size_t need = std::size_t(h.rows) * std::size_t(h.columns) * std::size_t(h.bits_allocated / 8);
  if (h.pixel_length < need)
    fail(path, "PixelData holds " + std::to_string(h.pixel_length) + " bytes, Rows*Columns*BitsAllocated/8 needs " +
                   std::to_string(need));
  if (h.has_pixel_spacing && !(h.pixel_spacing[0] > 0 && h.pixel_spacing[1] > 0))
    fail(path, "PixelSpacing must be positive");

  // Stored-value range, used to choose the output voxel type.
  std::vector<std::int64_t> tmp(std::size_t(h.rows) * std::size_t(h.columns));
  decode_dicom_frame(h, d, tmp.data());
  h.raw_min = tmp[0];
  h.raw_max = tmp[0];
  for (std::int64_t v : tmp) {
    h.raw_min = std::min(h.raw_min, v);
    h.raw_max = std::max(h.raw_max, v);
  }
  return true;
}

void decode_dicom_frame(const DicomImageHeader& h, const std::uint8_t* d, std::int64_t* out) {
  const std::size_t count = std::size_t(h.rows) * std::size_t(h.columns);
  const std::uint8_t* src = d + h.pixel_offset;
  const int bytes = h.bits_allocated / 8;
  const int bs = h.bits_stored;
  const std::uint64_t mask = bs >= 64 ? ~std::uint64_t(0) : ((std::uint64_t(1) << bs) - 1);
  const std::uint64_t sign = std::uint64_t(1) << (bs - 1);
  const bool is_signed = h.pixel_representation == 1;
  for (std::size_t p = 0; p < count; ++p) {
    std::uint64_t raw;
    if (bytes == 1) {
      raw = src[p];
    } else if (bytes == 2) {
      raw = std::uint64_t(src[2 * p]) | (std::uint64_t(src[2 * p + 1]) << 8);
    } else {
      const std::uint8_t* q = src + 4 * p;
      raw = std::uint64_t(q[0]) | (std::uint64_t(q[1]) << 8) | (std::uint64_t(q[2]) << 16) | (std::uint64_t(q[3]) << 24);
    }
    raw &= mask;  // bits above BitsStored may hold overlays or garbage
    std::int64_t v = std::int64_t(raw);
    if (is_signed && (raw & sign)) v -= std::int64_t(mask) + 1;  // two's complement in bs bits
    out[p] = v;
  }
}

}  // namespace vseg
