// Tests of the volume file formats (src/io: nifti, metaimage, inrimage, nrrd, raw_json, json,
// volume_io) and of the `vseg info` / `vseg convert` commands on bad input.
//
// Oracles: values are compared bit for bit (memcmp), geometry with ==; hand-built headers
// (written here byte by byte, independent of the writers) carry known answers.
#include <doctest/doctest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "cli_runner.hpp"
#include "core/error.hpp"
#include "core/file_util.hpp"
#include "io/gzip.hpp"
#include "io/inrimage.hpp"
#include "io/json.hpp"
#include "io/metaimage.hpp"
#include "io/nifti.hpp"
#include "io/nrrd.hpp"
#include "io/raw_json.hpp"
#include "io/volume_io.hpp"
#include "skip.hpp"

using namespace vseg;
namespace fs = std::filesystem;

namespace {

// A temporary folder unique to this test process, removed at the end.
struct TempDir {
  fs::path dir;
  TempDir() {
    std::random_device rd;
    dir = fs::temp_directory_path() /
          ("vseg_test_io_volume_" + std::to_string(::getpid()) + "_" + std::to_string(rd() % 100000));
    fs::create_directories(dir);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(dir, ec);
  }
  std::string operator()(const std::string& name) const { return (dir / name).string(); }
};

const TempDir& tmp() {
  static TempDir t;
  return t;
}

void write_bytes(const std::string& path, const std::vector<std::uint8_t>& b) {
  std::ofstream f(path, std::ios::binary);
  f.write(reinterpret_cast<const char*>(b.data()), std::streamsize(b.size()));
}
void write_text(const std::string& path, const std::string& s) {
  std::ofstream f(path, std::ios::binary);
  f << s;
}

// Rotation by `angle` about the unit axis n (Rodrigues): R = I + sin(a) K + (1 - cos(a)) K^2.
Mat3 rotation(Vec3 n, double angle) {
  n = normalized(n);
  Mat3 k;
  k.m = {0, -n.z, n.y, n.z, 0, -n.x, -n.y, n.x, 0};
  Mat3 k2 = k * k;
  Mat3 r;
  for (int i = 0; i < 9; ++i)
    r.m[std::size_t(i)] = (i % 4 == 0 ? 1.0 : 0.0) + std::sin(angle) * k.m[std::size_t(i)] +
                          (1 - std::cos(angle)) * k2.m[std::size_t(i)];
  return r;
}

// Anisotropic spacing and an oblique direction (rotation about a non-axis vector).
Grid oblique_grid() {
  Grid g;
  g.dims = {7, 5, 3};
  g.spacing = {0.5, 0.5, 1.25};
  g.origin = {-12.345678901234567, 45.678, 9.87654321};
  g.direction = rotation({1, 2, 3}, 0.7);
  return g;
}

// Values covering the type's range, including its limits (and for floats: -0, denormals,
// infinities, NaN), from a fixed seed.
template <class T>
Volume<T> test_volume(const Grid& g, std::uint64_t seed) {
  Volume<T> v(g);
  std::mt19937_64 rng(seed);
  for (auto& x : v.data) {
    if constexpr (std::is_integral_v<T>) {
      std::uniform_int_distribution<long long> d(std::numeric_limits<T>::lowest(), std::numeric_limits<T>::max());
      x = T(d(rng));
    } else {
      std::uniform_real_distribution<double> d(-1e4, 1e4);
      x = T(d(rng));
    }
  }
  v.data[0] = std::numeric_limits<T>::lowest();
  v.data[1] = std::numeric_limits<T>::max();
  if constexpr (std::is_floating_point_v<T>) {
    v.data[2] = T(-0.0);
    v.data[3] = std::numeric_limits<T>::denorm_min();
    v.data[4] = std::numeric_limits<T>::infinity();
    v.data[5] = std::numeric_limits<T>::quiet_NaN();
  }
  return v;
}

template <class T>
void check_identical(const AnyVolume& got, const Volume<T>& want) {
  REQUIRE(std::holds_alternative<Volume<T>>(got));
  const auto& v = std::get<Volume<T>>(got);
  CHECK(v.dims == want.dims);
  CHECK(v.spacing == want.spacing);
  CHECK(v.origin == want.origin);
  CHECK(v.direction == want.direction);
  REQUIRE(v.data.size() == want.data.size());
  CHECK(std::memcmp(v.data.data(), want.data.data(), v.data.size() * sizeof(T)) == 0);
}

// ---- hand-built NIfTI-1 headers ------------------------------------------------------------
struct NiftiBuilder {
  std::vector<std::uint8_t> b = std::vector<std::uint8_t>(352, 0);
  bool big = false;
  template <class T>
  void put(std::size_t off, T v) {
    std::uint8_t x[sizeof(T)];
    std::memcpy(x, &v, sizeof(T));
    if (big)
      for (std::size_t a = 0; a < sizeof(T) / 2; ++a) std::swap(x[a], x[sizeof(T) - 1 - a]);
    std::memcpy(b.data() + off, x, sizeof(T));
  }
  NiftiBuilder(int nx, int ny, int nz, int datatype, int bitpix, bool big_endian = false) : big(big_endian) {
    put<std::int32_t>(0, 348);
    put<std::int16_t>(40, 3);
    put<std::int16_t>(42, std::int16_t(nx));
    put<std::int16_t>(44, std::int16_t(ny));
    put<std::int16_t>(46, std::int16_t(nz));
    for (int a = 4; a < 8; ++a) put<std::int16_t>(40 + 2 * std::size_t(a), 1);
    put<std::int16_t>(70, std::int16_t(datatype));
    put<std::int16_t>(72, std::int16_t(bitpix));
    put<float>(76, 1.0f);
    pixdim(1, 1, 1);
    put<float>(108, 352.0f);
    std::memcpy(b.data() + 344, "n+1\0", 4);
  }
  void pixdim(float x, float y, float z) {
    put<float>(80, x);
    put<float>(84, y);
    put<float>(88, z);
  }
  void qform(int code, float qb, float qc, float qd, float ox, float oy, float oz, float qfac = 1) {
    put<std::int16_t>(252, std::int16_t(code));
    put<float>(256, qb);
    put<float>(260, qc);
    put<float>(264, qd);
    put<float>(268, ox);
    put<float>(272, oy);
    put<float>(276, oz);
    put<float>(76, qfac);
  }
  void sform(int code, const std::array<float, 12>& rows) {
    put<std::int16_t>(254, std::int16_t(code));
    for (std::size_t i = 0; i < 12; ++i) put<float>(280 + 4 * i, rows[i]);
  }
  void scaling(float slope, float inter) {
    put<float>(112, slope);
    put<float>(116, inter);
  }
  template <class T>
  void append(const std::vector<T>& vals) {
    for (T v : vals) {
      std::size_t off = b.size();
      b.resize(off + sizeof(T));
      put<T>(off, v);
    }
  }
};

// ---- the CLI ---------------------------------------------------------------------------------
using vseg::testing::run_vseg_split;
using vseg::testing::shell_quote;

std::size_t count_lines(const std::string& s) {
  std::size_t n = 0;
  for (char c : s) n += c == '\n';
  return n;
}

// Bad input through `vseg info`: exit code 2 and one stderr line naming the file and problem.
void check_bad_input(const std::string& path, const std::string& problem) {
  CAPTURE(path);
  const auto r = run_vseg_split("info " + shell_quote(path));
  CAPTURE(r.err);
  CHECK(r.code == 2);
  CHECK(count_lines(r.err) == 1);
  CHECK(r.err.find(path) != std::string::npos);
  CHECK(r.err.find(problem) != std::string::npos);
  // convert leaves nothing behind: no output, no temporary.
  std::string out = tmp()("converted_from_bad.nii.gz");
  const auto c = run_vseg_split("convert " + shell_quote(path) + " " + shell_quote(out));
  CHECK(c.code == 2);
  CHECK(count_lines(c.err) == 1);
  CHECK(c.err.find(problem) != std::string::npos);
  for (const auto& e : fs::directory_iterator(tmp().dir))
    CHECK(e.path().filename().string().rfind("converted_from_bad", 0) == std::string::npos);
}

const char* const kWriteExts[] = {".nii", ".nii.gz", ".mha", ".mhd", ".inr", ".inr.gz", ".raw"};

template <class T>
void round_trip_all_formats(std::uint64_t seed) {
  Volume<T> v = test_volume<T>(oblique_grid(), seed);
  for (const char* ext : kWriteExts) {
    std::string p = tmp()(std::string("rt_") + dtype_name(v.dtype()) + ext);
    CAPTURE(p);
    write_volume(p, v);
    check_identical(read_volume(p), v);
  }
  for (const char* ext : {".mha", ".mhd"}) {
    std::string p = tmp()(std::string("rtz_") + dtype_name(v.dtype()) + ext);
    CAPTURE(p);
    write_metaimage(p, v, MetaImageWriteOptions{true});
    check_identical(read_volume(p), v);
  }
}

}  // namespace

// ==== round trips ================================================================================

TEST_CASE("volume io: every writer/reader pair round-trips six types, anisotropic oblique geometry, bit-exact") {
  round_trip_all_formats<std::uint8_t>(1);
  round_trip_all_formats<std::int16_t>(2);
  round_trip_all_formats<std::uint16_t>(3);
  round_trip_all_formats<std::int32_t>(4);
  round_trip_all_formats<float>(5);
  round_trip_all_formats<double>(6);
}

TEST_CASE("volume io: a 1x1x1 volume and a 2-D slab (nz = 1) round-trip") {
  for (std::int64_t nz : {1, 2}) {
    Grid g;
    g.dims = {1, 3, nz};
    g.spacing = {0.3, 0.7, 2.1};
    Volume<std::int16_t> v = test_volume<std::int16_t>(g, 9);
    for (const char* ext : kWriteExts) {
      std::string p = tmp()(std::string("small") + ext);
      write_volume(p, v);
      check_identical(read_volume(p), v);
    }
  }
}

TEST_CASE("volume io: writers leave no temporary files and .mhd writes its .raw beside it") {
  Volume<std::uint8_t> v = test_volume<std::uint8_t>(oblique_grid(), 11);
  fs::path sub = tmp().dir / "mhd_only";
  fs::create_directories(sub);
  write_volume((sub / "a.mhd").string(), v);
  write_metaimage((sub / "b.mhd").string(), v, MetaImageWriteOptions{true});
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(sub)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  CHECK(names == std::vector<std::string>{"a.mhd", "a.raw", "b.mhd", "b.zraw"});
  CHECK(read_file_text((sub / "a.mhd").string()).find("ElementDataFile = a.raw\n") != std::string::npos);
  // The data file is found relative to the header, not the working directory.
  check_identical(read_volume((sub / "b.mhd").string()), v);
}

TEST_CASE("volume io: unknown extensions are a clear error") {
  Volume<std::uint8_t> v(2, 2, 2);
  CHECK_FALSE(is_volume_path("mesh.stl"));
  CHECK(is_volume_path("a/b.NII.GZ"));
  CHECK(is_volume_path("x.nhdr"));
  try {
    read_volume(tmp()("thing.xyz"));
    FAIL("no throw");
  } catch (const Error& e) {
    CHECK(std::string(e.what()).find("unsupported volume format '.xyz'") != std::string::npos);
  }
  CHECK_THROWS_WITH_AS(write_volume(tmp()("out.nrrd"), v), doctest::Contains("unsupported volume format '.nrrd'"), Error);
  CHECK_FALSE(fs::exists(tmp()("out.nrrd")));
}

// ==== NIfTI ======================================================================================

TEST_CASE("nifti: known-answer geometry, a hand-built sform gives the expected LPS world position") {
  // RAS affine: i steps -1.5 mm along y, j steps +3 mm along z, k steps -2 mm along x.
  NiftiBuilder h(3, 4, 5, 2, 8);
  h.sform(1, {0, 0, -2, 90, -1.5f, 0, 0, 100, 0, 3, 0, -50});
  h.append(std::vector<std::uint8_t>(60, 7));
  write_bytes(tmp()("ka.nii"), h.b);
  NiftiInfo info;
  AnyVolume v = read_nifti(tmp()("ka.nii"), &info);
  CHECK(std::string(info.transform) == "sform");
  const Grid& g = grid_of(v);
  CHECK(g.spacing == Vec3{1.5, 3, 2});
  // voxel (2, 3, 4): RAS = (-2*4 + 90, -1.5*2 + 100, 3*3 - 50) = (82, 97, -41) -> LPS (-82, -97, -41)
  Vec3 p = g.index_to_world({2, 3, 4});
  CHECK(p.x == doctest::Approx(-82).epsilon(1e-12));
  CHECK(p.y == doctest::Approx(-97).epsilon(1e-12));
  CHECK(p.z == doctest::Approx(-41).epsilon(1e-12));
  CHECK(g.origin == Vec3{-90, -100, -50});
}

TEST_CASE("nifti: sform is preferred over qform, qform (with qfac) is used when sform_code = 0, else pixdim") {
  // qform: 90 degrees about z (b = c = 0, d = sin 45), qfac = -1, offset (10, 20, 30) RAS.
  const float s45 = float(std::sqrt(0.5));
  NiftiBuilder h(2, 2, 2, 4, 16);
  h.pixdim(0.5f, 0.75f, 2.0f);
  h.qform(1, 0, 0, s45, 10, 20, 30, -1);
  h.sform(2, {0.5f, 0, 0, 1, 0, 0.75f, 0, 2, 0, 0, 2, 3});
  h.append(std::vector<std::int16_t>{1, 2, 3, 4, 5, 6, 7, 8});
  write_bytes(tmp()("sq.nii"), h.b);
  NiftiInfo info;
  Grid gs = grid_of(read_nifti(tmp()("sq.nii"), &info));
  CHECK(std::string(info.transform) == "sform");
  CHECK(gs.origin == Vec3{-1, -2, 3});
  CHECK(gs.direction == Mat3{{-1, 0, 0, 0, -1, 0, 0, 0, 1}});
  CHECK(gs.spacing == Vec3{0.5, 0.75, 2});

  h.sform(0, {0.5f, 0, 0, 1, 0, 0.75f, 0, 2, 0, 0, 2, 3});
  write_bytes(tmp()("sq.nii"), h.b);
  Grid gq = grid_of(read_nifti(tmp()("sq.nii"), &info));
  CHECK(std::string(info.transform) == "qform");
  // R_ras = Rz(90) = [[0,-1,0],[1,0,0],[0,0,1]], third column * qfac -> [.., .., -1];
  // LPS negates rows 0 and 1: [[0,1,0],[-1,0,0],[0,0,-1]].
  Mat3 want{{0, 1, 0, -1, 0, 0, 0, 0, -1}};
  for (int i = 0; i < 9; ++i) CHECK(gq.direction.m[std::size_t(i)] == doctest::Approx(want.m[std::size_t(i)]).epsilon(1e-7));
  CHECK(gq.origin == Vec3{-10, -20, 30});
  CHECK(gq.spacing == Vec3{0.5, 0.75, 2});

  // A degenerate sform (a zero column) next to a valid qform: the qform wins.
  h.sform(1, {0.5f, 0, 0, 1, 0, 0, 0, 2, 0, 0, 0, 3});
  write_bytes(tmp()("sq.nii"), h.b);
  Grid gd = grid_of(read_nifti(tmp()("sq.nii"), &info));
  CHECK(std::string(info.transform) == "qform");
  CHECK(gd.origin == Vec3{-10, -20, 30});

  h.sform(0, {0.5f, 0, 0, 1, 0, 0.75f, 0, 2, 0, 0, 2, 3});
  h.qform(0, 0, 0, s45, 10, 20, 30, 1);
  write_bytes(tmp()("sq.nii"), h.b);
  Grid gp = grid_of(read_nifti(tmp()("sq.nii"), &info));
  CHECK(std::string(info.transform) == "pixdim");
  CHECK(gp.direction == Mat3{{-1, 0, 0, 0, -1, 0, 0, 0, 1}});
  CHECK(gp.origin == Vec3{0, 0, 0});
}

TEST_CASE("nifti: the written qform alone reproduces oblique (and reflected) geometry to float precision") {
  for (bool reflect : {false, true}) {
    CAPTURE(reflect);
    Grid w = oblique_grid();
    if (reflect)  // a left-handed index frame: the qform needs qfac = -1
      for (int r = 0; r < 3; ++r) w.direction(r, 2) = -w.direction(r, 2);
    Volume<float> v = test_volume<float>(w, 21);
    std::string p = tmp()("qonly.nii");
    write_nifti(p, v);
    NiftiInfo info;
    read_nifti(p, &info);
    CHECK(info.exact_geometry);
    CHECK(info.sform_code == 1);
    CHECK(info.qform_code == 1);
    // Switch the sform off: the reader must take the qform path and land on the same grid.
    auto bytes = read_file_bytes(p);
    bytes[254] = bytes[255] = 0;
    write_bytes(p, bytes);
    Grid g = grid_of(read_nifti(p, &info));
    CHECK(std::string(info.transform) == "qform");
    CHECK_FALSE(info.exact_geometry);
    for (int i = 0; i < 9; ++i)
      CHECK(g.direction.m[std::size_t(i)] == doctest::Approx(w.direction.m[std::size_t(i)]).epsilon(1e-6));
    for (int a = 0; a < 3; ++a) {
      CHECK(g.origin[a] == doctest::Approx(w.origin[a]).epsilon(1e-6));
      CHECK(g.spacing[a] == w.spacing[a]);
    }
  }
}

TEST_CASE("nifti: a stale exact-geometry extension is ignored when the header sform was edited") {
  Volume<std::uint8_t> v = test_volume<std::uint8_t>(oblique_grid(), 22);
  std::string p = tmp()("stale.nii");
  write_nifti(p, v);
  auto bytes = read_file_bytes(p);
  float x;
  std::memcpy(&x, bytes.data() + 280 + 12, 4);  // srow_x[3]: the RAS x of the origin
  x += 1.0f;
  std::memcpy(bytes.data() + 280 + 12, &x, 4);
  write_bytes(p, bytes);
  NiftiInfo info;
  Grid g = grid_of(read_nifti(p, &info));
  CHECK_FALSE(info.exact_geometry);
  CHECK(g.origin.x == doctest::Approx(oblique_grid().origin.x - 1).epsilon(1e-6));  // LPS x = -RAS x
  // Without the extension the header still gives the geometry to float precision.
  write_nifti(p, v, NiftiWriteOptions{false});
  Grid g2 = grid_of(read_nifti(p, &info));
  CHECK_FALSE(info.exact_geometry);
  CHECK(std::string(info.transform) == "sform");
  for (int i = 0; i < 9; ++i)
    CHECK(g2.direction.m[std::size_t(i)] == doctest::Approx(oblique_grid().direction.m[std::size_t(i)]).epsilon(1e-6));
}

TEST_CASE("nifti: scl_slope/scl_inter: none, integral (stays integer), fractional (float)") {
  auto make = [](float slope, float inter) {
    NiftiBuilder h(2, 2, 1, 2, 8);  // uint8
    h.scaling(slope, inter);
    h.append(std::vector<std::uint8_t>{0, 1, 100, 255});
    write_bytes(tmp()("scl.nii"), h.b);
    return read_volume(tmp()("scl.nii"));
  };
  AnyVolume none = make(0, 5);  // slope 0: no scaling at all
  REQUIRE(std::holds_alternative<Volume<std::uint8_t>>(none));
  CHECK(std::get<Volume<std::uint8_t>>(none).data == std::vector<std::uint8_t>{0, 1, 100, 255});
  AnyVolume hu = make(2, -1024);
  REQUIRE(std::holds_alternative<Volume<std::int16_t>>(hu));
  CHECK(std::get<Volume<std::int16_t>>(hu).data == std::vector<std::int16_t>{-1024, -1022, -824, -514});
  AnyVolume wide = make(1000, 0);
  REQUIRE(std::holds_alternative<Volume<std::int32_t>>(wide));
  CHECK(std::get<Volume<std::int32_t>>(wide).data == std::vector<std::int32_t>{0, 1000, 100000, 255000});
  AnyVolume frac = make(0.5f, -10);
  REQUIRE(std::holds_alternative<Volume<float>>(frac));
  CHECK(std::get<Volume<float>>(frac).data == std::vector<float>{-10, -9.5f, 40, 117.5f});
}

TEST_CASE("nifti: big-endian files read correctly") {
  NiftiBuilder h(3, 1, 1, 4, 16, true);  // int16, big endian
  h.pixdim(0.25f, 0.5f, 4.0f);
  h.append(std::vector<std::int16_t>{-2, 300, 32767});
  write_bytes(tmp()("be.nii"), h.b);
  NiftiInfo info;
  AnyVolume v = read_nifti(tmp()("be.nii"), &info);
  CHECK(info.big_endian);
  REQUIRE(std::holds_alternative<Volume<std::int16_t>>(v));
  CHECK(std::get<Volume<std::int16_t>>(v).data == std::vector<std::int16_t>{-2, 300, 32767});
  CHECK(grid_of(v).spacing == Vec3{0.25, 0.5, 4});

  NiftiBuilder f(2, 1, 1, 16, 32, true);  // float32, big endian, with scaling
  f.scaling(2, 1);
  f.append(std::vector<float>{1.5f, -3.25f});
  write_bytes(tmp()("bef.nii.gz"), gzip(f.b.data(), f.b.size()));
  AnyVolume fv = read_volume(tmp()("bef.nii.gz"));
  REQUIRE(std::holds_alternative<Volume<float>>(fv));
  CHECK(std::get<Volume<float>>(fv).data == std::vector<float>{4, -5.5f});
}

TEST_CASE("nifti: int8 widens to int16, uint32/int64 to int32 when they fit, else float64") {
  NiftiBuilder a(3, 1, 1, 256, 8);
  a.append(std::vector<std::int8_t>{-128, 0, 127});
  write_bytes(tmp()("i8.nii"), a.b);
  AnyVolume va = read_volume(tmp()("i8.nii"));
  REQUIRE(std::holds_alternative<Volume<std::int16_t>>(va));
  CHECK(std::get<Volume<std::int16_t>>(va).data == std::vector<std::int16_t>{-128, 0, 127});

  NiftiBuilder b(2, 1, 1, 768, 32);
  b.append(std::vector<std::uint32_t>{7, 2147483647u});
  write_bytes(tmp()("u32.nii"), b.b);
  AnyVolume vb = read_volume(tmp()("u32.nii"));
  REQUIRE(std::holds_alternative<Volume<std::int32_t>>(vb));
  CHECK(std::get<Volume<std::int32_t>>(vb).data == std::vector<std::int32_t>{7, 2147483647});

  NiftiBuilder c(2, 1, 1, 768, 32);
  c.append(std::vector<std::uint32_t>{7, 4000000000u});
  write_bytes(tmp()("u32big.nii"), c.b);
  AnyVolume vc = read_volume(tmp()("u32big.nii"));
  REQUIRE(std::holds_alternative<Volume<double>>(vc));
  CHECK(std::get<Volume<double>>(vc).data == std::vector<double>{7, 4000000000.0});

  NiftiBuilder d(2, 1, 1, 1024, 64, true);
  d.append(std::vector<std::int64_t>{-5, 1LL << 40});
  write_bytes(tmp()("i64.nii"), d.b);
  AnyVolume vd = read_volume(tmp()("i64.nii"));
  REQUIRE(std::holds_alternative<Volume<double>>(vd));
  CHECK(std::get<Volume<double>>(vd).data == std::vector<double>{-5, double(1LL << 40)});
}

TEST_CASE("nifti: NIfTI-2, header pairs, unsupported datatypes and 4-D files are rejected clearly") {
  NiftiBuilder h(2, 2, 2, 2, 8);
  h.append(std::vector<std::uint8_t>(8, 1));
  auto n2 = h.b;
  std::int32_t n2size = 540;
  std::memcpy(n2.data(), &n2size, 4);
  write_bytes(tmp()("n2.nii"), n2);
  CHECK_THROWS_WITH_AS(read_volume(tmp()("n2.nii")), doctest::Contains("NIfTI-2 files are not supported"), Error);
  auto pair = h.b;
  std::memcpy(pair.data() + 344, "ni1\0", 4);
  write_bytes(tmp()("pair.nii"), pair);
  CHECK_THROWS_WITH_AS(read_volume(tmp()("pair.nii")), doctest::Contains("header/image pairs"), Error);
  NiftiBuilder rgb(2, 2, 2, 128, 24);
  rgb.append(std::vector<std::uint8_t>(24, 1));
  write_bytes(tmp()("rgb.nii"), rgb.b);
  CHECK_THROWS_WITH_AS(read_volume(tmp()("rgb.nii")), doctest::Contains("unsupported NIfTI datatype 128 (rgb24)"), Error);
  NiftiBuilder t4(2, 2, 2, 2, 8);
  t4.put<std::int16_t>(40, 4);
  t4.put<std::int16_t>(48, 3);
  t4.append(std::vector<std::uint8_t>(24, 1));
  write_bytes(tmp()("t4.nii"), t4.b);
  CHECK_THROWS_WITH_AS(read_volume(tmp()("t4.nii")), doctest::Contains("dim[4] = 3"), Error);
}

// ==== MetaImage ==================================================================================

TEST_CASE("metaimage: hand-written header with a separate big-endian data file, HeaderSize and column-wise TransformMatrix") {
  fs::create_directories(tmp().dir / "meta");
  // 2 x 2 x 1 int16 big endian, 4 junk bytes skipped by HeaderSize.
  std::vector<std::uint8_t> raw = {0xde, 0xad, 0xbe, 0xef, 0x00, 0x01, 0xff, 0xfe, 0x7f, 0xff, 0x80, 0x00};
  write_bytes((tmp().dir / "meta" / "vol data.bin").string(), raw);
  write_text(tmp()("meta/h.mhd"),
             "ObjectType = Image\nNDims = 3\nDimSize = 2 2 1\nElementType = MET_SHORT\n"
             "ElementSpacing = 0.5 0.25 3\nOffset = 1 2 3\nAnatomicalOrientation = RAI\n"
             "TransformMatrix = 0 1 0 -1 0 0 0 0 1\nBinaryData = True\nBinaryDataByteOrderMSB = True\n"
             "HeaderSize = 4\nElementDataFile = vol data.bin\n");
  AnyVolume v = read_volume(tmp()("meta/h.mhd"));
  REQUIRE(std::holds_alternative<Volume<std::int16_t>>(v));
  CHECK(std::get<Volume<std::int16_t>>(v).data == std::vector<std::int16_t>{1, -2, 32767, -32768});
  const Grid& g = grid_of(v);
  CHECK(g.direction.col(0) == Vec3{0, 1, 0});  // the first three numbers: the i axis
  CHECK(g.direction.col(1) == Vec3{-1, 0, 0});
  CHECK(g.spacing == Vec3{0.5, 0.25, 3});
  CHECK(g.origin == Vec3{1, 2, 3});
  // voxel (1, 0, 0) lies 0.5 mm along +y of the origin
  CHECK(g.index_to_world({1, 0, 0}) == Vec3{1, 2.5, 3});
}

TEST_CASE("metaimage: hand-written CompressedData .mha with MET_UINT widening and ElementSize fallback") {
  std::vector<std::uint32_t> vals = {1, 2, 3, 4000000000u, 5, 6};
  auto z = zlib_compress(reinterpret_cast<const std::uint8_t*>(vals.data()), vals.size() * 4);
  std::string h = "NDims = 3\nDimSize = 3 2 1\nElementType = MET_UINT\nElementSize = 2 2 2\n"
                  "CompressedData = True\nCompressedDataSize = " + std::to_string(z.size()) +
                  "\nElementDataFile = LOCAL\n";
  std::vector<std::uint8_t> file(h.begin(), h.end());
  file.insert(file.end(), z.begin(), z.end());
  write_bytes(tmp()("z.mha"), file);
  AnyVolume v = read_volume(tmp()("z.mha"));
  REQUIRE(std::holds_alternative<Volume<double>>(v));
  CHECK(std::get<Volume<double>>(v).data == std::vector<double>{1, 2, 3, 4000000000.0, 5, 6});
  CHECK(grid_of(v).spacing == Vec3{2, 2, 2});
}

// ==== NRRD =======================================================================================

TEST_CASE("nrrd: attached raw header with LPS space directions and origin") {
  std::vector<std::int16_t> vals = {1, -2, 3, -4, 5, -6, 7, -8, 9, -10, 11, -12};
  std::string h = "NRRD0004\n# a comment\ntype: short\ndimension: 3\nspace: left-posterior-superior\n"
                  "sizes: 3 2 2\nspace directions: (0.5,0,0) (0,0.5,0) (0,0,1.25)\nkinds: domain domain domain\n"
                  "endian: little\nencoding: raw\nspace origin: (1.5,-2,3)\nmy key:=my value\n\n";
  std::vector<std::uint8_t> file(h.begin(), h.end());
  const auto* b = reinterpret_cast<const std::uint8_t*>(vals.data());
  file.insert(file.end(), b, b + vals.size() * 2);
  write_bytes(tmp()("a.nrrd"), file);
  AnyVolume v = read_volume(tmp()("a.nrrd"));
  REQUIRE(std::holds_alternative<Volume<std::int16_t>>(v));
  CHECK(std::get<Volume<std::int16_t>>(v).data == vals);
  const Grid& g = grid_of(v);
  CHECK(g.dims == std::array<std::int64_t, 3>{3, 2, 2});
  CHECK(g.spacing == Vec3{0.5, 0.5, 1.25});
  CHECK(g.origin == Vec3{1.5, -2, 3});
  CHECK(g.direction == Mat3::identity());
}

TEST_CASE("nrrd: detached .nhdr with gzip big-endian float data in RAS space is converted to LPS") {
  std::vector<float> vals = {0.5f, -1.25f, 3e8f, -0.0f, 7, 8, 9, 10};
  std::vector<std::uint8_t> be;
  for (float f : vals) {
    std::uint8_t x[4];
    std::memcpy(x, &f, 4);
    for (int a = 3; a >= 0; --a) be.push_back(x[a]);
  }
  auto gz = gzip(be.data(), be.size());
  write_bytes(tmp()("d.raw.gz"), gz);
  // RAS: i steps (0, 2, 0) -> anterior; j steps (-1, 0, 0) -> right... ; k (0, 0, 3).
  write_text(tmp()("d.nhdr"),
             "NRRD0005\ntype: float\ndimension: 3\nspace: RAS\nsizes: 2 2 2\n"
             "space directions: (0,2,0) (-1,0,0) (0,0,3)\nspace origin: (10,20,30)\n"
             "endian: big\nencoding: gz\ndata file: d.raw.gz\n");
  AnyVolume v = read_volume(tmp()("d.nhdr"));
  REQUIRE(std::holds_alternative<Volume<float>>(v));
  CHECK(std::memcmp(std::get<Volume<float>>(v).data.data(), vals.data(), 32) == 0);
  const Grid& g = grid_of(v);
  CHECK(g.spacing == Vec3{2, 1, 3});
  CHECK(g.origin == Vec3{-10, -20, 30});
  CHECK(g.direction.col(0) == Vec3{0, -1, 0});
  CHECK(g.direction.col(1) == Vec3{1, 0, 0});
  CHECK(g.direction.col(2) == Vec3{0, 0, 1});
  // world position of voxel (1, 1, 1): RAS (10 - 1, 20 + 2, 30 + 3) -> LPS (-9, -22, 33)
  CHECK(g.index_to_world({1, 1, 1}) == Vec3{-9, -22, 33});
}

TEST_CASE("nrrd: attached gzip with spacings fallback, byte skip, and ascii encoding") {
  std::vector<std::uint8_t> vals = {10, 20, 30, 40, 50, 60};
  std::vector<std::uint8_t> payload = {0xaa, 0xbb};  // 2 skipped bytes
  payload.insert(payload.end(), vals.begin(), vals.end());
  auto gz = gzip(payload.data(), payload.size());
  std::string h = "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 1 2 3\nspacings: 0.7 0.8 0.9\n"
                  "byte skip: 2\nencoding: gzip\n\n";
  std::vector<std::uint8_t> file(h.begin(), h.end());
  file.insert(file.end(), gz.begin(), gz.end());
  write_bytes(tmp()("g.nrrd"), file);
  AnyVolume v = read_volume(tmp()("g.nrrd"));
  REQUIRE(std::holds_alternative<Volume<std::uint8_t>>(v));
  CHECK(std::get<Volume<std::uint8_t>>(v).data == vals);
  CHECK(grid_of(v).spacing == Vec3{0.7, 0.8, 0.9});

  write_text(tmp()("t.nrrd"), "NRRD0001\ntype: int\ndimension: 2\nsizes: 2 2\nencoding: ascii\n\n-1 2\n300000 -4\n");
  AnyVolume t = read_volume(tmp()("t.nrrd"));
  REQUIRE(std::holds_alternative<Volume<std::int32_t>>(t));
  CHECK(std::get<Volume<std::int32_t>>(t).data == std::vector<std::int32_t>{-1, 2, 300000, -4});
  CHECK(grid_of(t).dims == std::array<std::int64_t, 3>{2, 2, 1});

  write_text(tmp()("bz.nrrd"), "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 1 1 1\nencoding: bzip2\n\nxx");
  CHECK_THROWS_WITH_AS(read_volume(tmp()("bz.nrrd")), doctest::Contains("unsupported NRRD encoding 'bzip2'"), Error);
}

// ==== INRIMAGE and raw + JSON ======================================================================

TEST_CASE("inrimage: a header as other tools write it (big endian, no direction) is read with identity direction") {
  std::string h = "#INRIMAGE-4#{\nXDIM=2\nYDIM=1\nZDIM=2\nVDIM=1\nTYPE=signed fixed\nPIXSIZE=16 bits\nSCALE=2**0\n"
                  "CPU=sun\nVX=0.8\nVY=0.9\nVZ=2.5\n";
  h.append(256 - h.size() - 4, '\n');
  h += "##}\n";
  std::vector<std::uint8_t> file(h.begin(), h.end());
  for (std::uint8_t x : {0x00, 0x05, 0xff, 0xfb, 0x12, 0x34, 0x80, 0x00}) file.push_back(x);
  write_bytes(tmp()("o.inr"), file);
  AnyVolume v = read_volume(tmp()("o.inr"));
  REQUIRE(std::holds_alternative<Volume<std::int16_t>>(v));
  CHECK(std::get<Volume<std::int16_t>>(v).data == std::vector<std::int16_t>{5, -5, 0x1234, -32768});
  CHECK(grid_of(v).spacing == Vec3{0.8, 0.9, 2.5});
  CHECK(grid_of(v).direction == Mat3::identity());
  // The writer's header is a multiple of 256 bytes and ends with "##}\n".
  write_volume(tmp()("w.inr"), v);
  std::string w = read_file_text(tmp()("w.inr"));
  std::size_t end = w.find("##}\n");
  REQUIRE(end != std::string::npos);
  CHECK((end + 4) % 256 == 0);
  CHECK(w.size() == end + 4 + 8);
}

TEST_CASE("raw_json: hand-written sidecar with big-endian data, header bytes and a data_file") {
  write_bytes(tmp()("payload.dat"), {0x99, 0x00, 0x01, 0x00, 0x02, 0xff, 0xff});
  write_text(tmp()("side.json"),
             "{\"dims\": [3, 1, 1], \"spacing\": [1, 2, 3], \"origin\": [4, 5, 6],\n"
             " \"direction\": [0, -1, 0, 1, 0, 0, 0, 0, 1], \"dtype\": \"uint16\", \"byte_order\": \"big\",\n"
             " \"data_file\": \"payload.dat\", \"header_bytes\": 1}");
  AnyVolume v = read_volume(tmp()("side.json"));
  REQUIRE(std::holds_alternative<Volume<std::uint16_t>>(v));
  CHECK(std::get<Volume<std::uint16_t>>(v).data == std::vector<std::uint16_t>{1, 2, 65535});
  CHECK(grid_of(v).direction.col(0) == Vec3{0, 1, 0});
  CHECK(grid_of(v).origin == Vec3{4, 5, 6});
  write_text(tmp()("nodt.json"), "{\"dims\": [3, 1, 1]}");
  CHECK_THROWS_WITH_AS(read_volume(tmp()("nodt.json")), doctest::Contains("missing \"dtype\""), Error);
  write_text(tmp()("baddt.json"), "{\"dims\": [3, 1, 1], \"dtype\": \"complex64\"}");
  CHECK_THROWS_WITH_AS(read_volume(tmp()("baddt.json")), doctest::Contains("unsupported dtype \"complex64\""), Error);
}

// ==== JSON =========================================================================================

TEST_CASE("json: numbers round-trip exactly, strings escape, objects keep insertion order") {
  std::mt19937_64 rng(42);
  Json arr = Json::array();
  std::vector<double> want;
  for (int i = 0; i < 2000; ++i) {
    std::uint64_t bits = rng();
    double d;
    std::memcpy(&d, &bits, 8);
    if (!std::isfinite(d)) continue;
    want.push_back(d);
    arr.push_back(d);
  }
  for (double d : {0.1, 1.0 / 3.0, -0.0, 5e-324, 1.7976931348623157e308, 123456789012345678.0}) {
    want.push_back(d);
    arr.push_back(d);
  }
  Json back = Json::parse(arr.dump(2));
  REQUIRE(back.size() == want.size());
  for (std::size_t i = 0; i < want.size(); ++i) {
    double g = back[i].as_number();
    CHECK(std::memcmp(&g, &want[i], 8) == 0);
  }
  CHECK(format_double_exact(0.1) == "0.1");
  CHECK(format_double_exact(1.25) == "1.25");

  Json o = Json::object();
  o.set("zeta", 1);
  o.set("alpha", "tab\there \"quoted\" back\\slash \x01 line\nend");
  o.set("mid", Json::array({true, nullptr, 2.5}));
  o.set("zeta", 3);  // replaces in place
  Json p = Json::parse(o.dump(2));
  CHECK(p == o);
  REQUIRE(p.members().size() == 3);
  CHECK(p.members()[0].first == "zeta");
  CHECK(p.members()[1].first == "alpha");
  CHECK(p.at("zeta").as_number() == 3);
  CHECK(o.dump(-1) == "{\"zeta\":3,\"alpha\":\"tab\\there \\\"quoted\\\" back\\\\slash \\u0001 line\\nend\","
                      "\"mid\":[true,null,2.5]}");
  CHECK(Json::parse("\"\\u00e9\\ud83d\\ude00\\/\"").as_string() == "\xc3\xa9\xf0\x9f\x98\x80/");
}

TEST_CASE("json: parse errors carry line and column") {
  auto msg = [](const std::string& text) {
    try {
      Json::parse(text, "cfg.json");
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  CHECK(msg("{\n  \"a\": 1,\n  \"b\" 2\n}") == "cfg.json:3:7: unexpected '2', expected ':'");
  CHECK(msg("[1, 2,]").find("cfg.json:1:7: unexpected ']'") == 0);
  CHECK(msg("{\"a\": 1, \"a\": 2}").find("cfg.json:1:10: duplicate key \"a\"") == 0);
  CHECK(msg("[1] x").find("after the JSON value") != std::string::npos);
  CHECK(msg("01").find("leading zero") != std::string::npos);
  CHECK(msg("\"abc").find("unterminated string") != std::string::npos);
  CHECK(msg("tru").find("invalid literal") != std::string::npos);
  CHECK(msg("1e999").find("out of range") != std::string::npos);
  CHECK(msg(std::string(600, '[') + std::string(600, ']')).find("nesting deeper") != std::string::npos);
  CHECK_THROWS_AS(Json(std::nan("")).dump(), Error);
  CHECK_THROWS_WITH_AS(Json::parse("{}").at("x"), "json: missing key 'x'", Error);
  CHECK_THROWS_AS(Json::parse("\"s\"").as_number(), Error);
}

// ==== bad input through the CLI =====================================================================

TEST_CASE("cli: bad input gets exit code 2, one line naming the file and the problem, and no output") {
  const std::string good = tmp()("good.nii");
  write_volume(good, test_volume<std::int16_t>(oblique_grid(), 31));

  check_bad_input(tmp()("missing.nii"), "cannot open");

  auto bytes = read_file_bytes(good);
  bytes.resize(bytes.size() - 50);
  write_bytes(tmp()("truncated.nii"), bytes);
  check_bad_input(tmp()("truncated.nii"), "truncated file");
  write_volume(tmp()("good.nii.gz"), test_volume<std::int16_t>(oblique_grid(), 32));
  auto gz = read_file_bytes(tmp()("good.nii.gz"));
  gz.resize(gz.size() / 2);
  write_bytes(tmp()("truncated.nii.gz"), gz);
  check_bad_input(tmp()("truncated.nii.gz"), "truncated");
  write_text(tmp()("truncz.mha"), "NDims = 3\nDimSize = 100 100 100\nElementType = MET_UCHAR\n"
                                  "CompressedData = True\nElementDataFile = LOCAL\nxx");
  check_bad_input(tmp()("truncz.mha"), "truncated file");
  bytes.resize(200);
  write_bytes(tmp()("tiny.nii"), bytes);
  check_bad_input(tmp()("tiny.nii"), "truncated file");

  write_text(tmp()("magic.nii"), std::string(400, 'x'));
  check_bad_input(tmp()("magic.nii"), "wrong magic");
  write_text(tmp()("magic.mha"), "hello world\n");
  check_bad_input(tmp()("magic.mha"), "wrong magic");
  write_text(tmp()("magic.nrrd"), "NRRX0004\n");
  check_bad_input(tmp()("magic.nrrd"), "wrong magic");
  write_text(tmp()("magic.inr"), "#INRIMAGE-5#{\n");
  check_bad_input(tmp()("magic.inr"), "wrong magic");

  NiftiBuilder rgb(2, 2, 2, 128, 24);
  rgb.append(std::vector<std::uint8_t>(24, 1));
  write_bytes(tmp()("rgb.nii"), rgb.b);
  check_bad_input(tmp()("rgb.nii"), "unsupported NIfTI datatype 128");
  write_text(tmp()("cplx.mha"), "NDims = 3\nDimSize = 1 1 1\nElementType = MET_FLOAT_ARRAY\nElementDataFile = LOCAL\n");
  check_bad_input(tmp()("cplx.mha"), "unsupported ElementType 'MET_FLOAT_ARRAY'");

  auto mha = [](const std::string& name, const std::string& dims, const std::string& spacing) {
    write_text(tmp()(name), "NDims = 3\nDimSize = " + dims + "\nElementSpacing = " + spacing +
                                "\nElementType = MET_UCHAR\nElementDataFile = LOCAL\n" + std::string(8, 'a'));
  };
  mha("overflow.mha", "4294967296 4294967296 4294967296", "1 1 1");
  check_bad_input(tmp()("overflow.mha"), "dimensions overflow");
  mha("huge.mha", "100000 100000 100000", "1 1 1");
  check_bad_input(tmp()("huge.mha"), "exceed the memory limit");
  mha("zero.mha", "2 2 2", "1 0 1");
  check_bad_input(tmp()("zero.mha"), "invalid spacing");
  mha("neg.mha", "2 2 2", "1 1 -0.5");
  check_bad_input(tmp()("neg.mha"), "invalid spacing");
  mha("nan.mha", "2 2 2", "nan 1 1");
  check_bad_input(tmp()("nan.mha"), "invalid spacing");
  mha("negdim.mha", "2 -2 2", "1 1 1");
  check_bad_input(tmp()("negdim.mha"), "invalid dimensions");

  NiftiBuilder nan_sp(2, 2, 2, 2, 8);  // NaN pixdim on the qform path
  nan_sp.pixdim(1, std::nanf(""), 1);
  nan_sp.qform(1, 0, 0, 0, 0, 0, 0);
  nan_sp.append(std::vector<std::uint8_t>(8, 1));
  write_bytes(tmp()("nan.nii"), nan_sp.b);
  check_bad_input(tmp()("nan.nii"), "invalid spacing");
  NiftiBuilder zero_sf(2, 2, 2, 2, 8);  // a zero sform column
  zero_sf.sform(1, {1, 0, 0, 0, 0, 0, 0, 0, 0, 0, 1, 0});
  zero_sf.append(std::vector<std::uint8_t>(8, 1));
  write_bytes(tmp()("zero.nii"), zero_sf.b);
  check_bad_input(tmp()("zero.nii"), "invalid spacing");
  NiftiBuilder huge(32767, 32767, 32767, 2, 8);
  write_bytes(tmp()("huge.nii"), huge.b);
  check_bad_input(tmp()("huge.nii"), "exceed the memory limit");

  write_text(tmp()("nodata.mhd"), "NDims = 3\nDimSize = 2 2 2\nElementType = MET_UCHAR\nElementDataFile = gone.raw\n");
  check_bad_input(tmp()("nodata.mhd"), "cannot open");
  write_text(tmp()("short.raw"), "abc");
  write_text(tmp()("short.json"), "{\"dims\": [2, 2, 2], \"dtype\": \"uint8\"}");
  check_bad_input(tmp()("short.raw"), "truncated file (expected 8 bytes of voxel data, found 3)");
  write_text(tmp()("broken.json"), "{\"dims\": [2, 2, 2],\n \"dtype\": uint8}");
  check_bad_input(tmp()("broken.json"), "broken.json:2:11: unexpected 'u'");
}

TEST_CASE("cli: info prints geometry, range and histogram; convert keeps the geometry and changes type") {
  Grid g = oblique_grid();
  Volume<std::int16_t> v(g);
  for (std::size_t i = 0; i < v.data.size(); ++i) v.data[i] = std::int16_t(int(i) * 10 - 500);  // -500 .. 540
  write_volume(tmp()("info.mha"), v);
  const auto r = run_vseg_split("info " + shell_quote(tmp()("info.mha")));
  CAPTURE(r.out);
  CHECK(r.code == 0);
  CHECK(r.out.find("dims:        7 x 5 x 3\n") != std::string::npos);
  CHECK(r.out.find("spacing:     0.5 x 0.5 x 1.25 mm\n") != std::string::npos);
  CHECK(r.out.find("origin:      -12.3457 45.678 9.87654 mm (LPS)\n") != std::string::npos);
  CHECK(r.out.find("type:        int16\n") != std::string::npos);
  CHECK(r.out.find("range:       -500 .. 540\n") != std::string::npos);
  // 105 values -500, -490, ..: ranks floor(p/100 * 104) = 1, 52, 102 -> -490, 20, 520
  CHECK(r.out.find("percentiles: p1 = -490  p50 = 20  p99 = 520\n") != std::string::npos);
  CHECK(r.out.find("histogram:   10 bins") != std::string::npos);

  Volume<float> fv = test_volume<float>(g, 33);  // holds NaN, +-inf, denormals, +-FLT_MAX
  write_volume(tmp()("info_f.nii"), fv);
  const auto rf = run_vseg_split("info " + shell_quote(tmp()("info_f.nii")));
  CAPTURE(rf.out);
  CHECK(rf.code == 0);
  CHECK(rf.out.find("non-finite:  2 voxels") != std::string::npos);
  CHECK(rf.out.find("range:       -3.40282e+38 .. 3.40282e+38\n") != std::string::npos);

  const auto c = run_vseg_split("convert " + shell_quote(tmp()("info.mha")) + " " + shell_quote(tmp()("conv.nii.gz")) + " --type float32");
  CHECK(c.code == 0);
  AnyVolume back = read_volume(tmp()("conv.nii.gz"));
  REQUIRE(std::holds_alternative<Volume<float>>(back));
  CHECK(grid_of(back).same_geometry(g));
  CHECK(std::get<Volume<float>>(back).data[3] == -470.0f);

  const auto bad = run_vseg_split("convert " + shell_quote(tmp()("info.mha")) + " " + shell_quote(tmp()("conv.stl")));
  CHECK(bad.code == 2);
  CHECK(bad.err.find("unsupported output format") != std::string::npos);
  CHECK_FALSE(fs::exists(tmp()("conv.stl")));
  const auto badtype = run_vseg_split("convert " + shell_quote(tmp()("info.mha")) + " " + shell_quote(tmp()("conv2.nii")) + " --type int64");
  CHECK(badtype.code == 2);
  CHECK_FALSE(fs::exists(tmp()("conv2.nii")));
  // A write that fails at the last step (the final name is a directory, so the rename
  // fails): no temporary remains, and for .mhd the already written .raw is removed too.
  for (const char* name : {"blocked.nii", "blocked.mhd"}) {
    CAPTURE(name);
    fs::path sub = tmp().dir / "blocked";
    fs::remove_all(sub);
    fs::create_directories(sub / name);
    const auto fr = run_vseg_split("convert " + shell_quote(tmp()("info.mha")) + " " + shell_quote((sub / name).string()));
    CHECK(fr.code == 2);
    CHECK(count_lines(fr.err) == 1);
    CHECK(fr.err.find("cannot rename") != std::string::npos);
    std::vector<std::string> left;
    for (const auto& e : fs::directory_iterator(sub)) left.push_back(e.path().filename().string());
    CHECK(left == std::vector<std::string>{name});
  }
  // Output into a folder that does not exist: error, and nothing anywhere.
  const auto nodir = run_vseg_split("convert " + shell_quote(tmp()("info.mha")) + " " + shell_quote(tmp()("nodir/x.mhd")));
  CHECK(nodir.code == 2);
  CHECK(count_lines(nodir.err) == 1);
  CHECK_FALSE(fs::exists(tmp()("nodir")));
}

// ==== real data (when tools/get_sample_data has fetched it) =========================================

TEST_CASE("real data: the ITK T1 MRI NIfTI reads with its known geometry and round-trips through every writer" *
          doctest::skip(vseg::testing::skip_unless(!vseg::testing::sample_data("KmeansTest_T1UCharRaw.nii.gz").empty(),
                                                   "data/KmeansTest_T1UCharRaw.nii.gz (tools/get_sample_data)"))) {
  const std::string path = vseg::testing::sample_data("KmeansTest_T1UCharRaw.nii.gz");
  NiftiInfo info;
  AnyVolume v = read_nifti(path, &info);
  // Header facts of this file: datatype int16, sform_code 1 with RAS columns (-2,0,0),
  // (0,0,2), (0,3,0) and translation (0,-254,0); qform_code 2.
  CHECK(info.datatype == 4);
  CHECK(std::string(info.transform) == "sform");
  REQUIRE(std::holds_alternative<Volume<std::int16_t>>(v));
  const Grid& g = grid_of(v);
  CHECK(g.dims == std::array<std::int64_t, 3>{128, 128, 62});
  CHECK(g.spacing == Vec3{2, 2, 3});
  CHECK(g.origin == Vec3{0, 254, 0});
  CHECK(g.direction == Mat3{{1, 0, 0, 0, 0, -1, 0, 1, 0}});
  const auto& d = std::get<Volume<std::int16_t>>(v).data;
  CHECK(*std::min_element(d.begin(), d.end()) == 0);
  CHECK(*std::max_element(d.begin(), d.end()) == 255);
  for (const char* ext : kWriteExts) {
    std::string p = tmp()(std::string("real") + ext);
    CAPTURE(p);
    write_volume(p, v);
    check_identical(read_volume(p), std::get<Volume<std::int16_t>>(v));
  }
}
