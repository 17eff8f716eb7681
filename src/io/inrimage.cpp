#include "io/inrimage.hpp"

#include <cmath>
#include <cstdlib>
#include <cstring>

#include "core/error.hpp"
#include "core/file_util.hpp"
#include "io/gzip.hpp"
#include "io/json.hpp"
#include "io/raw_json.hpp"

namespace vseg {

namespace {

const char kMagic[] = "#INRIMAGE-4#{";
const char kEnd[] = "##}\n";
const char kDirKey[] = "#VSEG_DIRECTION=";

double parse_number(const std::string& val, const std::string& path, const std::string& key) {
  char* end = nullptr;
  double d = std::strtod(val.c_str(), &end);
  if (end == val.c_str()) fail(path, key + ": expected a number, found '" + val + "'");
  return d;
}

}  // namespace

AnyVolume read_inrimage(const std::string& path) {
  // .inr.gz: the header (within the first MiB) is inflated first, the voxels afterwards and
  // only as far as the header declares (a gzip bomb stops there).
  std::vector<std::uint8_t> bytes = read_file_bytes(path), gz;
  if (is_gzip(bytes.data(), bytes.size())) {
    gz = std::move(bytes);
    bytes = gunzip_prefix(gz.data(), gz.size(), path, std::size_t(1) << 20);
  }
  const std::size_t m = sizeof(kMagic) - 1;
  if (bytes.size() < m || std::memcmp(bytes.data(), kMagic, m) != 0)
    fail(path, "not an INRIMAGE-4 file (wrong magic, expected \"#INRIMAGE-4#{\")");
  // The header ends with "##}\n"; search within a sane bound.
  std::size_t end = std::string::npos;
  std::size_t limit = std::min<std::size_t>(bytes.size(), 1 << 20);
  for (std::size_t p = m; p + 4 <= limit; ++p)
    if (std::memcmp(bytes.data() + p, kEnd, 4) == 0) { end = p + 4; break; }
  if (end == std::string::npos) fail(path, "truncated INRIMAGE header (no \"##}\" terminator)");
  std::string header(reinterpret_cast<const char*>(bytes.data()), end);

  std::int64_t dims[3] = {0, 0, 0};
  long long vdim = 1, pixsize = 0;
  std::string type, cpu = "decm";
  Grid g;
  bool have_dir = false;
  // XDIM, VDIM, PIXSIZE, ...: integers; a value beyond int64 is refused before the
  // conversion, which would be undefined behaviour.
  auto integer_field = [&](const std::string& val, const std::string& key) {
    double d = parse_number(val, path, key);
    if (std::floor(d) != d || !(std::abs(d) < 9.2e18)) fail(path, key + " must be an integer");
    return std::int64_t(d);
  };
  std::size_t pos = 0;
  while (pos < header.size()) {
    std::size_t eol = header.find('\n', pos);
    if (eol == std::string::npos) eol = header.size();
    std::string line = header.substr(pos, eol - pos);
    pos = eol + 1;
    if (line.compare(0, sizeof(kDirKey) - 1, kDirKey) == 0) {
      std::string val = line.substr(sizeof(kDirKey) - 1);
      const char* p = val.c_str();
      for (int i = 0; i < 9; ++i) {
        char* e = nullptr;
        g.direction.m[std::size_t(i)] = std::strtod(p, &e);
        if (e == p) fail(path, "malformed #VSEG_DIRECTION line");
        p = e;
      }
      have_dir = true;
      continue;
    }
    if (line.empty() || line[0] == '#') continue;
    std::size_t eq = line.find('=');
    if (eq == std::string::npos) continue;
    std::string key = line.substr(0, eq), val = line.substr(eq + 1);
    if (key == "XDIM" || key == "YDIM" || key == "ZDIM") {
      dims[key[0] - 'X'] = integer_field(val, key);
    } else if (key == "VDIM") {
      vdim = integer_field(val, key);
    } else if (key == "TYPE") {
      type = val;
    } else if (key == "PIXSIZE") {
      pixsize = integer_field(val, key);  // "16 bits"
    } else if (key == "CPU") {
      cpu = val;
    } else if (key == "VX" || key == "VY" || key == "VZ") {
      g.spacing[key[1] - 'X'] = parse_number(val, path, key);
    } else if (key == "XO" || key == "YO" || key == "ZO") {
      g.origin[key[0] - 'X'] = parse_number(val, path, key);
    }
  }
  (void)have_dir;
  if (vdim != 1) fail(path, "unsupported VDIM=" + std::to_string(vdim) + " (only scalar images)");
  RawType t;
  if (type == "unsigned fixed") {
    if (pixsize == 8) t = RawType::u8;
    else if (pixsize == 16) t = RawType::u16;
    else if (pixsize == 32) t = RawType::u32;
    else if (pixsize == 64) t = RawType::u64;
    else fail(path, "unsupported PIXSIZE " + std::to_string(pixsize) + " bits for TYPE=unsigned fixed");
  } else if (type == "signed fixed") {
    if (pixsize == 8) t = RawType::i8;
    else if (pixsize == 16) t = RawType::i16;
    else if (pixsize == 32) t = RawType::i32;
    else if (pixsize == 64) t = RawType::i64;
    else fail(path, "unsupported PIXSIZE " + std::to_string(pixsize) + " bits for TYPE=signed fixed");
  } else if (type == "float") {
    if (pixsize == 32) t = RawType::f32;
    else if (pixsize == 64) t = RawType::f64;
    else fail(path, "unsupported PIXSIZE " + std::to_string(pixsize) + " bits for TYPE=float");
  } else {
    fail(path, "unsupported INRIMAGE TYPE '" + type + "'");
  }
  bool big;
  if (cpu == "decm" || cpu == "alpha" || cpu == "pc") big = false;
  else if (cpu == "sun" || cpu == "sgi") big = true;
  else fail(path, "unknown INRIMAGE CPU '" + cpu + "'");
  for (int a = 0; a < 3; ++a) g.dims[std::size_t(a)] = dims[a];
  validate_grid(g, path);
  if (!gz.empty()) {
    const double need = double(end) + double(g.num_voxels()) * double(raw_type_size(t));
    if (need > 1032.0 * double(gz.size()) + 1024)
      fail(path, "truncated file (" + std::to_string(gz.size()) + " compressed bytes cannot hold the " +
                     format_double_exact(need) + " bytes the header declares)");
    bytes = gunzip_prefix(gz.data(), gz.size(), path, std::size_t(need));
  }
  return decode_voxels(g, t, big, bytes.data() + end, bytes.size() - end, path);
}

void write_inrimage(const std::string& path, const AnyVolume& v) {
  const Grid& g = grid_of(v);
  validate_grid(g, path);
  DType dt = dtype_of(v);
  const char* type = dt == DType::f32 || dt == DType::f64 ? "float"
                     : (dt == DType::u8 || dt == DType::u16) ? "unsigned fixed"
                                                             : "signed fixed";
  std::string h = std::string(kMagic) + "\n";
  h += "XDIM=" + std::to_string(g.dims[0]) + "\nYDIM=" + std::to_string(g.dims[1]) + "\nZDIM=" +
       std::to_string(g.dims[2]) + "\nVDIM=1\n";
  h += std::string("TYPE=") + type + "\n";
  h += "PIXSIZE=" + std::to_string(8 * dtype_size(dt)) + " bits\n";
  if (dt != DType::f32 && dt != DType::f64) h += "SCALE=2**0\n";
  h += "CPU=decm\n";
  h += "VX=" + format_double_exact(g.spacing.x) + "\nVY=" + format_double_exact(g.spacing.y) +
       "\nVZ=" + format_double_exact(g.spacing.z) + "\n";
  h += "XO=" + format_double_exact(g.origin.x) + "\nYO=" + format_double_exact(g.origin.y) +
       "\nZO=" + format_double_exact(g.origin.z) + "\n";
  h += kDirKey;
  for (std::size_t i = 0; i < 9; ++i) {
    if (i) h += ' ';
    h += format_double_exact(g.direction.m[i]);
  }
  h += "\n";
  std::size_t total = (h.size() + 4 + 255) / 256 * 256;
  h.append(total - h.size() - 4, '\n');
  h += kEnd;

  std::vector<std::uint8_t> data = encode_voxels(v, false);
  AtomicFile f(path);
  if (ends_with_nocase(path, ".gz")) {
    std::vector<std::uint8_t> all(h.begin(), h.end());
    all.insert(all.end(), data.begin(), data.end());
    data.clear();
    data.shrink_to_fit();
    auto z = gzip(all.data(), all.size());
    f.write(z.data(), z.size());
  } else {
    f.write(h);
    f.write(data.data(), data.size());
  }
  f.commit();
}

}  // namespace vseg
