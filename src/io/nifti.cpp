#include "io/nifti.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "core/error.hpp"
#include "core/file_util.hpp"
#include "io/gzip.hpp"
#include "io/json.hpp"
#include "io/raw_json.hpp"

namespace vseg {

namespace {

// NIfTI-1 header byte offsets (the 348-byte nifti_1_header).
constexpr std::size_t kSizeofHdr = 0, kDim = 40, kDatatype = 70, kBitpix = 72, kPixdim = 76, kVoxOffset = 108,
                      kSclSlope = 112, kSclInter = 116, kXyztUnits = 123, kDescrip = 148, kQformCode = 252,
                      kSformCode = 254, kQuaternB = 256, kQoffsetX = 268, kSrowX = 280, kMagic = 344;
constexpr std::size_t kHeaderSize = 348, kExtFlag = 348, kFirstExt = 352;
constexpr int kEcodeComment = 6;
const char kGeomTag[] = "vseg-geometry ";

struct Reader {
  const std::uint8_t* p;
  bool swap;
  template <class T>
  T get(std::size_t off) const {
    T v;
    std::uint8_t b[sizeof(T)];
    std::memcpy(b, p + off, sizeof(T));
    if (swap)
      for (std::size_t a = 0; a < sizeof(T) / 2; ++a) std::swap(b[a], b[sizeof(T) - 1 - a]);
    std::memcpy(&v, b, sizeof(T));
    return v;
  }
};

template <class T>
void put(std::vector<std::uint8_t>& buf, std::size_t off, T v) {
  // Little-endian output regardless of the host.
  std::uint8_t b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  if (host_is_big_endian())
    for (std::size_t a = 0; a < sizeof(T) / 2; ++a) std::swap(b[a], b[sizeof(T) - 1 - a]);
  std::memcpy(buf.data() + off, b, sizeof(T));
}

struct TypeCode {
  int code;
  int bitpix;
  RawType type;
};
const TypeCode kTypes[] = {{2, 8, RawType::u8},      {4, 16, RawType::i16},    {8, 32, RawType::i32},
                           {16, 32, RawType::f32},   {64, 64, RawType::f64},   {256, 8, RawType::i8},
                           {512, 16, RawType::u16},  {768, 32, RawType::u32},  {1024, 64, RawType::i64},
                           {1280, 64, RawType::u64}};

const char* datatype_label(int code) {
  switch (code) {
    case 1: return "binary";
    case 32: return "complex64";
    case 128: return "rgb24";
    case 1536: return "float128";
    case 1792: return "complex128";
    case 2048: return "complex256";
    case 2304: return "rgba32";
    default: return "unknown";
  }
}

// RAS <-> LPS: flip the first two world axes.
constexpr double kFlip[3] = {-1, -1, 1};

// The float32 sform rows the writer stores for grid g (row-major 3x4, RAS). The reader
// recomputes this from the exact-geometry extension to check that it still matches.
std::array<float, 12> sform_of(const Grid& g) {
  std::array<float, 12> s{};
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) s[std::size_t(4 * r + c)] = float(kFlip[r] * g.direction(r, c) * g.spacing[c]);
    s[std::size_t(4 * r + 3)] = float(kFlip[r] * g.origin[r]);
  }
  return s;
}

// Nearest rotation (polar decomposition by the Newton iteration X <- (X + X^-T) / 2).
Mat3 nearest_orthogonal(Mat3 x) {
  for (int it = 0; it < 30; ++it) {
    Mat3 y = transpose(inverse(x));
    Mat3 n;
    double change = 0;
    for (int i = 0; i < 9; ++i) {
      n.m[std::size_t(i)] = 0.5 * (x.m[std::size_t(i)] + y.m[std::size_t(i)]);
      change = std::max(change, std::abs(n.m[std::size_t(i)] - x.m[std::size_t(i)]));
    }
    x = n;
    if (change < 1e-15) break;
  }
  return x;
}

// Unit quaternion (a, b, c, d), a >= 0, of a proper rotation R (the inverse of the formula in
// nifti.hpp): the largest of the four diagonal combinations is used for stability.
void rotation_to_quaternion(const Mat3& R, double& a, double& b, double& c, double& d) {
  double trace = R(0, 0) + R(1, 1) + R(2, 2) + 1;
  if (trace > 0.5) {
    a = 0.5 * std::sqrt(trace);
    b = 0.25 * (R(2, 1) - R(1, 2)) / a;
    c = 0.25 * (R(0, 2) - R(2, 0)) / a;
    d = 0.25 * (R(1, 0) - R(0, 1)) / a;
  } else {
    double xd = 1 + R(0, 0) - (R(1, 1) + R(2, 2));
    double yd = 1 + R(1, 1) - (R(0, 0) + R(2, 2));
    double zd = 1 + R(2, 2) - (R(0, 0) + R(1, 1));
    if (xd > 1) {
      b = 0.5 * std::sqrt(xd);
      c = 0.25 * (R(0, 1) + R(1, 0)) / b;
      d = 0.25 * (R(0, 2) + R(2, 0)) / b;
      a = 0.25 * (R(2, 1) - R(1, 2)) / b;
    } else if (yd > 1) {
      c = 0.5 * std::sqrt(yd);
      b = 0.25 * (R(0, 1) + R(1, 0)) / c;
      d = 0.25 * (R(1, 2) + R(2, 1)) / c;
      a = 0.25 * (R(0, 2) - R(2, 0)) / c;
    } else {
      d = 0.5 * std::sqrt(zd);
      b = 0.25 * (R(0, 2) + R(2, 0)) / d;
      c = 0.25 * (R(1, 2) + R(2, 1)) / d;
      a = 0.25 * (R(1, 0) - R(0, 1)) / d;
    }
  }
  if (a < 0) { a = -a; b = -b; c = -c; d = -d; }
}

Mat3 quaternion_to_rotation(double b, double c, double d) {
  double s = b * b + c * c + d * d;
  double a;
  if (s > 1) {  // rounding in a float header: renormalise, a = 0 (a 180-degree rotation)
    double n = std::sqrt(s);
    b /= n; c /= n; d /= n;
    a = 0;
  } else {
    a = std::sqrt(1 - s);
  }
  Mat3 R;
  R(0, 0) = a * a + b * b - c * c - d * d;
  R(0, 1) = 2 * (b * c - a * d);
  R(0, 2) = 2 * (b * d + a * c);
  R(1, 0) = 2 * (b * c + a * d);
  R(1, 1) = a * a + c * c - b * b - d * d;
  R(1, 2) = 2 * (c * d - a * b);
  R(2, 0) = 2 * (b * d - a * c);
  R(2, 1) = 2 * (c * d + a * b);
  R(2, 2) = a * a + d * d - c * c - b * b;
  return R;
}

// Parses the exact-geometry extension text; false when it is not ours or malformed.
bool parse_geometry_extension(const std::string& text, Grid& g) {
  if (text.compare(0, sizeof(kGeomTag) - 1, kGeomTag) != 0) return false;
  std::string body = text.substr(sizeof(kGeomTag) - 1);
  body.erase(body.find_last_not_of(std::string(" \n\0", 3)) + 1);
  try {
    Json j = Json::parse(body, "nifti extension");
    const Json& s = j.at("spacing");
    const Json& o = j.at("origin");
    const Json& d = j.at("direction");
    if (s.size() != 3 || o.size() != 3 || d.size() != 9) return false;
    for (int a = 0; a < 3; ++a) {
      g.spacing[a] = s[std::size_t(a)].as_number();
      g.origin[a] = o[std::size_t(a)].as_number();
    }
    for (std::size_t i = 0; i < 9; ++i) g.direction.m[i] = d[i].as_number();
  } catch (const Error&) {
    return false;
  }
  return true;
}

// The file's bytes, gunzipped when they start with the gzip magic. A .nii.gz is inflated
// only as far as its header declares (vox_offset + voxels * bitpix / 8): a stream that goes
// on (a gzip bomb, trailing data) is not inflated further, and a header that claims more
// than deflate's 1032:1 ratio can hold is refused before anything is allocated.
std::vector<std::uint8_t> read_nifti_bytes(const std::string& path) {
  std::vector<std::uint8_t> raw = read_file_bytes(path);
  if (!is_gzip(raw.data(), raw.size())) return raw;
  std::vector<std::uint8_t> head = gunzip_prefix(raw.data(), raw.size(), path, kFirstExt);
  if (head.size() < kHeaderSize) return head;  // read_nifti reports the truncation
  Reader rd{head.data(), false};
  if (rd.get<std::int32_t>(kSizeofHdr) != 348) rd.swap = true;
  if (rd.get<std::int32_t>(kSizeofHdr) != 348) return head;  // not NIfTI-1: read_nifti says so
  const int nd = rd.get<std::int16_t>(kDim);
  double need = 1;
  for (int a = 1; a <= std::clamp(nd, 1, 7); ++a) need *= std::max<double>(1, rd.get<std::int16_t>(kDim + 2 * std::size_t(a)));
  need = need * std::max(1, int(rd.get<std::int16_t>(kBitpix))) / 8 + std::max(0.0, double(rd.get<float>(kVoxOffset)));
  if (!std::isfinite(need)) return head;
  if (need > 1032.0 * double(raw.size()) + 1024)
    fail(path, "truncated file (" + std::to_string(raw.size()) + " compressed bytes cannot hold the " +
                   format_double_exact(std::ceil(need)) + " bytes the header declares)");
  return gunzip_prefix(raw.data(), raw.size(), path, std::size_t(std::ceil(need)));
}

}  // namespace

AnyVolume read_nifti(const std::string& path, NiftiInfo* info) {
  std::vector<std::uint8_t> bytes = read_nifti_bytes(path);
  if (bytes.size() < kHeaderSize)
    fail(path, "truncated file (" + std::to_string(bytes.size()) + " bytes, a NIfTI-1 header needs 348)");
  Reader rd{bytes.data(), false};
  std::int32_t hs = rd.get<std::int32_t>(kSizeofHdr);
  if (hs != 348) {
    rd.swap = true;
    std::int32_t sw = rd.get<std::int32_t>(kSizeofHdr);
    if (sw != 348) {
      if (hs == 540 || sw == 540) fail(path, "NIfTI-2 files are not supported (convert to NIfTI-1)");
      fail(path, "not a NIfTI-1 file (wrong magic: sizeof_hdr is " + std::to_string(hs) + ", expected 348)");
    }
  }
  const char* magic = reinterpret_cast<const char*>(bytes.data() + kMagic);
  if (std::memcmp(magic, "ni1\0", 4) == 0)
    fail(path, "NIfTI-1 header/image pairs (magic \"ni1\", .hdr/.img) are not supported; use a single .nii file");
  if (std::memcmp(magic, "n+1\0", 4) != 0)
    fail(path, "not a NIfTI-1 file (wrong magic, expected \"n+1\")");

  // Dimensions: dim[0] in 1..7; anything beyond the third must be 1.
  std::int16_t dim[8];
  for (int a = 0; a < 8; ++a) dim[a] = rd.get<std::int16_t>(kDim + 2 * std::size_t(a));
  if (dim[0] < 1 || dim[0] > 7) fail(path, "invalid dim[0] = " + std::to_string(dim[0]) + " (must be 1..7)");
  Grid g;
  for (int a = 0; a < 3; ++a) g.dims[std::size_t(a)] = a < dim[0] ? dim[a + 1] : 1;
  for (int a = 4; a <= dim[0]; ++a)
    if (dim[a] != 1)
      fail(path, "only 3-D scalar volumes are supported (dim[" + std::to_string(a) + "] = " + std::to_string(dim[a]) + ")");

  int datatype = rd.get<std::int16_t>(kDatatype);
  int bitpix = rd.get<std::int16_t>(kBitpix);
  const TypeCode* tc = nullptr;
  for (const auto& t : kTypes)
    if (t.code == datatype) tc = &t;
  if (!tc)
    fail(path, "unsupported NIfTI datatype " + std::to_string(datatype) + " (" + datatype_label(datatype) + ")");
  if (bitpix != tc->bitpix)
    fail(path, "bitpix " + std::to_string(bitpix) + " does not match datatype " + std::to_string(datatype) + " (" +
                   raw_type_name(tc->type) + ")");

  float pixdim[8];
  for (int a = 0; a < 8; ++a) pixdim[a] = rd.get<float>(kPixdim + 4 * std::size_t(a));
  double unit = 1;  // to mm
  switch (bytes[kXyztUnits] & 7) {
    case 1: unit = 1000; break;   // metre
    case 3: unit = 0.001; break;  // micrometre
    default: break;               // mm or unknown
  }
  int qform_code = rd.get<std::int16_t>(kQformCode);
  int sform_code = rd.get<std::int16_t>(kSformCode);
  const char* transform;
  std::array<float, 12> srow{};
  for (std::size_t i = 0; i < 12; ++i) srow[i] = rd.get<float>(kSrowX + 4 * i);
  bool use_sform = sform_code > 0;
  if (use_sform) {
    transform = "sform";
    for (int c = 0; c < 3; ++c) {
      Vec3 col{kFlip[0] * srow[std::size_t(c)], kFlip[1] * srow[std::size_t(4 + c)], kFlip[2] * srow[std::size_t(8 + c)]};
      col = col * unit;
      double len = norm(col);
      g.spacing[c] = len;
      if (len > 0 && std::isfinite(len)) g.direction.set_col(c, col / len);
    }
    for (int r = 0; r < 3; ++r) g.origin[r] = kFlip[r] * srow[std::size_t(4 * r + 3)] * unit;
    // A degenerate sform (zero column, singular) next to a valid qform: trust the qform.
    bool degenerate = std::abs(determinant(g.direction)) < 1e-6;
    for (int a = 0; a < 3; ++a) degenerate = degenerate || !(g.spacing[a] > 0 && std::isfinite(g.spacing[a]));
    if (degenerate && qform_code > 0) {
      use_sform = false;
      g = Grid{};
      for (int a = 0; a < 3; ++a) g.dims[std::size_t(a)] = a < dim[0] ? dim[a + 1] : 1;
    }
  }
  if (use_sform) {
    // geometry set above
  } else if (qform_code > 0) {
    transform = "qform";
    double qfac = pixdim[0] < 0 ? -1 : 1;
    Mat3 R = quaternion_to_rotation(rd.get<float>(kQuaternB), rd.get<float>(kQuaternB + 4), rd.get<float>(kQuaternB + 8));
    for (int r = 0; r < 3; ++r) {
      R(r, 2) *= qfac;
      for (int c = 0; c < 3; ++c) g.direction(r, c) = kFlip[r] * R(r, c);
      g.origin[r] = kFlip[r] * rd.get<float>(kQoffsetX + 4 * std::size_t(r)) * unit;
    }
    for (int a = 0; a < 3; ++a) g.spacing[a] = std::abs(double(pixdim[a + 1])) * unit;
  } else {
    transform = "pixdim";
    for (int a = 0; a < 3; ++a) g.spacing[a] = std::abs(double(pixdim[a + 1])) * unit;
    for (int r = 0; r < 3; ++r) g.direction(r, r) = kFlip[r];
  }

  // Flipping signs turns RAS zeros into -0; store +0 (x + 0.0 == +0 for x == -0).
  for (double& d : g.direction.m) d += 0.0;
  for (int a = 0; a < 3; ++a) g.origin[a] += 0.0;

  double vox = rd.get<float>(kVoxOffset);
  if (!std::isfinite(vox) || vox < 0 || std::floor(vox) != vox) fail(path, "invalid vox_offset " + std::to_string(vox));
  // Compared as a double first: a float offset of 1e20 does not fit a size_t.
  if (vox > double(bytes.size()))
    fail(path, "truncated file (voxel data starts at byte " + format_double_exact(vox) + ", file has " +
                   std::to_string(bytes.size()) + ")");
  std::size_t offset = std::max<std::size_t>(std::size_t(vox), kFirstExt);

  // Header extensions: the exact-geometry one, when present and consistent with the sform.
  bool exact = false;
  if (bytes.size() >= kFirstExt && bytes[kExtFlag] != 0 && use_sform) {
    std::size_t p = kFirstExt;
    while (p + 8 <= offset && p + 8 <= bytes.size()) {
      std::int32_t esize = rd.get<std::int32_t>(p);
      std::int32_t ecode = rd.get<std::int32_t>(p + 4);
      if (esize < 16 || p + std::size_t(esize) > offset || p + std::size_t(esize) > bytes.size()) break;
      if (ecode == kEcodeComment) {
        std::string text(reinterpret_cast<const char*>(bytes.data() + p + 8), std::size_t(esize) - 8);
        Grid eg = g;
        if (unit == 1 && parse_geometry_extension(text, eg) && sform_of(eg) == srow) {
          static_cast<Grid&>(g) = eg;
          exact = true;
        }
      }
      p += std::size_t(esize);
    }
  }
  validate_grid(g, path);
  if (offset > bytes.size())
    fail(path, "truncated file (voxel data starts at byte " + std::to_string(offset) + ", file has " +
                   std::to_string(bytes.size()) + ")");

  bool big = rd.swap != host_is_big_endian();
  AnyVolume v = decode_voxels(g, tc->type, big, bytes.data() + offset, bytes.size() - offset, path);
  double slope = rd.get<float>(kSclSlope), inter = rd.get<float>(kSclInter);
  bytes.clear();
  bytes.shrink_to_fit();
  if (!std::isfinite(slope) || !std::isfinite(inter)) slope = 0;  // NaN/inf: the standard says "ignore"
  v = apply_intensity_scaling(std::move(v), slope, inter);
  if (info) {
    info->datatype = datatype;
    info->big_endian = big;
    info->sform_code = sform_code;
    info->qform_code = qform_code;
    info->transform = transform;
    info->exact_geometry = exact;
    info->scl_slope = slope;
    info->scl_inter = inter;
  }
  return v;
}

namespace {

// The header, its extension included, of a volume of grid g and type t (vox_offset = its size).
std::vector<std::uint8_t> nifti_header(const std::string& path, const Grid& g, DType type, const NiftiWriteOptions& opt) {
  validate_grid(g, path);
  for (int a = 0; a < 3; ++a)
    if (g.dims[std::size_t(a)] > 32767)
      fail(path, "dimension " + std::to_string(g.dims[std::size_t(a)]) + " exceeds the NIfTI-1 limit of 32767");
  RawType rt = raw_type_of(type);
  const TypeCode* tc = nullptr;
  for (const auto& t : kTypes)
    if (t.type == rt) tc = &t;

  std::string ext;
  if (opt.exact_geometry_extension) {
    Json j = Json::object();
    j.set("spacing", Json::array({g.spacing.x, g.spacing.y, g.spacing.z}));
    j.set("origin", Json::array({g.origin.x, g.origin.y, g.origin.z}));
    Json d = Json::array();
    for (double x : g.direction.m) d.push_back(x);
    j.set("direction", d);
    ext = kGeomTag + j.dump(-1);
    ext.resize((ext.size() + 8 + 15) / 16 * 16 - 8, '\0');  // esize multiple of 16
  }
  std::size_t ext_bytes = ext.empty() ? 0 : ext.size() + 8;
  std::size_t vox_offset = kFirstExt + ext_bytes;

  std::vector<std::uint8_t> hdr(vox_offset, 0);
  put<std::int32_t>(hdr, kSizeofHdr, 348);
  put<std::int16_t>(hdr, kDim, 3);
  for (int a = 0; a < 3; ++a) put<std::int16_t>(hdr, kDim + 2 + 2 * std::size_t(a), std::int16_t(g.dims[std::size_t(a)]));
  for (int a = 4; a < 8; ++a) put<std::int16_t>(hdr, kDim + 2 * std::size_t(a), 1);
  put<std::int16_t>(hdr, kDatatype, std::int16_t(tc->code));
  put<std::int16_t>(hdr, kBitpix, std::int16_t(tc->bitpix));

  // qform: the nearest proper rotation of the RAS direction, with qfac carrying a reflection.
  Mat3 dras;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) dras(r, c) = kFlip[r] * g.direction(r, c);
  double qfac = 1;
  if (determinant(dras) < 0) {
    qfac = -1;
    for (int r = 0; r < 3; ++r) dras(r, 2) = -dras(r, 2);
  }
  Mat3 rot = nearest_orthogonal(dras);
  double qa, qb, qc, qd;
  rotation_to_quaternion(rot, qa, qb, qc, qd);

  put<float>(hdr, kPixdim, float(qfac));
  for (int a = 0; a < 3; ++a) put<float>(hdr, kPixdim + 4 + 4 * std::size_t(a), float(g.spacing[a]));
  put<float>(hdr, kVoxOffset, float(vox_offset));
  put<float>(hdr, kSclSlope, 0.0f);
  put<float>(hdr, kSclInter, 0.0f);
  hdr[kXyztUnits] = 2;  // mm
  std::memcpy(hdr.data() + kDescrip, "vseg", 4);
  put<std::int16_t>(hdr, kQformCode, 1);
  put<std::int16_t>(hdr, kSformCode, 1);
  put<float>(hdr, kQuaternB, float(qb));
  put<float>(hdr, kQuaternB + 4, float(qc));
  put<float>(hdr, kQuaternB + 8, float(qd));
  for (int r = 0; r < 3; ++r) put<float>(hdr, kQoffsetX + 4 * std::size_t(r), float(kFlip[r] * g.origin[r]));
  auto srow = sform_of(g);
  for (std::size_t i = 0; i < 12; ++i) put<float>(hdr, kSrowX + 4 * i, srow[i]);
  std::memcpy(hdr.data() + kMagic, "n+1\0", 4);
  if (!ext.empty()) {
    hdr[kExtFlag] = 1;
    put<std::int32_t>(hdr, kFirstExt, std::int32_t(ext_bytes));
    put<std::int32_t>(hdr, kFirstExt + 4, kEcodeComment);
    std::memcpy(hdr.data() + kFirstExt + 8, ext.data(), ext.size());
  }

  return hdr;
}

}  // namespace

template <class T>
void write_nifti(const std::string& path, const Volume<T>& v, const NiftiWriteOptions& opt) {
  if (opt.gzip_level < 0 || opt.gzip_level > 9) fail(path, "gzip level must be 0..9, got " + std::to_string(opt.gzip_level));
  const std::vector<std::uint8_t> hdr = nifti_header(path, v.grid(), v.dtype(), opt);
  // Little-endian voxels straight from memory on a little-endian host (no copy).
  std::vector<std::uint8_t> swapped;
  const std::uint8_t* data = reinterpret_cast<const std::uint8_t*>(v.data.data());
  const std::size_t bytes = v.data.size() * sizeof(T);
  if (host_is_big_endian() && sizeof(T) > 1) {
    swapped = encode_voxels(AnyVolume(v), false);
    data = swapped.data();
  }
  AtomicFile f(path);
  if (ends_with_nocase(path, ".gz")) {
    // Members: the header, then the voxels in pieces deflated in parallel (gzip_members).
    const auto sink = [&f](const std::uint8_t* z, std::size_t n) { f.write(z, n); };
    gzip_members(hdr.data(), hdr.size(), opt.gzip_level, sink);
    if (bytes > 0) gzip_members(data, bytes, opt.gzip_level, sink);
  } else {
    f.write(hdr.data(), hdr.size());
    f.write(data, bytes);
  }
  f.commit();
}

template void write_nifti(const std::string&, const Volume<std::uint8_t>&, const NiftiWriteOptions&);
template void write_nifti(const std::string&, const Volume<std::int16_t>&, const NiftiWriteOptions&);
template void write_nifti(const std::string&, const Volume<std::uint16_t>&, const NiftiWriteOptions&);
template void write_nifti(const std::string&, const Volume<std::int32_t>&, const NiftiWriteOptions&);
template void write_nifti(const std::string&, const Volume<float>&, const NiftiWriteOptions&);
template void write_nifti(const std::string&, const Volume<double>&, const NiftiWriteOptions&);

void write_nifti(const std::string& path, const AnyVolume& v, const NiftiWriteOptions& opt) {
  std::visit([&](const auto& vol) { write_nifti(path, vol, opt); }, v);
}

}  // namespace vseg
