// VTK writers: XML UnstructuredGrid (.vtu) and legacy (.vtk), for tets and triangles.
//
// Both carry the points as Float64 (bit-exact), cells as VTK_TETRA (10) or VTK_TRIANGLE (5)
// with the node order of the mesh (VTK's tetra convention equals ours: p3 lies on the
// positive side of p0 p1 p2 by the right-hand rule), and cell data:
//   TetMesh: "region" (Int32; MeshWriteOptions::region_name) when present, then every
//   cell_scalars field (Float64);
//   TriMesh: "face_label" (Int32) when present.
//
// .vtu (VTK XML file format, version 1.0, header_type UInt64, little endian):
//   options.binary = true  -> every DataArray in one <AppendedData encoding="raw"> block
//                             after '_': per array a UInt64 byte count, then the bytes;
//   options.compress       -> (binary only) compressor="vtkZLibDataCompressor": per array the header
//                             [#blocks, block size, size of a partial last block (0 if
//                             full), compressed size of each block] (all UInt64), then the
//                             zlib streams of the blocks, each block compressed separately;
//   options.binary = false -> format="ascii" arrays inline.
//   connectivity and offsets are Int32 (Int64 when a mesh exceeds 2^31 - 1), types UInt8.
// .vtk (legacy "# vtk DataFile Version 3.0", DATASET UNSTRUCTURED_GRID):
//   options.binary -> BINARY (big endian, int = 32-bit, double = 64-bit) else ASCII.
//   The first cell array is SCALARS (with the default lookup table), the others follow in
//   one FIELD block. Array names are encoded with %XX escapes for spaces and non-printing characters,
//   which VTK's legacy reader decodes. The legacy format counts cells with 32-bit ints,
//   so meshes whose CELLS size exceeds 2^31 - 1 must use .vtu.
#include <algorithm>
#include <cstdint>
#include <string>
#include <vector>

#include "io/gzip.hpp"
#include "io/mesh_io_detail.hpp"

namespace vseg::meshio {

namespace {

// One cell data array: Int32 (ints != nullptr) or Float64 (reals != nullptr), #cells values.
struct CellArray {
  std::string name;
  const std::vector<std::int32_t>* ints = nullptr;
  const std::vector<double>* reals = nullptr;
};

struct CellSet {
  const Points* points;
  const std::vector<std::uint32_t>* conn;
  int k;              // nodes per cell
  std::uint8_t type;  // VTK cell type
  std::vector<CellArray> arrays;
  std::size_t num_cells() const { return conn->size() / std::size_t(k); }
};

CellSet cell_set(const TriMesh& m) {
  CellSet s{&m.points, &m.tri, 3, 5, {}};
  if (!m.face_label.empty()) s.arrays.push_back({"face_label", &m.face_label, nullptr});
  return s;
}

CellSet cell_set(const TetMesh& m, const std::string& region_name) {
  CellSet s{&m.points, &m.tet, 4, 10, {}};
  if (!m.region.empty()) s.arrays.push_back({region_name, &m.region, nullptr});
  for (const auto& f : m.cell_scalars) s.arrays.push_back({f.name, nullptr, &f.values});
  return s;
}

std::string xml_escape(const std::string& s) {
  std::string r;
  for (char c : s) {
    switch (c) {
      case '&': r += "&amp;"; break;
      case '<': r += "&lt;"; break;
      case '>': r += "&gt;"; break;
      case '"': r += "&quot;"; break;
      case '\'': r += "&apos;"; break;
      default: r += c;
    }
  }
  return r;
}

// ---------------------------------------------------------------------------------------
// VTU
// ---------------------------------------------------------------------------------------

// Raw little-endian bytes of one DataArray.
struct RawArray {
  std::string xml_head;  // '<DataArray type=... Name=...' without format/offset
  std::vector<std::uint8_t> bytes;
};

template <class T>
void append_le(std::vector<std::uint8_t>& out, T v) {
  std::size_t o = out.size();
  out.resize(o + sizeof(T));
  store_as<T>(out.data() + o, v, false);
}

std::vector<RawArray> vtu_arrays(const CellSet& s) {
  const Points& p = *s.points;
  const std::size_t nv = p.size(), nc = s.num_cells();
  std::vector<RawArray> a;
  {
    RawArray r{R"(<DataArray type="Float64" Name="Points" NumberOfComponents="3")", {}};
    r.bytes.resize(nv * 24);
    for (std::size_t v = 0; v < nv; ++v) {
      store_as<double>(&r.bytes[24 * v], p.x[v], false);
      store_as<double>(&r.bytes[24 * v + 8], p.y[v], false);
      store_as<double>(&r.bytes[24 * v + 16], p.z[v], false);
    }
    a.push_back(std::move(r));
  }
  // Int32 connectivity and offsets whenever they fit (VTK converts them to vtkIdType on
  // reading); Int64 beyond 2^31 - 1.
  const bool i64 = s.conn->size() > 0x7fffffffull || nv > 0x7fffffffull;
  {
    RawArray r{i64 ? R"(<DataArray type="Int64" Name="connectivity")" : R"(<DataArray type="Int32" Name="connectivity")",
               {}};
    const std::size_t w = i64 ? 8 : 4;
    r.bytes.resize(s.conn->size() * w);
    for (std::size_t i = 0; i < s.conn->size(); ++i) {
      if (i64) store_as<std::int64_t>(&r.bytes[w * i], (*s.conn)[i], false);
      else store_as<std::int32_t>(&r.bytes[w * i], std::int32_t((*s.conn)[i]), false);
    }
    a.push_back(std::move(r));
  }
  {
    RawArray r{i64 ? R"(<DataArray type="Int64" Name="offsets")" : R"(<DataArray type="Int32" Name="offsets")", {}};
    const std::size_t w = i64 ? 8 : 4;
    r.bytes.resize(nc * w);
    for (std::size_t c = 0; c < nc; ++c) {
      std::int64_t off = std::int64_t(s.k) * std::int64_t(c + 1);
      if (i64) store_as<std::int64_t>(&r.bytes[w * c], off, false);
      else store_as<std::int32_t>(&r.bytes[w * c], std::int32_t(off), false);
    }
    a.push_back(std::move(r));
  }
  {
    RawArray r{R"(<DataArray type="UInt8" Name="types")", {}};
    r.bytes.assign(nc, s.type);
    a.push_back(std::move(r));
  }
  for (const auto& ca : s.arrays) {
    RawArray r;
    if (ca.ints) {
      r.xml_head = "<DataArray type=\"Int32\" Name=\"" + xml_escape(ca.name) + "\"";
      r.bytes.reserve(nc * 4);
      for (std::int32_t v : *ca.ints) append_le(r.bytes, v);
    } else {
      r.xml_head = "<DataArray type=\"Float64\" Name=\"" + xml_escape(ca.name) + "\"";
      r.bytes.reserve(nc * 8);
      for (double v : *ca.reals) append_le(r.bytes, v);
    }
    a.push_back(std::move(r));
  }
  return a;
}

// The zlib appended-data encoding of one array: header [#blocks, block size, partial last
// block size, compressed sizes] (UInt64) followed by the blocks' zlib streams.
// Level 1: on our Float64 point arrays it is much faster than level 6 for a slightly larger
// output (figures: paper/measurements_from_code_comments.md).
std::vector<std::uint8_t> encode_zlib_blocks(const std::vector<std::uint8_t>& raw) {
  std::vector<std::uint8_t> out;
  constexpr std::size_t kBlock = std::size_t(1) << 16;
  const std::size_t nb = (raw.size() + kBlock - 1) / kBlock;
  std::vector<std::vector<std::uint8_t>> blocks(nb);
#pragma omp parallel for schedule(dynamic, 4) if (nb > 8)
  for (std::ptrdiff_t b = 0; b < std::ptrdiff_t(nb); ++b) {
    std::size_t beg = std::size_t(b) * kBlock, len = std::min(kBlock, raw.size() - beg);
    blocks[b] = zlib_compress(raw.data() + beg, len, 1);
  }
  append_le<std::uint64_t>(out, nb);
  append_le<std::uint64_t>(out, kBlock);
  append_le<std::uint64_t>(out, raw.size() % kBlock);
  for (const auto& b : blocks) append_le<std::uint64_t>(out, b.size());
  for (const auto& b : blocks) out.insert(out.end(), b.begin(), b.end());
  return out;
}

// ASCII body of array `index` (0 points, 1 connectivity, 2 offsets, 3 types, 4+ cell data),
// `per` values a line.
void write_ascii_values(OutBuffer& o, std::size_t index, const CellSet& s) {
  const std::size_t nc = s.num_cells();
  if (index == 0) {
    const Points& p = *s.points;
    for (std::size_t v = 0; v < p.size(); ++v)
      o.num(p.x[v]), o.put(' '), o.num(p.y[v]), o.put(' '), o.num(p.z[v]), o.put('\n');
    return;
  }
  std::size_t n = index == 1 ? s.conn->size() : nc;
  std::size_t per = index == 1 ? std::size_t(s.k) : index == 3 ? 16 : 8;
  for (std::size_t i = 0; i < n; ++i) {
    if (index == 1) o.num((*s.conn)[i]);
    else if (index == 2) o.num(std::uint64_t(s.k) * (i + 1));
    else if (index == 3) o.num(std::uint32_t(s.type));
    else if (s.arrays[index - 4].ints) o.num((*s.arrays[index - 4].ints)[i]);
    else o.num((*s.arrays[index - 4].reals)[i]);
    o.put((i + 1) % per == 0 || i + 1 == n ? '\n' : ' ');
  }
}

void write_vtu_cells(const std::string& path, const CellSet& s, const MeshWriteOptions& opt) {
  const bool binary = opt.binary, compress = opt.binary && opt.compress;
  std::vector<RawArray> arrays = vtu_arrays(s);
  // compressed arrays are encoded first (their sizes give the offsets); raw ones are
  // written straight from `arrays` after their UInt64 byte count
  std::vector<std::vector<std::uint8_t>> enc(arrays.size());
  std::vector<std::uint64_t> offset;
  if (binary) {
    std::uint64_t off = 0;
    for (std::size_t i = 0; i < arrays.size(); ++i) {
      offset.push_back(off);
      if (compress) {
        enc[i] = encode_zlib_blocks(arrays[i].bytes);
        std::vector<std::uint8_t>().swap(arrays[i].bytes);  // raw no longer needed
        off += enc[i].size();
      } else {
        off += 8 + arrays[i].bytes.size();
      }
    }
  }
  AtomicFile f(path);
  OutBuffer o(f);
  o.put("<?xml version=\"1.0\"?>\n");
  o.put("<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\"");
  if (compress) o.put(" compressor=\"vtkZLibDataCompressor\"");
  o.put(">\n  <UnstructuredGrid>\n    <Piece NumberOfPoints=\"");
  o.num(std::uint64_t(s.points->size()));
  o.put("\" NumberOfCells=\"");
  o.num(std::uint64_t(s.num_cells()));
  o.put("\">\n");
  auto array_tag = [&](std::size_t i) {
    o.put("        ");
    o.put(arrays[i].xml_head);
    if (binary) {
      o.put(" format=\"appended\" offset=\"");
      o.num(offset[i]);
      o.put("\"/>\n");
    } else {
      o.put(" format=\"ascii\">\n");
      write_ascii_values(o, i, s);
      o.put("        </DataArray>\n");
    }
  };
  o.put("      <Points>\n");
  array_tag(0);
  o.put("      </Points>\n      <Cells>\n");
  array_tag(1);
  array_tag(2);
  array_tag(3);
  o.put("      </Cells>\n");
  if (!s.arrays.empty()) {
    o.put("      <CellData Scalars=\"");
    o.put(xml_escape(s.arrays[0].name));
    o.put("\">\n");
    for (std::size_t i = 4; i < arrays.size(); ++i) array_tag(i);
    o.put("      </CellData>\n");
  }
  o.put("    </Piece>\n  </UnstructuredGrid>\n");
  if (binary) {
    o.put("  <AppendedData encoding=\"raw\">\n   _");
    for (std::size_t i = 0; i < arrays.size(); ++i) {
      if (compress) {
        o.raw(enc[i].data(), enc[i].size());
      } else {
        std::uint8_t n8[8];
        store_as<std::uint64_t>(n8, arrays[i].bytes.size(), false);
        o.raw(n8, 8);
        o.raw(arrays[i].bytes.data(), arrays[i].bytes.size());
      }
    }
    o.put("\n  </AppendedData>\n");
  }
  o.put("</VTKFile>\n");
  o.commit();
}

// ---------------------------------------------------------------------------------------
// legacy VTK
// ---------------------------------------------------------------------------------------

std::string vtk_legacy_name(const std::string& s) {
  static const char* hex = "0123456789ABCDEF";
  std::string r;
  for (unsigned char c : s) {
    if (c <= ' ' || c > '~' || c == '%') {
      r += '%';
      r += hex[c >> 4];
      r += hex[c & 15];
    } else {
      r += char(c);
    }
  }
  return r.empty() ? std::string("unnamed") : r;
}

void write_vtk_cells(const std::string& path, const CellSet& s, const MeshWriteOptions& opt, const char* title) {
  const bool bin = opt.binary;
  const Points& p = *s.points;
  const std::size_t nv = p.size(), nc = s.num_cells();
  const std::uint64_t cells_size = std::uint64_t(nc) * std::uint64_t(s.k + 1);
  if (cells_size > 0x7fffffffull || nv > 0x7fffffffull)
    fail(path, "cannot write: legacy VTK counts with 32-bit ints; " + std::to_string(nc) +
                   " cells are too many (use .vtu)");
  AtomicFile f(path);
  OutBuffer o(f);
  o.put("# vtk DataFile Version 3.0\n");
  o.put(title);
  o.put(bin ? "\nBINARY\n" : "\nASCII\n");
  o.put("DATASET UNSTRUCTURED_GRID\nPOINTS ");
  o.num(std::uint64_t(nv));
  o.put(" double\n");
  std::uint8_t b[8];
  if (bin) {
    for (std::size_t v = 0; v < nv; ++v) {
      store_as<double>(b, p.x[v], true), o.raw(b, 8);
      store_as<double>(b, p.y[v], true), o.raw(b, 8);
      store_as<double>(b, p.z[v], true), o.raw(b, 8);
    }
    o.put('\n');
  } else {
    for (std::size_t v = 0; v < nv; ++v) o.num(p.x[v]), o.put(' '), o.num(p.y[v]), o.put(' '), o.num(p.z[v]), o.put('\n');
  }
  o.put("CELLS ");
  o.num(std::uint64_t(nc));
  o.put(' ');
  o.num(cells_size);
  o.put('\n');
  for (std::size_t c = 0; c < nc; ++c) {
    const std::uint32_t* q = s.conn->data() + std::size_t(s.k) * c;
    if (bin) {
      store_as<std::int32_t>(b, s.k, true), o.raw(b, 4);
      for (int j = 0; j < s.k; ++j) store_as<std::int32_t>(b, std::int32_t(q[j]), true), o.raw(b, 4);
    } else {
      o.num(std::int32_t(s.k));
      for (int j = 0; j < s.k; ++j) o.put(' '), o.num(q[j]);
      o.put('\n');
    }
  }
  if (bin) o.put('\n');
  o.put("CELL_TYPES ");
  o.num(std::uint64_t(nc));
  o.put('\n');
  for (std::size_t c = 0; c < nc; ++c) {
    if (bin) store_as<std::int32_t>(b, s.type, true), o.raw(b, 4);
    else o.num(std::uint32_t(s.type)), o.put('\n');
  }
  if (bin) o.put('\n');
  if (!s.arrays.empty()) {
    o.put("CELL_DATA ");
    o.num(std::uint64_t(nc));
    o.put('\n');
    // The first array is the active SCALARS; the others go in a FIELD block, which VTK's
    // legacy reader always loads (a second SCALARS is only read with ReadAllScalars on).
    for (std::size_t a = 0; a < s.arrays.size(); ++a) {
      const CellArray& ca = s.arrays[a];
      if (a == 0) {
        o.put("SCALARS ");
        o.put(vtk_legacy_name(ca.name));
        o.put(ca.ints ? " int 1\nLOOKUP_TABLE default\n" : " double 1\nLOOKUP_TABLE default\n");
      } else {
        if (a == 1) {
          o.put("FIELD FieldData ");
          o.num(std::uint64_t(s.arrays.size() - 1));
          o.put('\n');
        }
        o.put(vtk_legacy_name(ca.name));
        o.put(" 1 ");
        o.num(std::uint64_t(nc));
        o.put(ca.ints ? " int\n" : " double\n");
      }
      for (std::size_t c = 0; c < nc; ++c) {
        if (bin) {
          if (ca.ints) store_as<std::int32_t>(b, (*ca.ints)[c], true), o.raw(b, 4);
          else store_as<double>(b, (*ca.reals)[c], true), o.raw(b, 8);
        } else {
          if (ca.ints) o.num((*ca.ints)[c]);
          else o.num((*ca.reals)[c]);
          o.put('\n');
        }
      }
      if (bin) o.put('\n');
    }
  }
  o.commit();
}

}  // namespace

void write_vtu(const std::string& path, const TriMesh& mesh, const MeshWriteOptions& opt) {
  write_vtu_cells(path, cell_set(mesh), opt);
}
void write_vtu(const std::string& path, const TetMesh& mesh, const MeshWriteOptions& opt) {
  write_vtu_cells(path, cell_set(mesh, opt.region_name), opt);
}
void write_vtk_legacy(const std::string& path, const TriMesh& mesh, const MeshWriteOptions& opt) {
  write_vtk_cells(path, cell_set(mesh), opt, "vseg triangle mesh");
}
void write_vtk_legacy(const std::string& path, const TetMesh& mesh, const MeshWriteOptions& opt) {
  write_vtk_cells(path, cell_set(mesh, opt.region_name), opt, "vseg tet mesh");
}

}  // namespace vseg::meshio
