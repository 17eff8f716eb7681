// Tests of the parallel gzip writer (io/gzip gzip_members) and of multi-member .nii.gz
// files (io/nifti): every level reads back exactly, the bytes do not depend on the thread
// count, the members are independent gzip streams.
#include <doctest/doctest.h>
#include <omp.h>
#include <unistd.h>

#include <filesystem>
#include <random>

#include "core/file_util.hpp"
#include "io/gzip.hpp"
#include "io/nifti.hpp"
#include "io/volume_io.hpp"

using namespace vseg;
namespace fs = std::filesystem;

namespace {

std::vector<std::uint8_t> members_of(const std::vector<std::uint8_t>& data, int level, std::size_t piece,
                                     std::size_t* count = nullptr) {
  std::vector<std::uint8_t> out;
  std::size_t n = 0;
  gzip_members(data.data(), data.size(), level, [&](const std::uint8_t* z, std::size_t k) {
    out.insert(out.end(), z, z + k);
    ++n;
  }, piece);
  if (count) *count = n;
  return out;
}

}  // namespace

TEST_CASE("gzip_members: one member per piece, each a gzip stream; gunzip reads the whole; same bytes for 1 and 2 threads") {
  std::mt19937 rng(3);
  std::vector<std::uint8_t> data(100000);
  for (std::size_t i = 0; i < data.size(); ++i) data[i] = std::uint8_t(i % 251 < 120 ? rng() % 7 : i % 13);
  for (int level : {0, 1, 6, 9})
    for (std::size_t piece : {std::size_t(1000), std::size_t(4096), std::size_t(100000), std::size_t(1) << 22}) {
      CAPTURE(level);
      CAPTURE(piece);
      std::size_t count = 0;
      omp_set_num_threads(1);
      const std::vector<std::uint8_t> one = members_of(data, level, piece, &count);
      omp_set_num_threads(2);
      const std::vector<std::uint8_t> two = members_of(data, level, piece);
      CHECK(one == two);
      CHECK(count == (data.size() + piece - 1) / piece);
      CHECK(gunzip(one.data(), one.size(), "members") == data);
      // The first member alone is the first piece.
      std::vector<std::uint8_t> first;
      gzip_members(data.data(), std::min(piece, data.size()), level,
                   [&](const std::uint8_t* z, std::size_t k) { first.insert(first.end(), z, z + k); }, piece);
      CHECK(gunzip(first.data(), first.size(), "first") ==
            std::vector<std::uint8_t>(data.begin(), data.begin() + std::ptrdiff_t(std::min(piece, data.size()))));
    }
  std::size_t count = 0;
  const std::vector<std::uint8_t> empty = members_of({}, 6, 1000, &count);
  CHECK(count == 1);
  CHECK(gunzip(empty.data(), empty.size(), "empty").empty());
  CHECK_THROWS_AS(members_of(data, 10, 1000), Error);
  CHECK_THROWS_AS(members_of(data, 1, 0), Error);
}

TEST_CASE("write_nifti: every gzip level reads back the same voxels and geometry, in several members") {
  const fs::path d = fs::temp_directory_path() / ("vseg_scale_outputs_" + std::to_string(::getpid()));
  fs::create_directories(d);
  Volume<float> v(160, 120, 70);  // 5.4 MB of voxels: two members of 4 MiB and the header's
  v.spacing = {0.5, 0.6, 0.8};
  v.origin = {1, -2, 3};
  std::mt19937 rng(1);
  for (float& x : v.data) x = float(rng() % 4000) - 1000.f;
  std::vector<std::uintmax_t> sizes;
  for (int level : {0, 1, 9}) {
    CAPTURE(level);
    NiftiWriteOptions o;
    o.gzip_level = level;
    const std::string path = (d / ("v" + std::to_string(level) + ".nii.gz")).string();
    write_nifti(path, v, o);
    const auto bytes = read_file_bytes(path);
    std::size_t magic = 0;  // gzip member headers (1f 8b 08) in the file: at least 3 members
    for (std::size_t i = 0; i + 2 < bytes.size(); ++i) magic += bytes[i] == 0x1f && bytes[i + 1] == 0x8b && bytes[i + 2] == 8;
    CHECK(magic >= 3);
    const AnyVolume r = read_volume(path);
    REQUIRE(std::holds_alternative<Volume<float>>(r));
    const Volume<float>& back = std::get<Volume<float>>(r);
    CHECK(back.same_geometry(v));
    CHECK(std::equal(back.data.begin(), back.data.end(), v.data.begin()));
    sizes.push_back(fs::file_size(path));
  }
  CHECK(sizes[0] > v.data.size() * 4);
  CHECK(sizes[2] <= sizes[1]);
  NiftiWriteOptions bad;
  bad.gzip_level = 12;
  CHECK_THROWS_AS(write_nifti((d / "bad.nii.gz").string(), v, bad), Error);
  CHECK_FALSE(fs::exists(d / "bad.nii.gz"));
  fs::remove_all(d);
}
