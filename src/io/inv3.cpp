// InVesalius 3 project reader (.inv3).
//
// Layout (format_version 1, InVesalius 3.0 beta 3 onwards): a tar archive, gzip'd unless
// saved with compress = False, holding one folder with
//   main.plist   XML plist: "matrix" = {filename, shape [nz, ny, nx], dtype}, "spacing" =
//                [sx, sy, sz] mm, "orientation" (1 / "AXIAL", 2 / "CORONAL", 3 / "SAGITAL"),
//                "modality", "scalar_range", masks, surfaces, ...
//   matrix.dat   the image as a raw numpy memmap in C order, i.e. x fastest then y then z
//                (a .npy header, if present, is honoured: dtype, shape, fortran_order)
//   mask_*.dat / mask_*.plist / surface_*.vtp   not read here.
//
// Orientation convention. InVesalius keeps no patient geometry in the project (no origin,
// no direction cosines), only the voxel grid it built from the DICOM series:
//   - each DICOM frame is stored with its rows reversed (matrix[n] = frame[::-1]), and
//   - the slices are ordered by gdcm's IPPSorter, i.e. ascending along the slice normal;
//   coronal series are re-stacked into the same axial-like (z, y, x) layout, with their
//   slice order reversed; sagittal ones as (rows, columns, slice).
// For a head-first supine scan (row cosine +x, column cosine +y, the usual case) this makes
// the stored axes, for AXIAL and CORONAL projects: i -> patient Left, j -> Anterior,
// k -> Superior; for SAGITAL projects: i -> Right, j -> Posterior, k -> Superior. (Checked on
// Cranium.inv3: the orbits and nose sit at large j, the skull vertex at large k.)
// We return the volume in vseg's LPS frame with an identity direction by reversing the one
// stored axis that points the wrong way (j for AXIAL / CORONAL, i for SAGITAL), so
//     vseg (i, j, k)  =  matrix[k, ny-1-j, i]       (AXIAL, CORONAL)
//     vseg (i, j, k)  =  matrix[k, j, nx-1-i]       (SAGITAL)
// which is also the row order of the original DICOM frames and of InVesalius' own NIfTI
// export (it applies the same fliplr). Spacing is the plist's [sx, sy, sz]; the origin is
// (0, 0, 0) because the project does not record one. A left/right mirror of the acquisition
// (feet-first or prone scans) cannot be recovered from the project and is not attempted; the
// optional "affine" entry of newer projects (set when a NIfTI file was imported) is ignored.
#include <charconv>
#include <cstring>
#include <type_traits>

#include "core/error.hpp"
#include "core/file_util.hpp"
#include "core/memory.hpp"
#include "io/dicom.hpp"
#include "io/gzip.hpp"
#include "io/plist.hpp"
#include "io/tar.hpp"

namespace vseg {
namespace {

struct NumpyType {
  char kind = 0;        // 'i' signed, 'u' unsigned, 'f' float
  int size = 0;         // bytes
  bool big_endian = false;
};

// numpy dtype spellings: "int16", "uint8", "float32", "<i2", ">f4", "|u1", "float", "double".
bool parse_dtype(std::string s, NumpyType& t) {
  t = NumpyType{};
  if (!s.empty() && (s[0] == '<' || s[0] == '>' || s[0] == '|' || s[0] == '=')) {
    t.big_endian = s[0] == '>';
    s.erase(0, 1);
  }
  struct Name {
    const char* name;
    char kind;
    int size;
  };
  static const Name names[] = {{"int8", 'i', 1},    {"uint8", 'u', 1},   {"int16", 'i', 2},   {"uint16", 'u', 2},
                               {"int32", 'i', 4},   {"uint32", 'u', 4},  {"int64", 'i', 8},   {"uint64", 'u', 8},
                               {"float32", 'f', 4}, {"float64", 'f', 8}, {"float", 'f', 8},   {"double", 'f', 8},
                               {"i1", 'i', 1},      {"u1", 'u', 1},      {"i2", 'i', 2},      {"u2", 'u', 2},
                               {"i4", 'i', 4},      {"u4", 'u', 4},      {"i8", 'i', 8},      {"u8", 'u', 8},
                               {"f4", 'f', 4},      {"f8", 'f', 8},      {"b1", 'u', 1},      {"bool", 'u', 1}};
  for (const Name& n : names)
    if (s == n.name) {
      t.kind = n.kind;
      t.size = n.size;
      return true;
    }
  return false;
}

// .npy header (format 1.0: magic, 2 bytes version, uint16 LE header length; 2.0/3.0: uint32),
// then a Python dict literal: {'descr': '<i2', 'fortran_order': False, 'shape': (108, 256, 256), }
struct NpyHeader {
  std::size_t data_offset = 0;
  std::string descr;
  bool fortran_order = false;
  std::vector<std::int64_t> shape;
};

bool parse_npy(const std::uint8_t* d, std::size_t n, NpyHeader& h, const std::string& what) {
  if (n < 10 || std::memcmp(d, "\x93NUMPY", 6) != 0) return false;
  std::size_t hlen, start;
  if (d[6] == 1) {
    hlen = std::size_t(d[8]) | (std::size_t(d[9]) << 8);
    start = 10;
  } else {
    if (n < 12) fail(what, "truncated .npy header");
    hlen = std::size_t(d[8]) | (std::size_t(d[9]) << 8) | (std::size_t(d[10]) << 16) | (std::size_t(d[11]) << 24);
    start = 12;
  }
  if (hlen > n - start) fail(what, "truncated .npy header");
  std::string dict(reinterpret_cast<const char*>(d + start), hlen);
  h.data_offset = start + hlen;
  auto value_after = [&](const char* key) -> std::string {
    std::size_t k = dict.find(std::string("'") + key + "'");
    if (k == std::string::npos) fail(what, std::string(".npy header has no '") + key + "'");
    std::size_t colon = dict.find(':', k);
    if (colon == std::string::npos) fail(what, ".npy header is malformed");
    std::size_t b = colon + 1;
    while (b < dict.size() && dict[b] == ' ') ++b;
    return dict.substr(b);
  };
  std::string descr = value_after("descr");
  if (descr.empty() || (descr[0] != '\'' && descr[0] != '"')) fail(what, ".npy descr is not a simple dtype");
  std::size_t q = descr.find(descr[0], 1);
  h.descr = descr.substr(1, q - 1);
  h.fortran_order = value_after("fortran_order").rfind("True", 0) == 0;
  std::string shape = value_after("shape");
  std::size_t close = shape.find(')');
  if (shape.empty() || shape[0] != '(' || close == std::string::npos) fail(what, ".npy shape is malformed");
  std::string inner = shape.substr(1, close - 1);
  std::size_t p = 0;
  while (p < inner.size()) {
    while (p < inner.size() && (inner[p] == ' ' || inner[p] == ',')) ++p;
    if (p >= inner.size()) break;
    std::size_t e = p;
    while (e < inner.size() && inner[e] >= '0' && inner[e] <= '9') ++e;
    if (e == p) fail(what, ".npy shape is malformed");
    std::int64_t dim = 0;
    auto [endp, ec] = std::from_chars(inner.data() + p, inner.data() + e, dim);
    if (ec != std::errc() || endp != inner.data() + e) fail(what, ".npy shape is malformed");
    h.shape.push_back(dim);
    p = e;
  }
  return true;
}

template <class S>
S load(const std::uint8_t* p, bool swap) {
  std::uint8_t b[sizeof(S)];
  std::memcpy(b, p, sizeof(S));
  if (swap)
    for (std::size_t i = 0; i < sizeof(S) / 2; ++i) std::swap(b[i], b[sizeof(S) - 1 - i]);
  S v;
  std::memcpy(&v, b, sizeof(S));
  return v;
}

enum class Flip { j, i };

// Copies the stored (nz, ny, nx) array into vol (x fastest), reversing one axis (see the
// file comment). S = stored element type, T = volume element type.
template <class T, class S>
void copy_matrix(Volume<T>& vol, const std::uint8_t* src, bool swap, bool fortran, Flip flip) {
  const std::int64_t nx = vol.nx(), ny = vol.ny(), nz = vol.nz();
  const bool fast = !swap && !fortran && flip == Flip::j && sizeof(S) == sizeof(T) && std::is_same_v<S, T>;
#pragma omp parallel for schedule(static)
  for (std::int64_t k = 0; k < nz; ++k) {
    for (std::int64_t j = 0; j < ny; ++j) {
      T* out = vol.data.data() + vol.index(0, j, k);
      if (fast) {  // one stored row is one output row
        std::memcpy(out, src + sizeof(S) * std::size_t(nx * ((ny - 1 - j) + ny * k)), sizeof(S) * std::size_t(nx));
        continue;
      }
      for (std::int64_t i = 0; i < nx; ++i) {
        std::int64_t si = flip == Flip::i ? nx - 1 - i : i;
        std::int64_t sj = flip == Flip::j ? ny - 1 - j : j;
        // C order: (k, j, i) at i + nx (j + ny k);  Fortran order: k + nz (j + ny i).
        std::int64_t s = fortran ? k + nz * (sj + ny * si) : si + nx * (sj + ny * k);
        out[i] = T(load<S>(src + sizeof(S) * std::size_t(s), swap));
      }
    }
  }
}

template <class T, class S>
AnyVolume make_volume(const Grid& g, const std::uint8_t* src, bool swap, bool fortran, Flip flip) {
  Volume<T> v(g);
  copy_matrix<T, S>(v, src, swap, fortran, flip);
  return v;
}

}  // namespace

AnyVolume read_inv3(const std::string& path) {
  std::vector<std::uint8_t> file = read_file_bytes(path);
  std::vector<std::uint8_t> unzipped;
  const std::uint8_t* tar = file.data();
  std::size_t tar_size = file.size();
  if (is_gzip(file.data(), file.size())) {
    // The archive declares no size before its members, so the inflated stream is bounded by
    // the memory ceiling (core/memory.hpp): growing by doubling holds up to three times the
    // output at once, so a third of what is left under it (a gzip bomb stops there).
    const std::uint64_t cap = memory_ceiling(), used = memory_in_use();
    const std::uint64_t room = cap == 0 ? 0 : (cap > used ? (cap - used) / 3 : 1);
    if (room == 0) {
      unzipped = gunzip(file.data(), file.size(), path);
    } else {
      unzipped = gunzip_prefix(file.data(), file.size(), path, std::size_t(room + 1));
      if (unzipped.size() > room)
        fail(path, "the archive inflates beyond " + format_bytes(room) + ", a third of the memory left under the ceiling of " +
                       format_bytes(cap) + " (--max-memory)");
    }
    std::vector<std::uint8_t>().swap(file);
    tar = unzipped.data();
    tar_size = unzipped.size();
  }
  if (!is_tar(tar, tar_size)) fail(path, "not an InVesalius project (neither a gzip'd nor a plain tar archive)");
  std::vector<TarMember> members = list_tar(tar, tar_size, path);

  const TarMember* main_plist = nullptr;
  for (const TarMember& m : members)
    if (m.is_file() && tar_basename(m.name) == "main.plist" && (!main_plist || m.name.size() < main_plist->name.size())) main_plist = &m;
  if (!main_plist) fail(path, "no main.plist in the archive (not an InVesalius 3 project)");
  const std::string plist_what = path + ":" + main_plist->name;
  PlistValue proj = parse_plist(
      std::string_view(reinterpret_cast<const char*>(tar + main_plist->offset), main_plist->size), plist_what);
  if (proj.kind != PlistValue::Kind::dict) fail(plist_what, "top-level value is not a dict");

  const PlistValue* matrix = proj.find("matrix");
  if (!matrix || matrix->kind != PlistValue::Kind::dict)
    fail(plist_what, "no 'matrix' entry (projects older than format_version 1 store a .vti image; not supported)");
  const PlistValue* fname = matrix->find("filename");
  const PlistValue* shape = matrix->find("shape");
  const PlistValue* dtype = matrix->find("dtype");
  if (!fname || fname->kind != PlistValue::Kind::string || fname->text.empty())
    fail(plist_what, "matrix has no 'filename'");
  if (!shape || shape->kind != PlistValue::Kind::array || shape->items.size() != 3)
    fail(plist_what, "matrix 'shape' is not an array of 3 integers");
  if (!dtype || dtype->kind != PlistValue::Kind::string) fail(plist_what, "matrix has no 'dtype'");
  std::array<std::int64_t, 3> zyx{};
  for (int a = 0; a < 3; ++a) {
    if (shape->items[a].kind != PlistValue::Kind::integer) fail(plist_what, "matrix 'shape' is not an array of 3 integers");
    zyx[a] = shape->items[a].integer;
  }
  const PlistValue* spacing = proj.find("spacing");
  if (!spacing || spacing->kind != PlistValue::Kind::array || spacing->items.size() != 3)
    fail(plist_what, "no 'spacing' array of 3 numbers");
  Vec3 sp;
  for (int a = 0; a < 3; ++a) {
    if (!spacing->items[a].is_number()) fail(plist_what, "'spacing' is not an array of 3 numbers");
    sp[a] = spacing->items[a].number();
  }

  Flip flip = Flip::j;
  if (const PlistValue* o = proj.find("orientation")) {
    std::string name = o->kind == PlistValue::Kind::integer ? std::to_string(o->integer) : o->text;
    if (name == "1" || name == "AXIAL" || name == "2" || name == "CORONAL")
      flip = Flip::j;
    else if (name == "3" || name == "SAGITAL" || name == "SAGITTAL")
      flip = Flip::i;
    else
      fail(plist_what, "unknown 'orientation' " + name);
  }

  // The matrix file: same folder as main.plist.
  std::string folder = main_plist->name.substr(0, main_plist->name.size() - std::string("main.plist").size());
  const TarMember* mat = nullptr;
  for (const TarMember& m : members)
    if (m.is_file() && m.name == folder + fname->text) mat = &m;
  if (!mat)
    for (const TarMember& m : members)
      if (m.is_file() && tar_basename(m.name) == tar_basename(fname->text)) mat = &m;
  if (!mat) fail(path, "matrix file '" + fname->text + "' named in main.plist is not in the archive");
  const std::string mat_what = path + ":" + mat->name;

  NumpyType nt;
  if (!parse_dtype(dtype->text, nt)) fail(plist_what, "unsupported matrix dtype '" + dtype->text + "'");
  const std::uint8_t* src = tar + mat->offset;
  std::size_t src_size = mat->size;
  bool fortran = false;
  NpyHeader npy;
  if (parse_npy(src, src_size, npy, mat_what)) {
    NumpyType nt2;
    if (!parse_dtype(npy.descr, nt2)) fail(mat_what, "unsupported .npy dtype '" + npy.descr + "'");
    if (npy.shape.size() != 3 || npy.shape[0] != zyx[0] || npy.shape[1] != zyx[1] || npy.shape[2] != zyx[2])
      fail(mat_what, ".npy shape differs from the shape in main.plist");
    nt = nt2;
    fortran = npy.fortran_order;
    src += npy.data_offset;
    src_size -= npy.data_offset;
  }

  Grid g;
  g.dims = {zyx[2], zyx[1], zyx[0]};
  g.spacing = sp;
  validate_grid(g, path);
  const std::size_t need = g.num_voxels() * std::size_t(nt.size);
  if (src_size != need)
    fail(mat_what, "holds " + std::to_string(src_size) + " bytes; shape " + std::to_string(zyx[0]) + "x" +
                       std::to_string(zyx[1]) + "x" + std::to_string(zyx[2]) + " of " + dtype->text + " needs " +
                       std::to_string(need) + (src_size < need ? " (truncated)" : ""));
  const bool swap = nt.big_endian && nt.size > 1;

  switch (nt.kind) {
    case 'u':
      if (nt.size == 1) return make_volume<std::uint8_t, std::uint8_t>(g, src, swap, fortran, flip);
      if (nt.size == 2) return make_volume<std::uint16_t, std::uint16_t>(g, src, swap, fortran, flip);
      break;
    case 'i':
      if (nt.size == 1) return make_volume<std::int16_t, std::int8_t>(g, src, swap, fortran, flip);
      if (nt.size == 2) return make_volume<std::int16_t, std::int16_t>(g, src, swap, fortran, flip);
      if (nt.size == 4) return make_volume<std::int32_t, std::int32_t>(g, src, swap, fortran, flip);
      break;
    case 'f':
      if (nt.size == 4) return make_volume<float, float>(g, src, swap, fortran, flip);
      if (nt.size == 8) return make_volume<double, double>(g, src, swap, fortran, flip);
      break;
  }
  fail(plist_what, "unsupported matrix dtype '" + dtype->text + "' (64-bit integers and uint32 are not read)");
}

}  // namespace vseg
