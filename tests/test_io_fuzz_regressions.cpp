// Regression tests for what the fuzz harnesses (tests/fuzz) found in the readers: each input
// that crashed, leaked, hung or exhausted memory, fed to the reader again, which must now
// refuse it with one clean vseg::Error naming the file and the problem. Small inputs are
// inline; larger ones live in tests/fuzz/regressions/<reader>/ (the fuzzer's crash files).
#include <unistd.h>

#include <doctest/doctest.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include "error_of.hpp"
#include "cluster/dimacs.hpp"
#include "core/error.hpp"
#include "core/file_util.hpp"
#include "io/dicom.hpp"
#include "io/dicom_parse.hpp"
#include "io/gzip.hpp"
#include "io/inrimage.hpp"
#include "io/json.hpp"
#include "io/mesh_io.hpp"
#include "io/metaimage.hpp"
#include "io/nifti.hpp"
#include "io/nrrd.hpp"
#include "io/plist.hpp"
#include "io/raw_json.hpp"
#include "io/tar.hpp"
#include "mesh/params.hpp"
#include "volume/volume.hpp"

using namespace vseg;
namespace fs = std::filesystem;

namespace {

using testing::error_of;

bool starts_with(const std::string& s, std::string_view prefix) { return s.rfind(prefix, 0) == 0; }

// A file of the given bytes in this test's own scratch folder.
std::string scratch_file(const std::string& name, std::string_view bytes) {
  fs::path d = fs::temp_directory_path() / ("vseg_test_io_fuzz_" + std::to_string(::getpid()));
  fs::create_directories(d);
  fs::path p = d / name;
  std::ofstream(p, std::ios::binary).write(bytes.data(), std::streamsize(bytes.size()));
  return p.string();
}

struct ScratchCleanup {
  ~ScratchCleanup() {
    std::error_code ec;
    fs::remove_all(fs::temp_directory_path() / ("vseg_test_io_fuzz_" + std::to_string(::getpid())), ec);
  }
} cleanup;

// The reader each harness calls, by the name of its folder under tests/fuzz/regressions/,
// given the crash file's path and bytes (the same call as tests/fuzz/fuzz_<reader>.cpp).
using Replay = std::function<void(const std::string& path, const std::string& bytes)>;
const std::uint8_t* u8(const std::string& b) { return reinterpret_cast<const std::uint8_t*>(b.data()); }
std::string as_file(const std::string& name, const std::string& bytes) { return scratch_file(name, bytes); }
const std::map<std::string, Replay>& replays() {
  static const std::map<std::string, Replay> m = {
      {"nifti", [](auto&, auto& b) { read_nifti(as_file("in.nii", b)); }},
      {"metaimage", [](auto&, auto& b) { read_metaimage(as_file("in.mha", b)); }},
      {"inrimage", [](auto&, auto& b) { read_inrimage(as_file("in.inr", b)); }},
      {"nrrd", [](auto&, auto& b) { read_nrrd(as_file("in.nrrd", b)); }},
      {"raw_json",
       [](auto&, auto& b) {
         const std::size_t nul = std::min(b.find('\0'), b.size());
         as_file("x.raw", nul < b.size() ? b.substr(nul + 1) : std::string());
         read_raw_json(as_file("x.json", b.substr(0, nul)));
       }},
      {"inv3", [](auto&, auto& b) { read_inv3(as_file("in.inv3", b)); }},
      {"tar", [](auto& p, auto& b) { list_tar(u8(b), b.size(), p); }},
      {"plist", [](auto& p, auto& b) { parse_plist(b, p); }},
      {"dicom",
       [](auto& p, auto& b) {
         DicomImageHeader h;
         if (!parse_dicom_image(u8(b), b.size(), p, h)) return;
         std::vector<std::int64_t> frame(std::size_t(h.rows) * std::size_t(h.columns));
         decode_dicom_frame(h, u8(b), frame.data());
       }},
      {"dicom_dir",
       [](auto&, auto& b) {
         const fs::path f = as_file("series/im0001.dcm", b);
         read_dicom_series(f.parent_path().string());
       }},
      {"gzip",
       [](auto& p, auto& b) {
         try {
           gunzip(u8(b), b.size(), p);
         } catch (const Error&) {
         }
         zlib_decompress(u8(b), b.size(), p);
       }},
      {"stl", [](auto&, auto& b) { read_tri_mesh(as_file("in.stl", b)); }},
      {"ply", [](auto&, auto& b) { read_tri_mesh(as_file("in.ply", b)); }},
      {"obj", [](auto&, auto& b) { read_tri_mesh(as_file("in.obj", b)); }},
      {"off", [](auto&, auto& b) { read_tri_mesh(as_file("in.off", b)); }},
      {"medit",
       [](auto&, auto& b) {
         const std::string f = as_file("in.mesh", b);
         try {
           read_tri_mesh(f);
         } catch (const Error&) {
         }
         read_tet_mesh(f);
       }},
      {"gmsh",
       [](auto&, auto& b) {
         const std::string f = as_file("in.msh", b);
         try {
           read_tri_mesh(f);
         } catch (const Error&) {
         }
         read_tet_mesh(f);
       }},
      {"xyz", [](auto&, auto& b) { read_points_xyz(as_file("in.xyz", b)); }},
      {"dimacs",
       [](auto& p, auto& b) {
         cluster::DimacsGraph g = cluster::parse_dimacs_max(b, p);
         cluster::MaxFlow<double> mf;
         std::vector<std::uint32_t> node_of;
         cluster::load_dimacs(g, mf, node_of);
       }},
      {"json_config",
       [](auto& p, auto& b) {
         Json j = Json::parse(b, p);
         j.dump(2);
         MeshParams::from_json(j, p).validate(p);
       }},
  };
  return m;
}

}  // namespace

// Every crash file kept under tests/fuzz/regressions/<reader>/ goes through its reader again:
// it must return or throw vseg::Error, nothing else (the test runs without sanitizers, but a
// debug or ASan build of it checks memory too). The specific messages are checked below.
TEST_CASE("fuzz regressions: every stored crash input now gets a clean result or a vseg::Error") {
  const fs::path root = fs::path(VSEG_SOURCE_DIR) / "tests/fuzz/regressions";
  REQUIRE(fs::is_directory(root));
  int files = 0;
  for (const auto& dir : fs::directory_iterator(root)) {
    if (!dir.is_directory()) continue;
    const std::string reader = dir.path().filename().string();
    auto it = replays().find(reader);
    INFO("regressions folder " << reader);
    REQUIRE_MESSAGE(it != replays().end(), "no replay for tests/fuzz/regressions/" << reader);
    for (const auto& f : fs::directory_iterator(dir.path())) {
      const std::vector<std::uint8_t> b = read_file_bytes(f.path().string());
      const std::string bytes(b.begin(), b.end());
      INFO("input " << f.path().string());
      CHECK_NOTHROW(error_of([&] { it->second(f.path().filename().string(), bytes); }));
      ++files;
    }
  }
  CHECK(files > 0);
}

// fuzz_dimacs, crash-54c7c87d: the problem line's arc count was reserved as given, 2^35
// arcs (480 GB) for a 60-byte file.
TEST_CASE("dimacs: an arc count the file cannot hold is refused before anything is reserved") {
  const std::string text = "p max 3 42949672953\nn 3 t\nn 1 s\na 1 3 4\na 1 1 1\na 2 2 0\n";
  CHECK(error_of([&] { cluster::parse_dimacs_max(text, "g.max"); }) ==
        "g.max:1: arc count 42949672953 is more than the 36 bytes after the problem line can hold");
  // The smallest text that holds the declared arcs still parses (last line without '\n').
  cluster::DimacsGraph g = cluster::parse_dimacs_max("p max 2 2\nn 1 s\nn 2 t\na 1 2 0\na 1 2 5", "ok.max");
  CHECK(g.tail.size() == 2);
}

// A valid little NIfTI file from the writer, to be corrupted field by field.
std::string small_nifti() {
  Volume<std::int16_t> v(3, 2, 2, 7);
  const std::string path = scratch_file("small.nii", "");
  write_nifti(path, AnyVolume(v));
  const std::vector<std::uint8_t> b = read_file_bytes(path);
  return std::string(b.begin(), b.end());
}
template <class T>
void poke(std::string& bytes, std::size_t offset, T value) {
  std::memcpy(bytes.data() + offset, &value, sizeof value);
}

// fuzz_nifti, crash-065bdd6e: a vox_offset of 2.8e20 (a float field) was converted to size_t,
// undefined behaviour (UBSan: outside the range of representable values).
TEST_CASE("nifti: a vox_offset beyond the file is refused without converting it to an integer") {
  std::string b = small_nifti();
  poke(b, 108, 2.8376e20f);  // vox_offset
  const std::string path = scratch_file("far.nii", b);
  const std::string e = error_of([&] { read_nifti(path); });
  CHECK(starts_with(e, path + ": truncated file (voxel data starts at byte 2"));
  CHECK(e.find("file has " + std::to_string(b.size()) + ")") != std::string::npos);
  poke(b, 108, 1e30f);
  CHECK(starts_with(error_of([&] { read_nifti(scratch_file("far2.nii", b)); }), path.substr(0, path.size() - 7)));
}

// fuzz_nrrd, crash-11ada331: ASCII samples were converted to the voxel type unchecked; 908
// as uchar is undefined behaviour.
TEST_CASE("nrrd: an ASCII sample the voxel type cannot hold is refused") {
  const std::string head = "NRRD0005\ndimension: 2\nsizes: 3 1\nencoding: ascii\n";
  const std::string a = scratch_file("a.nrrd", head + "type: uchar\n\n1 908 3\n");
  CHECK(error_of([&] { read_nrrd(a); }) == a + ": ASCII value 2 ('908') does not fit type uint8");
  const std::string b = scratch_file("b.nrrd", head + "type: short\n\n-32769 0 1\n");
  CHECK(error_of([&] { read_nrrd(b); }) == b + ": ASCII value 1 ('-32769') does not fit type int16");
  const std::string c = scratch_file("c.nrrd", head + "type: float\n\n1e39 0 1\n");
  CHECK(error_of([&] { read_nrrd(c); }) == c + ": ASCII value 1 ('1e39') does not fit type float32");
  const std::string d = scratch_file("d.nrrd", head + "type: int\n\nnan 0 1\n");
  CHECK(error_of([&] { read_nrrd(d); }) == d + ": ASCII value 1 ('nan') does not fit type int32");
  // The ends of the ranges, fractions (truncated) and float infinities still read.
  const std::string e = scratch_file("e.nrrd", head + "type: uchar\n\n255 0 254.9\n");
  CHECK(error_of([&] { read_nrrd(e); }) == "<no error>");
  const std::string f = scratch_file("f.nrrd", head + "type: float\n\ninf -3.4e38 nan\n");
  CHECK(error_of([&] { read_nrrd(f); }) == "<no error>");
}

// fuzz_inrimage, crash-d4ce30f1: VDIM=5555...1 (a 54-digit number) was converted to long long
// unchecked (UBSan); PIXSIZE likewise. Both now go through the integer check of XDIM.
TEST_CASE("inrimage: VDIM and PIXSIZE beyond int64 are refused before any conversion") {
  auto inr = [](const std::string& fields) {
    std::string h = "#INRIMAGE-4#{\nXDIM=2\nYDIM=1\nZDIM=1\n" + fields + "CPU=decm\n";
    h.resize(252, '\n');
    return h + "##}\n" + std::string(16, '\0');
  };
  const std::string a = scratch_file("a.inr", inr("VDIM=" + std::string(54, '5') + "\nTYPE=unsigned fixed\nPIXSIZE=8 bits\n"));
  CHECK(error_of([&] { read_inrimage(a); }) == a + ": VDIM must be an integer");
  const std::string b = scratch_file("b.inr", inr("VDIM=1\nTYPE=unsigned fixed\nPIXSIZE=1e300 bits\n"));
  CHECK(error_of([&] { read_inrimage(b); }) == b + ": PIXSIZE must be an integer");
  const std::string c = scratch_file("c.inr", inr("VDIM=1\nTYPE=unsigned fixed\nPIXSIZE=8 bits\n"));
  CHECK(error_of([&] { read_inrimage(c); }) == "<no error>");
}

// fuzz_metaimage, crash-6f036456: CompressedDataSize = 6344...4 (42 digits) was converted to
// long long unchecked (UBSan). The rest was found by reading the code next to the findings:
// the same conversions of HeaderSize and NRRD's byte / line skip, and an ASCII NRRD that
// allocated what its 'sizes' claimed before reading a value.
TEST_CASE("metaimage and nrrd: size fields out of the int64 range, and ASCII data shorter than its sizes") {
  const std::string mha = "ObjectType = Image\nNDims = 3\nDimSize = 2 1 1\nElementType = MET_UCHAR\n";
  const std::string a = scratch_file("a.mha", mha + "HeaderSize = 1e300\nElementDataFile = LOCAL\n\1\2");
  CHECK(error_of([&] { read_metaimage(a); }) == a + ": invalid HeaderSize '1e300'");
  const std::string b = scratch_file("b.mha", mha + "CompressedData = True\nCompressedDataSize = nan\nElementDataFile = LOCAL\n");
  CHECK(error_of([&] { read_metaimage(b); }) == b + ": invalid CompressedDataSize 'nan'");
  const std::string nrrd = "NRRD0004\ntype: uchar\ndimension: 3\n";
  const std::string c = scratch_file("c.nrrd", nrrd + "sizes: 2 1 1\nencoding: raw\nbyte skip: inf\n\n\1\2");
  CHECK(error_of([&] { read_nrrd(c); }) == c + ": invalid byte skip 'inf'");
  const std::string d = scratch_file("d.nrrd", nrrd + "sizes: 2 1 1\nencoding: raw\nline skip: 1e19\n\n\1\2");
  CHECK(error_of([&] { read_nrrd(d); }) == d + ": invalid line skip '1e19'");
  const std::string e = scratch_file("e.nrrd", nrrd + "sizes: 1000 1000 1000\nencoding: ascii\n\n1 2 3\n");
  CHECK(error_of([&] { read_nrrd(e); }) == e + ": truncated file (6 bytes of ASCII data cannot hold 1000000000 values)");
}

// fuzz_ply, crash-553f510d: an ASCII list length of 3.3e76 was converted to size_t unchecked
// (UBSan). Lengths are now bounded by the largest count type, uint32, first.
TEST_CASE("ply: an ASCII list length beyond uint32 is refused before the conversion") {
  const std::string head = "ply\nformat ascii 1.0\nelement vertex 3\nproperty double x\nproperty double y\n"
                           "property double z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
                           "0 0 0\n1 0 0\n0 1 0\n";
  const std::string a = scratch_file("a.ply", head + "3" + std::string(76, '3') + " 0 1 2\n");
  CHECK(error_of([&] { read_tri_mesh(a); }) == a + ": face 1: invalid list length");
  const std::string b = scratch_file("b.ply", head + "3 0 1 2\n");
  CHECK(error_of([&] { read_tri_mesh(b); }) == "<no error>");
}

// Found while checking the DIMACS finding above: 30 bytes declaring 4e8 nodes made
// `vseg maxflow` allocate 14 GB (69 s) for per-node arrays. More nodes than the arcs can
// touch are accepted only up to 2^20.
TEST_CASE("dimacs: a node count far beyond what the arcs touch is refused before loading") {
  CHECK(error_of([&] { cluster::parse_dimacs_max("p max 400000000 0\nn 1 s\nn 2 t\n", "big.max"); }) ==
        "big.max: 400000000 nodes declared, but the 0 arcs touch at most 2 (more than 1048576 nodes need arcs "
        "that touch them)");
  // Isolated nodes in a small graph are still fine.
  CHECK(cluster::parse_dimacs_max("p max 1000 1\nn 1 s\nn 2 t\na 1 2 3\n", "ok.max").num_nodes == 1000);
}

// fuzz_ply, timeout-669d7d94: an element with no properties and a count of 5.1e16 passed the
// size check (its records take no bytes) and the reader looped over it for minutes.
TEST_CASE("ply: a huge count of an element without properties is skipped, not looped over") {
  const std::string text = "ply\nformat ascii 1.0\nelement junk 51111111111111111\nelement vertex 3\n"
                           "property double x\nproperty double y\nproperty double z\nelement face 1\n"
                           "property list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
  const std::string a = scratch_file("junk.ply", text);
  TriMesh m;
  CHECK(error_of([&] { m = read_tri_mesh(a); }) == "<no error>");
  CHECK(m.num_faces() == 1);
}
