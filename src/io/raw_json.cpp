#include "io/raw_json.hpp"

#include <sys/stat.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <limits>

#include "core/error.hpp"
#include "core/file_util.hpp"
#include "io/json.hpp"

namespace vseg {

// ---- voxel codec ------------------------------------------------------------------------

const char* raw_type_name(RawType t) {
  switch (t) {
    case RawType::u8: return "uint8";
    case RawType::i8: return "int8";
    case RawType::u16: return "uint16";
    case RawType::i16: return "int16";
    case RawType::u32: return "uint32";
    case RawType::i32: return "int32";
    case RawType::u64: return "uint64";
    case RawType::i64: return "int64";
    case RawType::f32: return "float32";
    case RawType::f64: return "float64";
  }
  return "?";
}

std::size_t raw_type_size(RawType t) {
  switch (t) {
    case RawType::u8: case RawType::i8: return 1;
    case RawType::u16: case RawType::i16: return 2;
    case RawType::u32: case RawType::i32: case RawType::f32: return 4;
    case RawType::u64: case RawType::i64: case RawType::f64: return 8;
  }
  return 0;
}

bool parse_raw_type(const std::string& name, RawType* out) {
  static const RawType all[] = {RawType::u8, RawType::i8, RawType::u16, RawType::i16, RawType::u32,
                                RawType::i32, RawType::u64, RawType::i64, RawType::f32, RawType::f64};
  for (RawType t : all)
    if (name == raw_type_name(t)) { *out = t; return true; }
  if (name == "float") { *out = RawType::f32; return true; }
  if (name == "double") { *out = RawType::f64; return true; }
  return false;
}

RawType raw_type_of(DType t) {
  switch (t) {
    case DType::u8: return RawType::u8;
    case DType::i16: return RawType::i16;
    case DType::u16: return RawType::u16;
    case DType::i32: return RawType::i32;
    case DType::f32: return RawType::f32;
    case DType::f64: return RawType::f64;
  }
  return RawType::u8;
}

bool host_is_big_endian() {
  const std::uint16_t one = 1;
  std::uint8_t b;
  std::memcpy(&b, &one, 1);
  return b == 0;
}

namespace {

// Loads n values of type S from bytes (any alignment), swapping bytes when asked.
template <class S>
void load_values(const std::uint8_t* src, std::size_t n, bool swap, S* dst) {
  std::memcpy(dst, src, n * sizeof(S));
  if (swap && sizeof(S) > 1) {
    auto* b = reinterpret_cast<std::uint8_t*>(dst);
#pragma omp parallel for schedule(static) if (n > (1u << 20))
    for (std::int64_t v = 0; v < std::int64_t(n); ++v) {
      std::uint8_t* p = b + std::size_t(v) * sizeof(S);
      for (std::size_t a = 0; a < sizeof(S) / 2; ++a) std::swap(p[a], p[sizeof(S) - 1 - a]);
    }
  }
}

template <class T>
Volume<T> make_volume(const Grid& g) {
  Volume<T> v;
  static_cast<Grid&>(v) = g;
  v.data.resize(g.num_voxels());
  return v;
}

// Decodes into S then converts element-wise to T (exact for the widenings used).
template <class T, class S>
Volume<T> decode_as(const Grid& g, const std::uint8_t* src, bool swap) {
  Volume<T> v = make_volume<T>(g);
  std::size_t n = g.num_voxels();
  if constexpr (std::is_same_v<T, S>) {
    load_values<S>(src, n, swap, v.data.data());
  } else {
    std::vector<S> tmp(n);
    load_values<S>(src, n, swap, tmp.data());
    for (std::size_t i = 0; i < n; ++i) v.data[i] = T(tmp[i]);
  }
  return v;
}

// uint32 / int64 / uint64: int32 when every value fits, float64 otherwise.
template <class S>
AnyVolume decode_wide(const Grid& g, const std::uint8_t* src, bool swap) {
  std::size_t n = g.num_voxels();
  std::vector<S> tmp(n);
  load_values<S>(src, n, swap, tmp.data());
  bool fits = true;
  for (std::size_t i = 0; i < n && fits; ++i) {
    if constexpr (std::is_signed_v<S>)
      fits = tmp[i] >= S(std::numeric_limits<std::int32_t>::min()) && tmp[i] <= S(std::numeric_limits<std::int32_t>::max());
    else
      fits = tmp[i] <= S(std::numeric_limits<std::int32_t>::max());
  }
  if (fits) {
    Volume<std::int32_t> v = make_volume<std::int32_t>(g);
    for (std::size_t i = 0; i < n; ++i) v.data[i] = std::int32_t(tmp[i]);
    return v;
  }
  Volume<double> v = make_volume<double>(g);
  for (std::size_t i = 0; i < n; ++i) v.data[i] = double(tmp[i]);
  return v;
}

}  // namespace

AnyVolume decode_voxels(const Grid& g, RawType t, bool big_endian, const std::uint8_t* data, std::size_t n,
                        const std::string& what) {
  std::size_t need = 0;
  if (__builtin_mul_overflow(g.num_voxels(), raw_type_size(t), &need))
    fail(what, "voxel data size overflows");
  if (n < need)
    fail(what, "truncated file (expected " + std::to_string(need) + " bytes of voxel data, found " +
                   std::to_string(n) + ")");
  bool swap = big_endian != host_is_big_endian();
  switch (t) {
    case RawType::u8: return decode_as<std::uint8_t, std::uint8_t>(g, data, swap);
    case RawType::i8: return decode_as<std::int16_t, std::int8_t>(g, data, swap);
    case RawType::u16: return decode_as<std::uint16_t, std::uint16_t>(g, data, swap);
    case RawType::i16: return decode_as<std::int16_t, std::int16_t>(g, data, swap);
    case RawType::u32: return decode_wide<std::uint32_t>(g, data, swap);
    case RawType::i32: return decode_as<std::int32_t, std::int32_t>(g, data, swap);
    case RawType::u64: return decode_wide<std::uint64_t>(g, data, swap);
    case RawType::i64: return decode_wide<std::int64_t>(g, data, swap);
    case RawType::f32: return decode_as<float, float>(g, data, swap);
    case RawType::f64: return decode_as<double, double>(g, data, swap);
  }
  fail(what, "unknown voxel type");
}

std::vector<std::uint8_t> encode_voxels(const AnyVolume& v, bool big_endian) {
  return std::visit(
      [&](const auto& vol) {
        using T = typename std::decay_t<decltype(vol)>::value_type;
        std::vector<std::uint8_t> out(vol.data.size() * sizeof(T));
        if (!out.empty()) std::memcpy(out.data(), vol.data.data(), out.size());
        if (big_endian != host_is_big_endian() && sizeof(T) > 1) {
          std::int64_t n = std::int64_t(vol.data.size());
#pragma omp parallel for schedule(static) if (n > (1 << 20))
          for (std::int64_t i = 0; i < n; ++i) {
            std::uint8_t* p = out.data() + std::size_t(i) * sizeof(T);
            for (std::size_t a = 0; a < sizeof(T) / 2; ++a) std::swap(p[a], p[sizeof(T) - 1 - a]);
          }
        }
        return out;
      },
      v);
}

AnyVolume apply_intensity_scaling(AnyVolume v, double slope, double intercept) {
  if (slope == 0 || !std::isfinite(slope) || !std::isfinite(intercept) || (slope == 1 && intercept == 0)) return v;
  return std::visit(
      [&](auto& vol) -> AnyVolume {
        using T = typename std::decay_t<decltype(vol)>::value_type;
        const std::size_t n = vol.data.size();
        if constexpr (std::is_integral_v<T>) {
          if (std::floor(slope) == slope && std::floor(intercept) == intercept && !vol.data.empty()) {
            double lo = std::numeric_limits<double>::infinity(), hi = -lo;
            for (T x : vol.data) {
              double y = slope * double(x) + intercept;
              lo = std::min(lo, y);
              hi = std::max(hi, y);
            }
            auto to_int = [&](auto tag) -> AnyVolume {
              using U = decltype(tag);
              Volume<U> out = make_volume<U>(vol.grid());
              for (std::size_t i = 0; i < n; ++i) out.data[i] = U(slope * double(vol.data[i]) + intercept);
              return out;
            };
            if (lo >= -32768 && hi <= 32767) return to_int(std::int16_t{});
            if (lo >= -2147483648.0 && hi <= 2147483647.0) return to_int(std::int32_t{});
          }
        }
        if constexpr (std::is_same_v<T, double>) {
          for (auto& x : vol.data) x = slope * x + intercept;
          return std::move(vol);
        } else {
          Volume<float> out = make_volume<float>(vol.grid());
          for (std::size_t i = 0; i < n; ++i) out.data[i] = float(slope * double(vol.data[i]) + intercept);
          return out;
        }
      },
      v);
}

// ---- path helpers ----------------------------------------------------------------------

std::string replace_extension(const std::string& path, const std::string& new_ext) {
  std::size_t slash = path.find_last_of('/');
  std::size_t dot = path.rfind('.');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return path + new_ext;
  return path.substr(0, dot) + new_ext;
}

std::string sibling_path(const std::string& base, const std::string& rel) {
  if (!rel.empty() && rel[0] == '/') return rel;
  std::size_t slash = base.find_last_of('/');
  if (slash == std::string::npos) return rel;
  return base.substr(0, slash + 1) + rel;
}

std::vector<std::uint8_t> read_file_range(const std::string& path, std::size_t offset, std::size_t n) {
  if (n != std::size_t(-1)) {
    // Only the declared bytes are read: a regular file's size is checked first, anything
    // else (a FIFO, /dev/zero) is refused without being opened.
    struct stat st;
    if (::stat(path.c_str(), &st) != 0 || !S_ISREG(st.st_mode)) (void)read_file_bytes(path);  // its error
    const std::size_t size = std::size_t(st.st_size);
    if (offset > size)
      fail(path, "truncated file (data expected at byte " + std::to_string(offset) + ", file has " +
                     std::to_string(size) + " bytes)");
    if (n > size - offset)
      fail(path, "truncated file (expected " + std::to_string(n) + " bytes of voxel data, found " +
                     std::to_string(size - offset) + ")");
    std::FILE* f = std::fopen(path.c_str(), "rb");
    if (!f) fail(path, std::string("cannot open for reading (") + std::strerror(errno) + ")");
    std::vector<std::uint8_t> out(n);
    const bool ok = ::fseeko(f, off_t(offset), SEEK_SET) == 0 && std::fread(out.data(), 1, n, f) == n;
    std::fclose(f);
    if (!ok) fail(path, "read error");
    return out;
  }
  std::vector<std::uint8_t> all = read_file_bytes(path);
  if (offset > all.size())
    fail(path, "truncated file (data expected at byte " + std::to_string(offset) + ", file has " +
                   std::to_string(all.size()) + " bytes)");
  std::size_t avail = all.size() - offset;
  if (n != std::size_t(-1) && n > avail)
    fail(path, "truncated file (expected " + std::to_string(n) + " bytes of voxel data, found " +
                   std::to_string(avail) + ")");
  if (n == std::size_t(-1)) n = avail;
  if (offset == 0 && n == all.size()) return all;
  return std::vector<std::uint8_t>(all.begin() + std::ptrdiff_t(offset), all.begin() + std::ptrdiff_t(offset + n));
}

// ---- raw + JSON sidecar ------------------------------------------------------------------

namespace {

std::string base_of_pair(const std::string& path) {
  return replace_extension(path, "");
}

std::vector<double> number_list(const Json& j, std::size_t n, const std::string& what, const std::string& key) {
  std::vector<double> out;
  try {
    if (!j.is_array() || j.size() != n) throw Error("expected an array of " + std::to_string(n) + " numbers");
    for (const auto& x : j.items()) out.push_back(x.as_number());
  } catch (const Error& e) {
    fail(what, "\"" + key + "\": " + e.what());
  }
  return out;
}

}  // namespace

AnyVolume read_raw_json(const std::string& path) {
  const std::string base = base_of_pair(path);
  const std::string json_path = base + ".json";
  std::string text = read_file_text(json_path);
  Json j = Json::parse(text, json_path);
  if (!j.is_object()) fail(json_path, "sidecar must be a JSON object");
  if (const Json* f = j.find("format"); f && !(f->is_string() && f->as_string() == "vseg-raw"))
    fail(json_path, "\"format\" is not \"vseg-raw\"");
  if (const Json* ver = j.find("version"); ver && (!ver->is_number() || ver->as_number() > 1))
    fail(json_path, "unsupported sidecar version");
  Grid g;
  const Json* dims = j.find("dims");
  if (!dims) fail(json_path, "missing \"dims\"");
  auto d = number_list(*dims, 3, json_path, "dims");
  for (int a = 0; a < 3; ++a) {
    if (std::floor(d[a]) != d[a] || !(std::abs(d[a]) < 9.2e18)) fail(json_path, "\"dims\" must be integers");
    g.dims[a] = std::int64_t(d[a]);
  }
  if (const Json* s = j.find("spacing")) {
    auto v = number_list(*s, 3, json_path, "spacing");
    g.spacing = {v[0], v[1], v[2]};
  }
  if (const Json* o = j.find("origin")) {
    auto v = number_list(*o, 3, json_path, "origin");
    g.origin = {v[0], v[1], v[2]};
  }
  if (const Json* dir = j.find("direction")) {
    auto v = number_list(*dir, 9, json_path, "direction");
    for (int i = 0; i < 9; ++i) g.direction.m[std::size_t(i)] = v[std::size_t(i)];
  }
  validate_grid(g, json_path);
  const Json* dt = j.find("dtype");
  if (!dt || !dt->is_string()) fail(json_path, "missing \"dtype\" (a string such as \"int16\")");
  RawType t;
  if (!parse_raw_type(dt->as_string(), &t)) fail(json_path, "unsupported dtype \"" + dt->as_string() + "\"");
  bool big = false;
  if (const Json* bo = j.find("byte_order")) {
    if (!bo->is_string() || (bo->as_string() != "little" && bo->as_string() != "big"))
      fail(json_path, "\"byte_order\" must be \"little\" or \"big\"");
    big = bo->as_string() == "big";
  }
  std::string data_path = base + ".raw";
  if (const Json* df = j.find("data_file")) {
    if (!df->is_string() || df->as_string().empty()) fail(json_path, "\"data_file\" must be a non-empty string");
    data_path = sibling_path(json_path, df->as_string());
  }
  std::size_t skip = 0;
  if (const Json* hb = j.find("header_bytes")) {
    if (!hb->is_number() || hb->as_number() < 0 || std::floor(hb->as_number()) != hb->as_number())
      fail(json_path, "\"header_bytes\" must be a non-negative integer");
    skip = std::size_t(hb->as_number());
  }
  std::size_t need = 0;
  if (__builtin_mul_overflow(g.num_voxels(), raw_type_size(t), &need)) fail(data_path, "voxel data size overflows");
  auto bytes = read_file_range(data_path, skip, need);
  return decode_voxels(g, t, big, bytes.data(), bytes.size(), data_path);
}

void write_raw_json(const std::string& path, const AnyVolume& v, bool big_endian) {
  const std::string base = base_of_pair(path);
  const std::string raw_path = base + ".raw", json_path = base + ".json";
  const Grid& g = grid_of(v);
  std::string raw_name = raw_path.substr(raw_path.find_last_of('/') == std::string::npos ? 0 : raw_path.find_last_of('/') + 1);
  Json j = Json::object();
  j.set("format", "vseg-raw");
  j.set("version", 1);
  j.set("dims", Json::array({Json(g.dims[0]), Json(g.dims[1]), Json(g.dims[2])}));
  j.set("spacing", Json::array({g.spacing.x, g.spacing.y, g.spacing.z}));
  j.set("origin", Json::array({g.origin.x, g.origin.y, g.origin.z}));
  Json dir = Json::array();
  for (double x : g.direction.m) dir.push_back(x);
  j.set("direction", dir);
  j.set("dtype", raw_type_name(raw_type_of(dtype_of(v))));
  j.set("byte_order", big_endian ? "big" : "little");
  j.set("data_file", raw_name);
  std::string text = j.dump(2);  // throws before any file is touched if geometry is not finite

  auto bytes = encode_voxels(v, big_endian);
  {
    AtomicFile f(raw_path);
    f.write(bytes.data(), bytes.size());
    f.commit();
  }
  try {
    write_file_atomic(json_path, text);
  } catch (...) {
    std::remove(raw_path.c_str());
    throw;
  }
}

}  // namespace vseg
