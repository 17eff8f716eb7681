// Writes the seed corpora of the fuzz harnesses: make_fuzz_corpus OUTDIR creates
// OUTDIR/<reader>/seed_<name> for every harness (tests/fuzz/fuzz_<reader>.cpp).
//
// Seeds are small valid files, made with the project's own writers from a phantom (a
// rasterised sphere on a tiny oblique grid, a two-tet mesh and its boundary) wherever vseg
// writes the format; formats vseg only reads (NRRD, DICOM, .inv3, DIMACS, ...) get a few
// lines of hand encoding here, following the layouts the readers' headers document. Small
// on purpose: a fuzzer mutates a 200-byte file far faster than a 200 KB one, and the
// committed corpus stays a few KB per reader.
#include <unistd.h>

#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "core/error.hpp"
#include "core/mesh.hpp"
#include "io/gzip.hpp"
#include "io/inrimage.hpp"
#include "io/json.hpp"
#include "io/mesh_io.hpp"
#include "io/metaimage.hpp"
#include "io/nifti.hpp"
#include "io/raw_json.hpp"
#include "mesh/params.hpp"
#include "volume/phantom_solids.hpp"
#include "../tar_writer.hpp"

namespace fs = std::filesystem;
using namespace vseg;

namespace {

using Bytes = std::vector<std::uint8_t>;

fs::path g_out;

Bytes bytes_of(const std::string& s) { return Bytes(s.begin(), s.end()); }

Bytes read_all(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  return Bytes(std::istreambuf_iterator<char>(f), {});
}

void seed(const std::string& reader, const std::string& name, const Bytes& b) {
  fs::path d = g_out / reader;
  fs::create_directories(d);
  std::ofstream f(d / ("seed_" + name), std::ios::binary | std::ios::trunc);
  f.write(reinterpret_cast<const char*>(b.data()), std::streamsize(b.size()));
  if (!f) fail((d / name).string(), "cannot write");
}
void seed(const std::string& reader, const std::string& name, const std::string& text) {
  seed(reader, name, bytes_of(text));
}

// The scratch folder of the writers (removed at the end).
std::string via_writer_dir() {
  return (fs::temp_directory_path() / ("vseg_make_corpus_" + std::to_string(::getpid()))).string();
}

// Writes with a project writer into the scratch folder and returns the bytes of `file`.
template <class Write>
Bytes via_writer(const std::string& file, Write&& write) {
  fs::path p = fs::path(via_writer_dir()) / file;
  fs::create_directories(p.parent_path());
  write(p.string());
  return read_all(p);
}

// A 5 x 4 x 3 sphere phantom on an oblique grid (rotated about z, shifted origin), so
// every geometry field of a header carries a non-trivial value.
Volume<float> phantom() {
  Grid g;
  g.dims = {5, 4, 3};
  g.spacing = {0.75, 1.0, 2.5};
  g.origin = {-10.5, 3.25, 7.0};
  const double c = 0.8, s = 0.6;
  g.direction = Mat3::identity();
  g.direction(0, 0) = c, g.direction(0, 1) = -s;
  g.direction(1, 0) = s, g.direction(1, 1) = c;
  RasterOptions o;
  o.supersample = 2;
  o.inside = 200;
  o.outside = -50;
  return rasterize_solid(default_solid(SolidKind::sphere, g), g, o);
}

std::vector<std::pair<std::string, AnyVolume>> phantom_volumes() {
  Volume<float> f = phantom();
  return {{"f32", AnyVolume(f)},
          {"i16", AnyVolume(convert_volume<std::int16_t>(AnyVolume(f)))},
          {"u8", AnyVolume(convert_volume<std::uint8_t>(AnyVolume(f)))}};
}

// Two positively oriented tets sharing a face, with regions; and the boundary of one tet.
TetMesh two_tets() {
  TetMesh m;
  m.points.push_back({0, 0, 0});
  m.points.push_back({1, 0, 0});
  m.points.push_back({0, 1, 0});
  m.points.push_back({0, 0, 1});
  m.points.push_back({1, 1, 1});
  m.tet = {0, 1, 2, 3, 1, 2, 3, 4};  // both det(p1 - p0, p2 - p0, p3 - p0) > 0
  m.region = {1, 2};
  return m;
}
TriMesh tet_surface() {
  TriMesh m;
  const Points p = two_tets().points;
  for (std::size_t i = 0; i < 4; ++i) m.points.push_back({p.x[i], p.y[i], p.z[i]});  // the first tet's corners
  m.tri = {0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3};
  m.face_label = {1, 1, 2, 2};
  return m;
}

// ---- hand encoders for the formats vseg does not write ----------------------------------

// NRRD attached: header lines, blank line, data.
void nrrd_seeds() {
  Volume<float> f = phantom();
  Volume<std::int16_t> v = convert_volume<std::int16_t>(AnyVolume(f));
  const std::string head =
      "NRRD0004\n# a comment\ntype: short\ndimension: 3\nspace: left-posterior-superior\n"
      "sizes: 5 4 3\nspace directions: (0.6,0.45,0) (-0.6,0.8,0) (0,0,2.5)\n"
      "space origin: (-10.5,3.25,7)\nkinds: domain domain domain\nendian: little\n";
  Bytes raw = encode_voxels(AnyVolume(v), false);
  Bytes b = bytes_of(head + "encoding: raw\n\n");
  b.insert(b.end(), raw.begin(), raw.end());
  seed("nrrd", "raw_lps.nrrd", b);
  Bytes z = gzip(raw.data(), raw.size());
  b = bytes_of(head + "encoding: gzip\nkey:=value\n\n");
  b.insert(b.end(), z.begin(), z.end());
  seed("nrrd", "gzip.nrrd", b);
  std::string text = "NRRD0005\ntype: uchar\ndimension: 2\nsizes: 3 2\nspacings: 0.5 2\n"
                     "space: right-anterior-superior\nencoding: ascii\n\n1 2 3\n4 5 6\n";
  seed("nrrd", "ascii_2d.nrrd", text);
}

using testing::tar_add;  // tests/tar_writer.hpp
using testing::tar_end;
std::string text_of(const Bytes& b) { return std::string(b.begin(), b.end()); }

std::string inv3_plist(const std::string& dtype, int nz, int ny, int nx, const std::string& orientation) {
  return "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<!DOCTYPE plist PUBLIC \"-//Apple//DTD PLIST 1.0//EN\" "
         "\"http://www.apple.com/DTDs/PropertyList-1.0.dtd\">\n<plist version=\"1.0\">\n<dict>\n"
         "<key>format_version</key><integer>1</integer>\n<key>matrix</key><dict>\n"
         "<key>dtype</key><string>" + dtype + "</string>\n<key>filename</key><string>matrix.dat</string>\n"
         "<key>shape</key><array><integer>" + std::to_string(nz) + "</integer><integer>" + std::to_string(ny) +
         "</integer><integer>" + std::to_string(nx) + "</integer></array>\n</dict>\n"
         "<key>modality</key><string>CT &amp; &#233;</string>\n<key>orientation</key>" + orientation + "\n"
         "<key>spacing</key><array><real>0.5</real><real>0.5</real><real>1.25</real></array>\n"
         "<key>surfaces</key><dict/>\n<key>flag</key><true/>\n<!-- a comment -->\n</dict>\n</plist>\n";
}

void inv3_seeds() {
  Bytes voxels(2 * 3 * 4 * 2);
  for (std::size_t i = 0; i < voxels.size(); i += 2) voxels[i] = std::uint8_t(i * 7);
  const std::string axial = inv3_plist("int16", 2, 3, 4, "<string>AXIAL</string>");
  Bytes t;
  testing::tar_header(t, "proj", 0, '5');  // a directory entry
  tar_add(t, "proj/main.plist", axial);
  tar_add(t, "proj/matrix.dat", text_of(voxels));
  tar_end(t);
  seed("inv3", "axial.inv3", gzip(t.data(), t.size()));
  seed("inv3", "axial_plain.inv3", t);
  seed("tar", "inv3.tar", t);
  seed("plist", "axial.plist", axial);

  // matrix.dat with a .npy 1.0 header (uint8, C order), sagittal.
  std::string dict = "{'descr': '|u1', 'fortran_order': False, 'shape': (2, 3, 4), }";
  std::string npy = std::string("\x93NUMPY\x01\x00", 8);
  std::size_t hlen = dict.size() + 1;
  hlen += (64 - (10 + hlen) % 64) % 64;
  dict.resize(hlen - 1, ' ');
  dict += '\n';
  npy += char(hlen & 0xff);
  npy += char(hlen >> 8);
  npy += dict;
  Bytes m = bytes_of(npy);
  for (int i = 0; i < 24; ++i) m.push_back(std::uint8_t(i * 9));
  const std::string sag = inv3_plist("uint8", 2, 3, 4, "<integer>3</integer>");
  Bytes t2;
  tar_add(t2, "p/main.plist", sag);
  tar_add(t2, "p/matrix.dat", text_of(m));
  tar_end(t2);
  seed("inv3", "sagittal_npy.inv3", gzip(t2.data(), t2.size()));
  seed("tar", "npy.tar", t2);
  seed("plist", "sagittal.plist", sag);
  seed("plist", "values.plist",
       "<plist><array><string/><integer>-7</integer><real>1e-3</real><false/><date>2020-01-01T00:00:00Z</date>"
       "<data>AAEC</data><dict><key>k&lt;</key><string>&#x41;&quot;</string></dict></array></plist>");
}

// DICOM: little-endian elements, explicit or implicit VR (PS3.5 §7.1).
struct Dcm {
  bool explicit_vr = true;
  Bytes b;
  void u16(unsigned v) { b.push_back(std::uint8_t(v)), b.push_back(std::uint8_t(v >> 8)); }
  void u32(unsigned v) { u16(v & 0xffff), u16(v >> 16); }
  void head(unsigned g, unsigned e, const char* vr, unsigned len) {
    u16(g), u16(e);
    const bool long_form = !std::strcmp(vr, "OB") || !std::strcmp(vr, "OW") || !std::strcmp(vr, "SQ") ||
                           !std::strcmp(vr, "UN");
    if (explicit_vr && g != 0xFFFE) {
      b.push_back(std::uint8_t(vr[0])), b.push_back(std::uint8_t(vr[1]));
      if (long_form) u16(0), u32(len);
      else u16(len);
    } else {
      u32(len);
    }
  }
  void str(unsigned g, unsigned e, const char* vr, std::string v) {
    if (v.size() % 2) v += !std::strcmp(vr, "UI") ? '\0' : ' ';
    head(g, e, vr, unsigned(v.size()));
    b.insert(b.end(), v.begin(), v.end());
  }
  void us(unsigned g, unsigned e, unsigned v) { head(g, e, "US", 2), u16(v); }
};

Bytes dicom_file(bool explicit_vr, bool part10, int instance, double z) {
  const char* ts = explicit_vr ? "1.2.840.10008.1.2.1" : "1.2.840.10008.1.2";
  Bytes out;
  if (part10) {
    out.assign(128, 0);
    for (char c : std::string("DICM")) out.push_back(std::uint8_t(c));
    Dcm body;
    body.str(0x0002, 0x0002, "UI", "1.2.840.10008.5.1.4.1.1.2");
    body.str(0x0002, 0x0010, "UI", ts);
    Dcm meta;
    meta.head(0x0002, 0x0000, "UL", 4);
    meta.u32(unsigned(body.b.size()));
    out.insert(out.end(), meta.b.begin(), meta.b.end());
    out.insert(out.end(), body.b.begin(), body.b.end());
  }
  Dcm d;
  d.explicit_vr = explicit_vr;
  d.str(0x0008, 0x0016, "UI", "1.2.840.10008.5.1.4.1.1.2");
  d.str(0x0008, 0x0060, "CS", "CT");
  // A sequence of undefined length holding one item with a decoy Rows.
  d.head(0x0008, 0x1140, "SQ", 0xFFFFFFFF);
  d.head(0xFFFE, 0xE000, "", 0xFFFFFFFF);
  d.us(0x0028, 0x0010, 99);
  d.head(0xFFFE, 0xE00D, "", 0);
  d.head(0xFFFE, 0xE0DD, "", 0);
  d.str(0x0018, 0x0050, "DS", "2.5");
  d.str(0x0020, 0x000E, "UI", "1.2.3.4");
  d.str(0x0020, 0x0013, "IS", std::to_string(instance));
  d.str(0x0020, 0x0032, "DS", "-10.5\\3.25\\" + std::to_string(z));
  d.str(0x0020, 0x0037, "DS", "0.8\\0.6\\0\\-0.6\\0.8\\0");
  d.us(0x0028, 0x0002, 1);
  d.us(0x0028, 0x0010, 3);
  d.us(0x0028, 0x0011, 4);
  d.str(0x0028, 0x0030, "DS", "1\\0.75");
  d.us(0x0028, 0x0100, 16);
  d.us(0x0028, 0x0101, 12);
  d.us(0x0028, 0x0103, 1);
  d.str(0x0028, 0x1052, "DS", "-1024");
  d.str(0x0028, 0x1053, "DS", "1");
  d.head(0x7FE0, 0x0010, "OW", 3 * 4 * 2);
  for (int i = 0; i < 12; ++i) d.u16(unsigned(i * 300) & 0x0fff);
  out.insert(out.end(), d.b.begin(), d.b.end());
  return out;
}

void dicom_seeds() {
  for (const char* r : {"dicom", "dicom_dir"}) {
    seed(r, "explicit_part10.dcm", dicom_file(true, true, 1, 7));
    seed(r, "implicit_part10.dcm", dicom_file(false, true, 2, 9.5));
    seed(r, "implicit_bare.dcm", dicom_file(false, false, 3, 12));
  }
}

void volume_seeds() {
  for (const auto& named : phantom_volumes()) {
    const std::string& name = named.first;  // (clang 14 lambdas cannot capture bindings)
    const AnyVolume& v = named.second;
    seed("nifti", name + ".nii", via_writer("v.nii", [&](const std::string& p) { write_nifti(p, v); }));
    seed("metaimage", name + ".mha", via_writer("v.mha", [&](const std::string& p) { write_metaimage(p, v); }));
    seed("inrimage", name + ".inr", via_writer("v.inr", [&](const std::string& p) { write_inrimage(p, v); }));
    // The raw + JSON harness reads "sidecar NUL voxels" (fuzz_raw_json.cpp).
    Bytes pair = via_writer("x.json", [&](const std::string& p) { write_raw_json(p, v, name == "i16"); });
    pair.push_back(0);
    Bytes raw = read_all(fs::path(via_writer_dir()) / "x.raw");
    pair.insert(pair.end(), raw.begin(), raw.end());
    seed("raw_json", name, pair);
  }
  AnyVolume f = phantom_volumes()[0].second;
  seed("nifti", "f32.nii.gz", via_writer("v.nii.gz", [&](const std::string& p) { write_nifti(p, f); }));
  NiftiWriteOptions plain;
  plain.exact_geometry_extension = false;
  seed("nifti", "f32_noext.nii", via_writer("w.nii", [&](const std::string& p) { write_nifti(p, f, plain); }));
  seed("inrimage", "f32.inr.gz", via_writer("v.inr.gz", [&](const std::string& p) { write_inrimage(p, f); }));
  MetaImageWriteOptions z;
  z.compress = true;
  seed("metaimage", "f32_zlib.mha", via_writer("z.mha", [&](const std::string& p) { write_metaimage(p, f, z); }));
  Bytes raw = encode_voxels(f);
  seed("gzip", "voxels.gz", gzip(raw.data(), raw.size()));
  seed("gzip", "voxels.zlib", zlib_compress(raw.data(), raw.size()));
  Bytes two = gzip(raw.data(), 16);
  Bytes second = gzip(raw.data() + 16, 16);
  two.insert(two.end(), second.begin(), second.end());
  seed("gzip", "two_members.gz", two);
}

void mesh_seeds() {
  const TriMesh s = tet_surface();
  const TetMesh t = two_tets();
  MeshWriteOptions bin, ascii;
  ascii.binary = false;
  auto tri = [&](const std::string& reader, const std::string& file, const MeshWriteOptions& o) {
    seed(reader, file, via_writer(file, [&](const std::string& p) { write_tri_mesh(p, s, o); }));
  };
  tri("stl", "binary.stl", bin);
  tri("stl", "ascii.stl", ascii);
  tri("ply", "binary.ply", bin);
  tri("ply", "ascii.ply", ascii);
  tri("obj", "tri.obj", bin);
  tri("off", "tri.off", bin);
  tri("medit", "tri.mesh", bin);
  seed("medit", "tet.mesh", via_writer("tet.mesh", [&](const std::string& p) { write_tet_mesh(p, t); }));
  for (int version : {22, 41}) {
    MeshWriteOptions o;
    o.msh_version = version;
    const std::string v = std::to_string(version);
    seed("gmsh", "tri" + v + ".msh", via_writer("tri" + v + ".msh", [&](const std::string& p) { write_tri_mesh(p, s, o); }));
    seed("gmsh", "tet" + v + ".msh", via_writer("tet" + v + ".msh", [&](const std::string& p) { write_tet_mesh(p, t, o); }));
  }
  seed("obj", "quads.obj", "# quad and negative indices\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvn 0 0 1\n"
                           "vt 0 0\nf 1/1/1 2//1 3 4\nf -4 -2 -1\n");
  seed("off", "color.off", "OFF\n# c\n4 2 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n3 0 1 2 255 0 0\n4 0 2 3 1\n");
  seed("xyz", "points.xyz", via_writer("p.xyz", [&](const std::string& p) { write_points_xyz(p, t.points); }));
  seed("xyz", "comments.xyz", "# x y z\n1 2 3\n\t-1.5e3 +2 0.25  # extra\n\n4 5 6 7\r\n");
}

void text_seeds() {
  seed("dimacs", "small.max", "c a small graph\np max 4 5\nn 1 s\nn 4 t\na 1 2 3\na 1 3 2\na 2 3 1\na 2 4 2\na 3 4 3.5\n");
  seed("dimacs", "st_arc.max", "p max 3 3\nn 3 t\nn 1 s\na 1 3 4\na 3 1 1\na 2 2 0\n");
  seed("gmm_samples", "two_cols.txt", "# x y\n1 2\n1.5, 2.5\n-3e2\t4 # c\n\n0.25 0.75\n");
  seed("gmm_samples", "one_col.txt", "1\n2\n3\n10\n11\n12\n");
  seed("json_config", "defaults.json", MeshParams{}.to_json().dump(2));
  seed("json_config", "values.json",
       "{\"iterations\": 3, \"a\": [1, -2.5e3, true, false, null, \"\\u00e9\\ud83d\\ude00\\n\"], \"o\": {}}");
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: make_fuzz_corpus OUTDIR\n");
    return 2;
  }
  g_out = argv[1];
  try {
    volume_seeds();
    nrrd_seeds();
    inv3_seeds();
    dicom_seeds();
    mesh_seeds();
    text_seeds();
  } catch (const Error& e) {
    std::fprintf(stderr, "make_fuzz_corpus: %s\n", e.what());
    return 2;
  }
  fs::remove_all(via_writer_dir());
  return 0;
}
