#include "io/metaimage.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "core/error.hpp"
#include "core/file_util.hpp"
#include "io/gzip.hpp"
#include "io/json.hpp"
#include "io/raw_json.hpp"
#include "io/text_header.hpp"

namespace vseg {

namespace {


std::vector<double> parse_doubles(const std::string& s, const std::string& path, const std::string& key) {
  std::vector<double> out;
  const char* p = s.c_str();
  for (;;) {
    while (*p == ' ' || *p == '\t') ++p;
    if (!*p) break;
    char* end = nullptr;
    double d = std::strtod(p, &end);
    if (end == p) fail(path, key + ": expected numbers, found '" + s + "'");
    out.push_back(d);
    p = end;
  }
  return out;
}

bool parse_bool(const std::string& s, const std::string& path, const std::string& key) {
  std::string l = lower(s);
  if (l == "true" || l == "1") return true;
  if (l == "false" || l == "0") return false;
  fail(path, key + ": expected True or False, found '" + s + "'");
}

struct MetType {
  const char* name;
  RawType type;
};
const MetType kMetTypes[] = {{"MET_UCHAR", RawType::u8},       {"MET_CHAR", RawType::i8},
                             {"MET_USHORT", RawType::u16},     {"MET_SHORT", RawType::i16},
                             {"MET_UINT", RawType::u32},       {"MET_INT", RawType::i32},
                             {"MET_ULONG", RawType::u32},      {"MET_LONG", RawType::i32},
                             {"MET_ULONG_LONG", RawType::u64}, {"MET_LONG_LONG", RawType::i64},
                             {"MET_FLOAT", RawType::f32},      {"MET_DOUBLE", RawType::f64}};

const char* met_name(RawType t) {
  for (const auto& m : kMetTypes)
    if (m.type == t) return m.name;
  return "MET_NONE";
}

const char* const kKnownKeys[] = {"objecttype", "objectsubtype", "ndims", "dimsize", "comment", "transformtype",
                                  "name", "id", "parentid", "binarydata", "binarydatabyteordermsb",
                                  "elementbyteordermsb", "compresseddata", "compresseddatasize", "offset",
                                  "origin", "position", "transformmatrix", "orientation", "rotation",
                                  "centerofrotation", "anatomicalorientation", "elementspacing", "elementsize",
                                  "elementtype", "elementnumberofchannels", "headersize", "elementdatafile",
                                  "modality", "elementmin", "elementmax", "color", "acquisitiondate"};

}  // namespace

AnyVolume read_metaimage(const std::string& path) {
  std::vector<std::uint8_t> bytes = read_file_bytes(path);
  // ---- header: lines up to and including ElementDataFile ----
  std::size_t pos = 0, data_start = 0;
  bool have_data_file = false, first = true;
  int ndims = 0;
  std::vector<double> dimsize, spacing, element_size, origin, matrix;
  RawType type = RawType::u8;
  bool have_type = false, msb = false, compressed = false;
  long long compressed_size = -1, header_size = 0;
  std::string data_file;
  while (pos < bytes.size()) {
    std::size_t eol = pos;
    while (eol < bytes.size() && bytes[eol] != '\n') ++eol;
    std::string line(reinterpret_cast<const char*>(bytes.data() + pos), eol - pos);
    std::size_t next = eol < bytes.size() ? eol + 1 : eol;
    std::string t = trim(line);
    pos = next;
    if (t.empty()) continue;
    std::size_t eq = t.find('=');
    std::string key = eq == std::string::npos ? "" : lower(trim(t.substr(0, eq)));
    std::string val = eq == std::string::npos ? "" : trim(t.substr(eq + 1));
    if (first) {
      bool known = false;
      for (const char* k : kKnownKeys) known = known || key == k;
      if (!known) fail(path, "not a MetaImage file (wrong magic: the first line is not a MetaImage \"Key = Value\")");
      first = false;
    }
    if (eq == std::string::npos) fail(path, "malformed MetaImage header line '" + t.substr(0, 60) + "'");
    if (key == "objecttype") {
      if (lower(val) != "image") fail(path, "ObjectType '" + val + "' is not Image");
    } else if (key == "ndims") {
      auto v = parse_doubles(val, path, "NDims");
      if (v.size() != 1 || v[0] < 1 || v[0] > 3 || std::floor(v[0]) != v[0])
        fail(path, "unsupported NDims '" + val + "' (1, 2 or 3 expected)");
      ndims = int(v[0]);
    } else if (key == "dimsize") {
      dimsize = parse_doubles(val, path, "DimSize");
    } else if (key == "elementspacing") {
      spacing = parse_doubles(val, path, "ElementSpacing");
    } else if (key == "elementsize") {
      element_size = parse_doubles(val, path, "ElementSize");
    } else if (key == "offset" || key == "origin" || key == "position") {
      origin = parse_doubles(val, path, "Offset");
    } else if (key == "transformmatrix" || key == "orientation" || key == "rotation") {
      matrix = parse_doubles(val, path, "TransformMatrix");
    } else if (key == "elementtype") {
      have_type = false;
      for (const auto& m : kMetTypes)
        if (val == m.name) { type = m.type; have_type = true; }
      if (!have_type) fail(path, "unsupported ElementType '" + val + "'");
    } else if (key == "elementnumberofchannels") {
      auto v = parse_doubles(val, path, "ElementNumberOfChannels");
      if (v.size() != 1 || v[0] != 1) fail(path, "unsupported ElementNumberOfChannels " + val + " (only scalar images)");
    } else if (key == "binarydata") {
      if (!parse_bool(val, path, "BinaryData")) fail(path, "ASCII MetaImage data (BinaryData = False) is not supported");
    } else if (key == "binarydatabyteordermsb" || key == "elementbyteordermsb") {
      msb = parse_bool(val, path, "BinaryDataByteOrderMSB");
    } else if (key == "compresseddata") {
      compressed = parse_bool(val, path, "CompressedData");
    } else if (key == "compresseddatasize") {
      auto v = parse_doubles(val, path, "CompressedDataSize");
      // NaN, infinities and values beyond int64 too: the conversion below must be defined.
      if (v.size() != 1 || !(v[0] >= 0 && v[0] < 9.2e18)) fail(path, "invalid CompressedDataSize '" + val + "'");
      compressed_size = (long long)v[0];
    } else if (key == "headersize") {
      auto v = parse_doubles(val, path, "HeaderSize");
      if (v.size() != 1 || !(v[0] >= -1 && v[0] < 9.2e18)) fail(path, "invalid HeaderSize '" + val + "'");
      header_size = (long long)v[0];
    } else if (key == "elementdatafile") {
      data_file = val;
      have_data_file = true;
      data_start = pos;
      break;
    }
  }
  if (first) fail(path, "not a MetaImage file (empty header)");
  if (!have_data_file) fail(path, "truncated MetaImage header (no ElementDataFile line)");
  if (ndims == 0) fail(path, "missing NDims");
  if (!have_type) fail(path, "missing ElementType");
  if (dimsize.size() != std::size_t(ndims))
    fail(path, "DimSize must have " + std::to_string(ndims) + " values");

  Grid g;
  for (int a = 0; a < 3; ++a) {
    double d = a < ndims ? dimsize[std::size_t(a)] : 1;
    if (std::floor(d) != d || !(std::abs(d) < 9.2e18)) fail(path, "DimSize values must be integers");
    g.dims[std::size_t(a)] = std::int64_t(d);
  }
  const std::vector<double>& sp = !spacing.empty() ? spacing : element_size;
  if (!sp.empty()) {
    if (sp.size() != std::size_t(ndims)) fail(path, "ElementSpacing must have " + std::to_string(ndims) + " values");
    for (int a = 0; a < ndims; ++a) g.spacing[a] = sp[std::size_t(a)];
  }
  if (!origin.empty()) {
    if (origin.size() != std::size_t(ndims)) fail(path, "Offset must have " + std::to_string(ndims) + " values");
    for (int a = 0; a < ndims; ++a) g.origin[a] = origin[std::size_t(a)];
  }
  if (!matrix.empty()) {
    if (matrix.size() != std::size_t(ndims * ndims))
      fail(path, "TransformMatrix must have " + std::to_string(ndims * ndims) + " values");
    for (int c = 0; c < ndims; ++c)
      for (int r = 0; r < ndims; ++r) g.direction(r, c) = matrix[std::size_t(c * ndims + r)];
  }
  validate_grid(g, path);

  // ---- voxel bytes ----
  std::size_t need = g.num_voxels() * raw_type_size(type);
  std::vector<std::uint8_t> payload;
  std::string data_what = path;
  if (lower(data_file) == "local") {
    payload.assign(bytes.begin() + std::ptrdiff_t(data_start), bytes.end());
  } else {
    if (data_file == "LIST" || lower(data_file).rfind("list", 0) == 0 || data_file.find('%') != std::string::npos)
      fail(path, "ElementDataFile '" + data_file + "' (file lists and patterns) is not supported");
    bytes.clear();
    data_what = sibling_path(path, data_file);
    try {
      // Uncompressed after a known header: only the declared bytes are read.
      if (!compressed && header_size >= 0) payload = read_file_range(data_what, std::size_t(header_size), need), header_size = 0;
      else payload = read_file_bytes(data_what);
    } catch (const Error& e) {
      fail(path, std::string("ElementDataFile: ") + e.what());
    }
    if (header_size > 0) {
      if (std::size_t(header_size) > payload.size())
        fail(data_what, "truncated file (shorter than HeaderSize " + std::to_string(header_size) + ")");
      payload.erase(payload.begin(), payload.begin() + std::ptrdiff_t(header_size));
    }
  }
  bytes.clear();
  bytes.shrink_to_fit();
  if (compressed) {
    std::size_t n = payload.size();
    if (compressed_size >= 0) {
      if (std::size_t(compressed_size) > n)
        fail(data_what, "truncated file (CompressedDataSize " + std::to_string(compressed_size) + ", found " +
                            std::to_string(n) + " bytes)");
      n = std::size_t(compressed_size);
    }
    // deflate expands at most ~1032:1; a larger claim is a truncated or lying header, and
    // must not make zlib_decompress pre-allocate the claimed size.
    if (need / 1032 > n + 64)
      fail(data_what, "truncated file (" + std::to_string(n) + " compressed bytes cannot hold " +
                          std::to_string(need) + " bytes of voxel data)");
    payload = zlib_decompress(payload.data(), n, data_what, need);
  } else if (header_size == -1 && payload.size() > need) {
    payload.erase(payload.begin(), payload.end() - std::ptrdiff_t(need));
  }
  return decode_voxels(g, type, msb, payload.data(), payload.size(), data_what);
}

void write_metaimage(const std::string& path, const AnyVolume& v, const MetaImageWriteOptions& opt) {
  const Grid& g = grid_of(v);
  validate_grid(g, path);
  const bool detached = ends_with_nocase(path, ".mhd");
  auto num3 = [](Vec3 a) {
    return format_double_exact(a.x) + " " + format_double_exact(a.y) + " " + format_double_exact(a.z);
  };
  std::vector<std::uint8_t> data = encode_voxels(v, false);
  if (opt.compress) data = zlib_compress(data.data(), data.size());

  std::string h;
  h += "ObjectType = Image\nNDims = 3\nBinaryData = True\nBinaryDataByteOrderMSB = False\n";
  h += std::string("CompressedData = ") + (opt.compress ? "True" : "False") + "\n";
  if (opt.compress) h += "CompressedDataSize = " + std::to_string(data.size()) + "\n";
  h += "TransformMatrix =";
  for (int c = 0; c < 3; ++c)
    for (int r = 0; r < 3; ++r) {
      h += ' ';
      h += format_double_exact(g.direction(r, c));
    }
  h += "\nOffset = " + num3(g.origin) + "\n";
  h += "CenterOfRotation = 0 0 0\n";
  h += "ElementSpacing = " + num3(g.spacing) + "\n";
  h += "DimSize = " + std::to_string(g.dims[0]) + " " + std::to_string(g.dims[1]) + " " + std::to_string(g.dims[2]) + "\n";
  h += std::string("ElementType = ") + met_name(raw_type_of(dtype_of(v))) + "\n";

  if (!detached) {
    h += "ElementDataFile = LOCAL\n";
    AtomicFile f(path);
    f.write(h);
    f.write(data.data(), data.size());
    f.commit();
    return;
  }
  std::string data_path = replace_extension(path, opt.compress ? ".zraw" : ".raw");
  std::size_t slash = data_path.find_last_of('/');
  h += "ElementDataFile = " + (slash == std::string::npos ? data_path : data_path.substr(slash + 1)) + "\n";
  {
    AtomicFile f(data_path);
    f.write(data.data(), data.size());
    f.commit();
  }
  try {
    write_file_atomic(path, h);
  } catch (...) {
    std::remove(data_path.c_str());
    throw;
  }
}

}  // namespace vseg
