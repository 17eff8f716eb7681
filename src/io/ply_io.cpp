// PLY (Stanford polygon format).
//
// Written: "format binary_little_endian 1.0" (options.binary) or "format ascii 1.0";
//   element vertex: property double x, y, z (double-exact round trip);
//   element face:   property list uchar int vertex_indices, plus property int face_label
//                   when the mesh has face labels.
// Read: ascii, binary_little_endian and binary_big_endian 1.0; scalar property types
//   char/int8 uchar/uint8 short/int16 ushort/uint16 int/int32 uint/uint32 float/float32
//   double/float64; list properties with any integer count type. The vertex element's x, y,
//   z (any numeric type; float32 reads float-exact), the face element's "vertex_indices"
//   (or "vertex_index") list and optional int "face_label" are used; other properties and
//   elements are parsed and skipped. Polygons are fan-triangulated (v0 vi vi+1), the
//   face's label copied to each triangle. Indices are 0-based.
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "io/mesh_io_detail.hpp"

namespace vseg::meshio {

namespace {

enum class PlyType { I8, U8, I16, U16, I32, U32, F32, F64 };

bool parse_type(std::string_view s, PlyType& t) {
  if (s == "char" || s == "int8") t = PlyType::I8;
  else if (s == "uchar" || s == "uint8") t = PlyType::U8;
  else if (s == "short" || s == "int16") t = PlyType::I16;
  else if (s == "ushort" || s == "uint16") t = PlyType::U16;
  else if (s == "int" || s == "int32") t = PlyType::I32;
  else if (s == "uint" || s == "uint32") t = PlyType::U32;
  else if (s == "float" || s == "float32") t = PlyType::F32;
  else if (s == "double" || s == "float64") t = PlyType::F64;
  else return false;
  return true;
}

std::size_t type_size(PlyType t) {
  switch (t) {
    case PlyType::I8: case PlyType::U8: return 1;
    case PlyType::I16: case PlyType::U16: return 2;
    case PlyType::I32: case PlyType::U32: case PlyType::F32: return 4;
    case PlyType::F64: return 8;
  }
  return 0;
}

bool is_integer(PlyType t) { return t != PlyType::F32 && t != PlyType::F64; }

struct PlyProperty {
  std::string name;
  bool list = false;
  PlyType count_type = PlyType::U8, type = PlyType::F32;
};

struct PlyElement {
  std::string name;
  std::uint64_t count = 0;
  std::vector<PlyProperty> props;
};

enum class PlyFormat { Ascii, BinLE, BinBE };

// Value source over the body: binary (either byte order) or ASCII tokens.
class PlyBody {
 public:
  PlyBody(const std::string& path, std::string_view text, std::size_t start, std::size_t line, PlyFormat fmt)
      : path_(path), fmt_(fmt), data_(reinterpret_cast<const std::uint8_t*>(text.data())), size_(text.size()),
        pos_(start), cur_(path, text) {
    cur_.seek(start, line);
  }
  // Reads one value of type t as a double (exact for every PLY type).
  double value(PlyType t, const char* element, std::uint64_t index) {
    if (fmt_ == PlyFormat::Ascii) {
      auto tok = cur_.next_token();
      if (tok.empty()) truncated(element, index);
      double v;
      if (!TextCursor::parse_real(tok, v)) cur_.bad_number(std::string(element) + " " + std::to_string(index + 1), tok);
      return v;
    }
    std::size_t n = type_size(t);
    if (size_ - pos_ < n) truncated(element, index);
    const std::uint8_t* p = data_ + pos_;
    pos_ += n;
    bool be = fmt_ == PlyFormat::BinBE;
    switch (t) {
      case PlyType::I8: return double(std::int8_t(p[0]));
      case PlyType::U8: return double(p[0]);
      case PlyType::I16: return double(load_as<std::int16_t>(p, be));
      case PlyType::U16: return double(load_as<std::uint16_t>(p, be));
      case PlyType::I32: return double(load_as<std::int32_t>(p, be));
      case PlyType::U32: return double(load_as<std::uint32_t>(p, be));
      case PlyType::F32: return double(load_as<float>(p, be));
      case PlyType::F64: return load_as<double>(p, be);
    }
    return 0;
  }
  std::size_t remaining() const { return fmt_ == PlyFormat::Ascii ? cur_.remaining() : size_ - pos_; }
  // n items of at least `bytes` bytes each (binary) or `chars` characters (ASCII) must fit
  // in the rest of the file: refuses absurd declared counts before allocating.
  void require(std::uint64_t n, std::size_t bytes, std::size_t chars, const std::string& what) {
    std::size_t per = fmt_ == PlyFormat::Ascii ? chars : bytes;
    if (per && n > remaining() / per)
      fail(path_, "truncated file (" + std::to_string(n) + " " + what + " declared, " + std::to_string(remaining()) +
                      " bytes of data follow)");
  }
  [[noreturn]] void truncated(const char* element, std::uint64_t index) {
    fail(path_, "truncated file (data ends inside " + std::string(element) + " " + std::to_string(index + 1) + ")");
  }

 private:
  const std::string& path_;
  PlyFormat fmt_;
  const std::uint8_t* data_;
  std::size_t size_, pos_;
  TextCursor cur_;
};

}  // namespace

TriMesh read_ply(const std::string& path) {
  std::vector<std::uint8_t> bytes = read_file_bytes(path);
  std::string_view text(reinterpret_cast<const char*>(bytes.data()), bytes.size());
  TextCursor head(path, text);
  std::string_view line;
  if (!head.next_line(line) || line != "ply") fail(path, "not a PLY file (missing 'ply' magic line)");
  PlyFormat fmt = PlyFormat::Ascii;
  bool seen_format = false, seen_end = false;
  std::vector<PlyElement> elems;
  std::vector<std::string_view> tok;
  while (head.next_line(line)) {
    split_tokens(line, tok);
    if (tok.empty()) continue;
    auto bad = [&](const std::string& what) {
      fail(path, "header line " + std::to_string(head.line()) + ": " + what);
    };
    if (tok[0] == "end_header") {
      seen_end = true;
      break;
    } else if (tok[0] == "comment" || tok[0] == "obj_info") {
      continue;
    } else if (tok[0] == "format") {
      if (tok.size() != 3) bad("malformed format line");
      if (tok[1] == "ascii") fmt = PlyFormat::Ascii;
      else if (tok[1] == "binary_little_endian") fmt = PlyFormat::BinLE;
      else if (tok[1] == "binary_big_endian") fmt = PlyFormat::BinBE;
      else bad("unsupported variant: format '" + std::string(tok[1]) + "'");
      if (tok[2] != "1.0") bad("unsupported variant: PLY version " + std::string(tok[2]));
      seen_format = true;
    } else if (tok[0] == "element") {
      long long n;
      if (tok.size() != 3 || !TextCursor::parse_int(tok[2], n) || n < 0) bad("malformed element line");
      elems.push_back({std::string(tok[1]), std::uint64_t(n), {}});
    } else if (tok[0] == "property") {
      if (elems.empty()) bad("property before any element");
      PlyProperty pr;
      if (tok.size() == 5 && tok[1] == "list") {
        pr.list = true;
        if (!parse_type(tok[2], pr.count_type) || !is_integer(pr.count_type))
          bad("unsupported list count type '" + std::string(tok[2]) + "'");
        if (!parse_type(tok[3], pr.type)) bad("unsupported property type '" + std::string(tok[3]) + "'");
        pr.name = std::string(tok[4]);
      } else if (tok.size() == 3) {
        if (!parse_type(tok[1], pr.type)) bad("unsupported property type '" + std::string(tok[1]) + "'");
        pr.name = std::string(tok[2]);
      } else {
        bad("malformed property line");
      }
      elems.back().props.push_back(pr);
    } else {
      bad("unknown header keyword '" + std::string(tok[0]) + "'");
    }
  }
  if (!seen_end) fail(path, "truncated file (no end_header)");
  if (!seen_format) fail(path, "PLY header without a format line");
  std::size_t body_start = head.pos();

  TriMesh m;
  bool have_vertex = false, have_face = false;
  PlyBody body(path, text, body_start, head.line() + 1, fmt);
  for (const PlyElement& e : elems) {
    const bool is_vertex = e.name == "vertex", is_face = e.name == "face";
    int ix = -1, iy = -1, iz = -1, iind = -1, ilab = -1;
    for (int i = 0; i < int(e.props.size()); ++i) {
      const auto& pr = e.props[i];
      if (is_vertex && !pr.list) {
        if (pr.name == "x") ix = i;
        if (pr.name == "y") iy = i;
        if (pr.name == "z") iz = i;
      }
      if (is_face && pr.list && (pr.name == "vertex_indices" || pr.name == "vertex_index")) iind = i;
      if (is_face && !pr.list && pr.name == "face_label" && is_integer(pr.type)) ilab = i;
    }
    {
      // the smallest record (scalars plus list counts; 2 characters a value in ASCII) times
      // the declared count must fit in the rest of the file
      std::size_t rec = 0;
      for (const auto& pr : e.props) rec += type_size(pr.list ? pr.count_type : pr.type);
      body.require(e.count, rec, 2 * e.props.size(), "'" + e.name + "' records");
    }
    if (is_vertex) {
      if (ix < 0 || iy < 0 || iz < 0) fail(path, "PLY vertex element lacks x, y or z");
      if (e.count > 0xffffffffull) fail(path, "more than 2^32 - 1 vertices");
      m.points.resize(e.count);
      have_vertex = true;
    }
    if (is_face) {
      if (iind < 0) fail(path, "PLY face element lacks a vertex_indices list");
      if (!is_integer(e.props[iind].type)) fail(path, "unsupported variant: face vertex_indices of a floating-point type");
      m.tri.reserve(3 * e.count);
      if (ilab >= 0) m.face_label.reserve(e.count);
      have_face = true;
    }
    // Records of an element without properties take no bytes, so no size check bounds their
    // count: 'element x 51111111111111111' looped for minutes over nothing. There is nothing
    // to read in them.
    if (e.props.empty()) continue;
    const char* ename = is_vertex ? "vertex" : is_face ? "face" : "element";
    std::vector<double> list;
    for (std::uint64_t r = 0; r < e.count; ++r) {
      double xyz[3] = {0, 0, 0};
      std::int32_t label = 0;
      std::size_t face_tris = 0;  // triangles this face became
      for (int i = 0; i < int(e.props.size()); ++i) {
        const auto& pr = e.props[i];
        if (!pr.list) {
          double v = body.value(pr.type, ename, r);
          if (i == ix) xyz[0] = v;
          else if (i == iy) xyz[1] = v;
          else if (i == iz) xyz[2] = v;
          else if (i == ilab) {
            if (!(v >= -2147483648.0 && v <= 2147483647.0))
              fail(path, "face " + std::to_string(r + 1) + ": face_label does not fit 32 bits");
            label = std::int32_t(v);
          }
          continue;
        }
        double cnt = body.value(pr.count_type, ename, r);
        // An ASCII count may be any number: bounded (by the largest uint32 count type) before
        // the conversion to size_t, which would be undefined behaviour beyond 2^64.
        if (!(cnt >= 0 && cnt <= 4294967295.0) || cnt != std::floor(cnt))
          fail(path, std::string(ename) + " " + std::to_string(r + 1) + ": invalid list length");
        std::size_t n = std::size_t(cnt);
        if (n > 64) body.require(n, type_size(pr.type), 2, "list values in " + std::string(ename) + " " + std::to_string(r + 1));
        list.resize(n);
        for (std::size_t j = 0; j < n; ++j) list[j] = body.value(pr.type, ename, r);
        if (i == iind) {
          if (n < 3)
            fail(path, "face " + std::to_string(r + 1) + " has " + std::to_string(n) + " vertices (at least 3 needed)");
          std::uint32_t idx[3];
          for (std::size_t j = 0; j < n; ++j) {
            double d = list[j];
            if (d != std::floor(d)) fail(path, "face " + std::to_string(r + 1) + ": non-integer vertex index");
            if (!(d >= -1.0 && d <= 4294967296.0))  // keeps the conversion below defined
              fail(path, "face " + std::to_string(r + 1) + ": vertex index out of range (" +
                             std::to_string(m.points.size()) + " vertices)");
            std::uint32_t v = checked_index(path, (long long)d, 0, m.points.size(), "face", r + 1);
            if (j == 0) idx[0] = v;
            else if (j == 1) idx[1] = v;
            else {
              idx[2] = v;
              m.tri.insert(m.tri.end(), {idx[0], idx[1], idx[2]});
              if (ilab >= 0) m.face_label.push_back(0);  // set once the whole face is read
              ++face_tris;
              idx[1] = v;
            }
          }
        }
      }
      if (is_vertex) {
        if (!std::isfinite(xyz[0]) || !std::isfinite(xyz[1]) || !std::isfinite(xyz[2]))
          fail(path, "vertex " + std::to_string(r + 1) + ": non-finite coordinate");
        m.points.x[r] = xyz[0], m.points.y[r] = xyz[1], m.points.z[r] = xyz[2];
      }
      if (is_face && ilab >= 0) {
        // the label property may precede or follow the index list
        for (std::size_t j = 0; j < face_tris; ++j) m.face_label[m.face_label.size() - 1 - j] = label;
      }
    }
  }
  if (!have_vertex) fail(path, "PLY file without a vertex element");
  if (!have_face) fail(path, "PLY file without a face element (a point cloud, not a mesh)");
  return m;
}

void write_ply(const std::string& path, const TriMesh& m, bool binary) {
  const std::size_t nv = m.num_points(), nf = m.num_faces();
  if (nv > 0x7fffffffull) fail(path, "cannot write: PLY int indices hold at most 2^31 - 1 vertices");
  const bool labels = !m.face_label.empty();
  AtomicFile f(path);
  OutBuffer o(f);
  o.put("ply\nformat ");
  o.put(binary ? "binary_little_endian" : "ascii");
  o.put(" 1.0\ncomment written by vseg\nelement vertex ");
  o.num(std::uint64_t(nv));
  o.put("\nproperty double x\nproperty double y\nproperty double z\nelement face ");
  o.num(std::uint64_t(nf));
  o.put("\nproperty list uchar int vertex_indices\n");
  if (labels) o.put("property int face_label\n");
  o.put("end_header\n");
  if (binary) {
    std::uint8_t rec[24];
    for (std::size_t v = 0; v < nv; ++v) {
      store_as<double>(rec, m.points.x[v], false);
      store_as<double>(rec + 8, m.points.y[v], false);
      store_as<double>(rec + 16, m.points.z[v], false);
      o.raw(rec, 24);
    }
    for (std::size_t t = 0; t < nf; ++t) {
      rec[0] = 3;
      for (int j = 0; j < 3; ++j) store_as<std::int32_t>(rec + 1 + 4 * j, std::int32_t(m.tri[3 * t + j]), false);
      std::size_t n = 13;
      if (labels) store_as<std::int32_t>(rec + 13, m.face_label[t], false), n = 17;
      o.raw(rec, n);
    }
  } else {
    for (std::size_t v = 0; v < nv; ++v)
      o.num(m.points.x[v]), o.put(' '), o.num(m.points.y[v]), o.put(' '), o.num(m.points.z[v]), o.put('\n');
    for (std::size_t t = 0; t < nf; ++t) {
      o.put("3 "), o.num(m.tri[3 * t]), o.put(' '), o.num(m.tri[3 * t + 1]), o.put(' '), o.num(m.tri[3 * t + 2]);
      if (labels) o.put(' '), o.num(m.face_label[t]);
      o.put('\n');
    }
  }
  o.commit();
}

}  // namespace vseg::meshio
