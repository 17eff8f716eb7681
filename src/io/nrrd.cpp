#include "io/nrrd.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <type_traits>

#include "core/error.hpp"
#include "core/file_util.hpp"
#include "io/gzip.hpp"
#include "io/raw_json.hpp"
#include "io/text_header.hpp"

namespace vseg {

namespace {


// NRRD type spellings (teem's nrrdTypeName list and its aliases).
bool nrrd_type(const std::string& name, RawType* t) {
  struct Alias {
    const char* name;
    RawType type;
  };
  static const Alias aliases[] = {
      {"signed char", RawType::i8}, {"int8", RawType::i8}, {"int8_t", RawType::i8},
      {"uchar", RawType::u8}, {"unsigned char", RawType::u8}, {"uint8", RawType::u8}, {"uint8_t", RawType::u8},
      {"short", RawType::i16}, {"short int", RawType::i16}, {"signed short", RawType::i16},
      {"signed short int", RawType::i16}, {"int16", RawType::i16}, {"int16_t", RawType::i16},
      {"ushort", RawType::u16}, {"unsigned short", RawType::u16}, {"unsigned short int", RawType::u16},
      {"uint16", RawType::u16}, {"uint16_t", RawType::u16},
      {"int", RawType::i32}, {"signed int", RawType::i32}, {"int32", RawType::i32}, {"int32_t", RawType::i32},
      {"uint", RawType::u32}, {"unsigned int", RawType::u32}, {"uint32", RawType::u32}, {"uint32_t", RawType::u32},
      {"longlong", RawType::i64}, {"long long", RawType::i64}, {"long long int", RawType::i64},
      {"signed long long", RawType::i64}, {"signed long long int", RawType::i64}, {"int64", RawType::i64},
      {"int64_t", RawType::i64},
      {"ulonglong", RawType::u64}, {"unsigned long long", RawType::u64}, {"unsigned long long int", RawType::u64},
      {"uint64", RawType::u64}, {"uint64_t", RawType::u64},
      {"float", RawType::f32}, {"double", RawType::f64}};
  for (const auto& a : aliases)
    if (name == a.name) { *t = a.type; return true; }
  return false;
}

// "(x,y,z)" vectors, or "none"; returns false for "none".
bool parse_vector(const std::string& s, std::size_t& p, Vec3& out, const std::string& path, const std::string& field) {
  while (p < s.size() && (s[p] == ' ' || s[p] == '\t')) ++p;
  if (s.compare(p, 4, "none") == 0) {
    p += 4;
    return false;
  }
  if (p >= s.size() || s[p] != '(') fail(path, field + ": expected '(x,y,z)', found '" + s + "'");
  ++p;
  for (int a = 0; a < 3; ++a) {
    char* end = nullptr;
    double d = std::strtod(s.c_str() + p, &end);
    if (end == s.c_str() + p) fail(path, field + ": expected a number in '" + s + "'");
    out[a] = d;
    p = std::size_t(end - s.c_str());
    while (p < s.size() && (s[p] == ' ' || s[p] == '\t')) ++p;
    char want = a < 2 ? ',' : ')';
    if (p >= s.size() || s[p] != want) fail(path, field + ": expected '(x,y,z)' with 3 components, found '" + s + "'");
    ++p;
  }
  return true;
}

std::vector<double> parse_numbers(const std::string& s, const std::string& path, const std::string& field) {
  std::vector<double> out;
  const char* p = s.c_str();
  for (;;) {
    while (*p == ' ' || *p == '\t') ++p;
    if (!*p) break;
    if (!std::strncmp(p, "nan", 3) || !std::strncmp(p, "NaN", 3)) {  // spacings may be "nan" on non-spatial axes
      out.push_back(std::nan(""));
      p += 3;
      continue;
    }
    char* end = nullptr;
    double d = std::strtod(p, &end);
    if (end == p) fail(path, field + ": expected numbers, found '" + s + "'");
    out.push_back(d);
    p = end;
  }
  return out;
}

// Stores d as an S; false when S cannot hold it (the conversion would be undefined
// behaviour): an integer type takes the integral part when it lies within the type's range,
// a float the finite values up to its largest, infinities and NaN.
template <class S>
bool store_as(double d, std::uint8_t* dst) {
  if constexpr (std::is_integral_v<S>) {
    const double t = std::trunc(d);
    if (!(t >= double(std::numeric_limits<S>::min()) && t < std::ldexp(1.0, std::numeric_limits<S>::digits)))
      return false;
  } else if (std::isfinite(d) && std::abs(d) > double(std::numeric_limits<S>::max())) {
    return false;
  }
  S v = S(d);
  std::memcpy(dst, &v, sizeof(S));
  return true;
}

// Parses whitespace-separated ASCII samples into native-order bytes of type t.
std::vector<std::uint8_t> ascii_to_bytes(const std::uint8_t* data, std::size_t n, std::size_t count, RawType t,
                                         const std::string& what) {
  // count values take at least 2 * count - 1 bytes (a digit each, a separator between):
  // a header claiming more than the text can hold is refused before the output is allocated.
  if (count > (n + 1) / 2)
    fail(what, "truncated file (" + std::to_string(n) + " bytes of ASCII data cannot hold " + std::to_string(count) +
                   " values)");
  std::vector<std::uint8_t> out(count * raw_type_size(t));
  std::string text(reinterpret_cast<const char*>(data), n);
  const char* p = text.c_str();
  for (std::size_t i = 0; i < count; ++i) {
    while (*p && (std::isspace((unsigned char)*p) || *p == ',')) ++p;
    char* end = nullptr;
    double d = std::strtod(p, &end);
    if (end == p)
      fail(what, "truncated file (ASCII data has " + std::to_string(i) + " of " + std::to_string(count) + " values)");
    const std::string value(p, std::min<std::size_t>(std::size_t(end - p), 40));
    p = end;
    std::uint8_t* dst = out.data() + i * raw_type_size(t);
    bool ok = false;
    switch (t) {
      case RawType::u8: ok = store_as<std::uint8_t>(d, dst); break;
      case RawType::i8: ok = store_as<std::int8_t>(d, dst); break;
      case RawType::u16: ok = store_as<std::uint16_t>(d, dst); break;
      case RawType::i16: ok = store_as<std::int16_t>(d, dst); break;
      case RawType::u32: ok = store_as<std::uint32_t>(d, dst); break;
      case RawType::i32: ok = store_as<std::int32_t>(d, dst); break;
      case RawType::u64: ok = store_as<std::uint64_t>(d, dst); break;
      case RawType::i64: ok = store_as<std::int64_t>(d, dst); break;
      case RawType::f32: ok = store_as<float>(d, dst); break;
      case RawType::f64: ok = store_as<double>(d, dst); break;
    }
    if (!ok)
      fail(what, "ASCII value " + std::to_string(i + 1) + " ('" + value + "') does not fit type " + raw_type_name(t));
  }
  return out;
}

}  // namespace

AnyVolume read_nrrd(const std::string& path) {
  std::vector<std::uint8_t> bytes = read_file_bytes(path);
  if (bytes.size() < 8 || std::memcmp(bytes.data(), "NRRD000", 7) != 0 || bytes[7] < '1' || bytes[7] > '5')
    fail(path, "not a NRRD file (wrong magic, expected \"NRRD0001\"..\"NRRD0005\")");

  // ---- header ----
  std::size_t pos = 0, data_start = std::string::npos;
  bool first = true;
  int dimension = 0;
  std::string type_name, encoding = "raw", endian, space, data_file;
  std::vector<double> sizes, spacings;
  std::vector<Vec3> directions;
  bool have_directions = false, have_origin = false, none_direction = false;
  Vec3 origin{0, 0, 0};
  long long byte_skip = 0, line_skip = 0;
  while (pos < bytes.size()) {
    std::size_t eol = pos;
    while (eol < bytes.size() && bytes[eol] != '\n') ++eol;
    std::string line(reinterpret_cast<const char*>(bytes.data() + pos), eol - pos);
    pos = eol < bytes.size() ? eol + 1 : eol;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (first) { first = false; continue; }  // the magic line
    if (line.empty()) { data_start = pos; break; }
    if (line[0] == '#') continue;
    std::size_t colon = line.find(':');
    if (colon == std::string::npos) fail(path, "malformed NRRD header line '" + line.substr(0, 60) + "'");
    if (colon + 1 < line.size() && line[colon + 1] == '=') continue;  // key:=value pair
    std::string field = lower(trim(line.substr(0, colon)));
    std::string val = trim(line.substr(colon + 1));
    if (field == "dimension") {
      auto v = parse_numbers(val, path, "dimension");
      if (v.size() != 1 || (v[0] != 2 && v[0] != 3))
        fail(path, "unsupported dimension '" + val + "' (only 2-D and 3-D scalar volumes)");
      dimension = int(v[0]);
    } else if (field == "type") {
      type_name = lower(val);
    } else if (field == "sizes") {
      sizes = parse_numbers(val, path, "sizes");
    } else if (field == "endian") {
      endian = lower(val);
      if (endian != "little" && endian != "big") fail(path, "invalid endian '" + val + "'");
    } else if (field == "encoding") {
      encoding = lower(val);
    } else if (field == "space") {
      space = lower(val);
    } else if (field == "space dimension") {
      auto v = parse_numbers(val, path, "space dimension");
      if (v.size() != 1 || v[0] != 3) fail(path, "unsupported space dimension '" + val + "' (3 expected)");
      if (space.empty()) space = "3d-right-handed";
    } else if (field == "space directions") {
      have_directions = true;
      std::size_t p = 0;
      while (true) {
        while (p < val.size() && (val[p] == ' ' || val[p] == '\t')) ++p;
        if (p >= val.size()) break;
        Vec3 d;
        if (parse_vector(val, p, d, path, "space directions")) directions.push_back(d);
        else none_direction = true;
      }
    } else if (field == "space origin") {
      std::size_t p = 0;
      if (!parse_vector(val, p, origin, path, "space origin")) fail(path, "space origin must be a vector");
      have_origin = true;
    } else if (field == "spacings") {
      spacings = parse_numbers(val, path, "spacings");
    } else if (field == "byte skip") {
      auto v = parse_numbers(val, path, "byte skip");
      // NaN, infinities and values beyond int64 too: the conversion below must be defined.
      if (v.size() != 1 || !(v[0] >= -1 && v[0] < 9.2e18)) fail(path, "invalid byte skip '" + val + "'");
      byte_skip = (long long)v[0];
    } else if (field == "line skip") {
      auto v = parse_numbers(val, path, "line skip");
      if (v.size() != 1 || !(v[0] >= 0 && v[0] < 9.2e18)) fail(path, "invalid line skip '" + val + "'");
      line_skip = (long long)v[0];
    } else if (field == "data file" || field == "datafile") {
      data_file = val;
    }
    // content, kinds, centers, units, thicknesses, axis mins/maxs, measurement frame...: ignored
  }
  if (dimension == 0) fail(path, "missing NRRD field 'dimension'");
  if (type_name.empty()) fail(path, "missing NRRD field 'type'");
  RawType type;
  if (!nrrd_type(type_name, &type)) fail(path, "unsupported NRRD type '" + type_name + "'");
  if (sizes.size() != std::size_t(dimension)) fail(path, "'sizes' must have " + std::to_string(dimension) + " values");
  if (none_direction) fail(path, "non-spatial axes (space direction 'none') are not supported; only scalar volumes");
  if (raw_type_size(type) > 1 && endian.empty() && encoding != "ascii" && encoding != "text" && encoding != "txt")
    fail(path, "missing NRRD field 'endian'");

  Grid g;
  for (int a = 0; a < 3; ++a) {
    double d = a < dimension ? sizes[std::size_t(a)] : 1;
    if (std::floor(d) != d || !(std::abs(d) < 9.2e18)) fail(path, "'sizes' must be integers");
    g.dims[std::size_t(a)] = std::int64_t(d);
  }
  // Axis signs that take this space's coordinates to LPS.
  Vec3 flip{1, 1, 1};
  if (space == "right-anterior-superior" || space == "ras") flip = {-1, -1, 1};
  else if (space == "left-anterior-superior" || space == "las") flip = {1, -1, 1};
  else if (!(space.empty() || space == "left-posterior-superior" || space == "lps" || space == "scanner-xyz" ||
             space == "3d-right-handed"))
    fail(path, "unsupported NRRD space '" + space + "'");
  if (have_directions) {
    if (directions.size() != std::size_t(dimension))
      fail(path, "'space directions' must have " + std::to_string(dimension) + " vectors");
    for (int c = 0; c < 3; ++c) {
      Vec3 d = c < dimension ? directions[std::size_t(c)] : Vec3{0, 0, 0};
      if (c == 2 && dimension == 2) d = normalized(cross(directions[0], directions[1]));
      d = {flip.x * d.x, flip.y * d.y, flip.z * d.z};
      double len = norm(d);
      g.spacing[c] = len;
      if (len > 0 && std::isfinite(len)) g.direction.set_col(c, d / len);
    }
  } else if (!spacings.empty()) {
    // No space directions: per-axis spacings along the (LPS) coordinate axes.
    if (spacings.size() != std::size_t(dimension)) fail(path, "'spacings' must have " + std::to_string(dimension) + " values");
    for (int a = 0; a < dimension; ++a) g.spacing[a] = spacings[std::size_t(a)];
  }
  if (have_origin) g.origin = {flip.x * origin.x, flip.y * origin.y, flip.z * origin.z};
  for (double& d : g.direction.m) d += 0.0;  // no -0 from the sign flips
  for (int a = 0; a < 3; ++a) g.origin[a] += 0.0;
  validate_grid(g, path);

  // ---- data ----
  std::string data_what = path;
  std::vector<std::uint8_t> payload;
  if (!data_file.empty()) {
    if (data_file.rfind("LIST", 0) == 0 || data_file.find('%') != std::string::npos || data_file.find(' ') != std::string::npos)
      fail(path, "multi-file NRRD data ('data file: " + data_file + "') is not supported");
    bytes.clear();
    data_what = sibling_path(path, data_file);
    try {
      // Raw data after a known byte skip: only the declared bytes are read.
      if (encoding == "raw" && line_skip == 0 && byte_skip >= 0) {
        payload = read_file_range(data_what, std::size_t(byte_skip), g.num_voxels() * raw_type_size(type));
        byte_skip = 0;
      } else {
        payload = read_file_bytes(data_what);
      }
    } catch (const Error& e) {
      fail(path, std::string("data file: ") + e.what());
    }
  } else {
    if (data_start == std::string::npos)
      fail(path, "truncated file (no empty line ends the NRRD header, and no 'data file' is given)");
    payload.assign(bytes.begin() + std::ptrdiff_t(data_start), bytes.end());
    bytes.clear();
  }
  bytes.shrink_to_fit();
  // line skip applies to the data file before byte skip and decoding.
  std::size_t off = 0;
  for (long long l = 0; l < line_skip; ++l) {
    while (off < payload.size() && payload[off] != '\n') ++off;
    if (off >= payload.size()) fail(data_what, "truncated file (fewer lines than 'line skip')");
    ++off;
  }
  if (off) payload.erase(payload.begin(), payload.begin() + std::ptrdiff_t(off));
  const std::size_t need = g.num_voxels() * raw_type_size(type);
  if (encoding == "gzip" || encoding == "gz") {
    if (!is_gzip(payload.data(), payload.size())) fail(data_what, "gzip encoding declared but the data is not gzip");
    // Inflated only as far as the header declares (byte skip + voxels), so that a stream
    // that goes on (a gzip bomb) stops there; deflate holds at most 1032:1.
    if (double(need) > 1032.0 * double(payload.size()) + 1024)
      fail(data_what, "truncated file (" + std::to_string(payload.size()) + " gzip bytes cannot hold " +
                          std::to_string(need) + " bytes of voxel data)");
    if (byte_skip >= 0)
      payload = gunzip_prefix(payload.data(), payload.size(), data_what, need + std::size_t(byte_skip));
    else
      payload = gunzip(payload.data(), payload.size(), data_what);
  } else if (encoding == "ascii" || encoding == "text" || encoding == "txt") {
    std::size_t skip = byte_skip > 0 ? std::size_t(byte_skip) : 0;
    if (skip > payload.size()) fail(data_what, "truncated file (shorter than 'byte skip')");
    auto native = ascii_to_bytes(payload.data() + skip, payload.size() - skip, g.num_voxels(), type, data_what);
    return decode_voxels(g, type, host_is_big_endian(), native.data(), native.size(), data_what);
  } else if (encoding != "raw") {
    fail(path, "unsupported NRRD encoding '" + encoding + "' (raw, gzip and ascii are supported)");
  }
  std::size_t skip = 0;
  if (byte_skip == -1) {
    if (payload.size() < need)
      fail(data_what, "truncated file (expected " + std::to_string(need) + " bytes of voxel data, found " +
                          std::to_string(payload.size()) + ")");
    skip = payload.size() - need;
  } else {
    skip = std::size_t(byte_skip);
    if (skip > payload.size()) fail(data_what, "truncated file (shorter than 'byte skip')");
  }
  return decode_voxels(g, type, endian == "big", payload.data() + skip, payload.size() - skip, data_what);
}

}  // namespace vseg
