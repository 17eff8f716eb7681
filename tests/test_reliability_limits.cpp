// Resource limits of the readers (issue 16): headers that claim more voxels than the file
// can hold are refused before allocation, compressed data stop at the declared size (gzip
// bombs), and a detached data file that is /dev/zero, a FIFO or any non-regular file is
// refused without being opened, while only the declared bytes of a regular one are read.
#include <doctest/doctest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "cli_runner.hpp"
#include "core/file_util.hpp"
#include "core/memory.hpp"
#include "error_of.hpp"
#include "io/gzip.hpp"
#include "io/raw_json.hpp"
#include "io/volume_io.hpp"
#include "volume/volume.hpp"
#include "scratch_dir.hpp"

using namespace vseg;
using vseg::testing::Scratch;
using vseg::testing::error_of;
namespace fs = std::filesystem;

namespace {

void write_bytes(const std::string& path, const std::vector<std::uint8_t>& b) {
  std::ofstream(path, std::ios::binary).write(reinterpret_cast<const char*>(b.data()), std::streamsize(b.size()));
}
void write_text(const std::string& path, const std::string& t) { std::ofstream(path, std::ios::binary) << t; }
std::vector<std::uint8_t> bytes_of(const std::string& s) { return {s.begin(), s.end()}; }

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

Volume<std::uint8_t> small_volume() {
  Volume<std::uint8_t> v(4, 3, 2);
  for (std::size_t i = 0; i < v.data.size(); ++i) v.data[i] = std::uint8_t(i);
  return v;
}

// The detached headers of each format, naming `data` as their data file (24 uint8 voxels).
std::vector<std::pair<std::string, std::string>> detached_headers(const std::string& data) {
  return {
      {"h.mhd", "ObjectType = Image\nNDims = 3\nDimSize = 4 3 2\nElementType = MET_UCHAR\nElementDataFile = " + data + "\n"},
      {"h.nhdr", "NRRD0004\ntype: uint8\ndimension: 3\nsizes: 4 3 2\nencoding: raw\ndata file: " + data + "\n\n"},
      {"h.json", "{\"format\": \"vseg-raw\", \"dims\": [4, 3, 2], \"dtype\": \"uint8\", \"data_file\": \"" + data + "\"}"},
  };
}

}  // namespace

TEST_CASE("a FIFO, /dev/zero or a directory is refused by name, unopened (no hang, no endless read)") {
  Scratch tmp("vseg_limits");
  const std::string fifo = tmp("fifo.raw");
  REQUIRE(::mkfifo(fifo.c_str(), 0600) == 0);
  CHECK(error_of([&] { read_file_bytes(fifo); }) == fifo + ": is a FIFO, not a regular file");
  CHECK(error_of([&] { read_file_bytes("/dev/zero"); }) == "/dev/zero: is a device, not a regular file");
  CHECK(error_of([&] { read_file_bytes(tmp.dir.string()); }) == tmp.dir.string() + ": is a directory, not a file");
  CHECK(error_of([&] { read_file_range("/dev/zero", 0, 24); }) == "/dev/zero: is a device, not a regular file");
  CHECK(error_of([&] { read_file_range(fifo, 0, 24); }) == fifo + ": is a FIFO, not a regular file");

  for (const std::string& data : {std::string("/dev/zero"), fifo}) {
    for (const auto& [name, text] : detached_headers(data)) {
      CAPTURE(name);
      write_text(tmp(name), text);
      const std::string e = error_of([&] { read_volume(tmp(name)); });
      CHECK(contains(e, data == fifo ? "is a FIFO, not a regular file" : "is a device, not a regular file"));
    }
  }
  // A FIFO named as the volume itself.
  const std::string fnii = tmp("pipe.nii");
  REQUIRE(::mkfifo(fnii.c_str(), 0600) == 0);
  CHECK(error_of([&] { read_volume(fnii); }) == fnii + ": is a FIFO, not a regular file");
}

TEST_CASE("detached data: only the declared bytes of a regular file are read; short files are truncated") {
  Scratch tmp("vseg_limits");
  std::vector<std::uint8_t> data(24 + 1000);  // the 24 voxels, then bytes nobody declared
  for (std::size_t i = 0; i < data.size(); ++i) data[i] = std::uint8_t(i);
  write_bytes(tmp("d.raw"), data);
  for (const auto& [name, text] : detached_headers("d.raw")) {
    CAPTURE(name);
    write_text(tmp(name), text);
    auto v = std::get<Volume<std::uint8_t>>(read_volume(tmp(name)));
    CHECK(v.data == small_volume().data);
  }
  CHECK(read_file_range(tmp("d.raw"), 1000, 24).size() == 24);
  CHECK(read_file_range(tmp("d.raw"), 1000, 24)[0] == std::uint8_t(1000 % 256));
  write_bytes(tmp("d.raw"), std::vector<std::uint8_t>(20));
  for (const auto& [name, text] : detached_headers("d.raw")) {
    CAPTURE(name);
    CHECK(contains(error_of([&] { read_volume(tmp(name)); }), "truncated file"));
  }
}

TEST_CASE("headers claiming 2^40 voxels are refused before allocation, in every format with a header") {
  Scratch tmp("vseg_limits");
  // NIfTI: dims 32767 x 32767 x 1024 (2^40 voxels and more) patched into a valid file.
  write_volume(tmp("v.nii"), small_volume());
  std::vector<std::uint8_t> nii = read_file_bytes(tmp("v.nii"));
  const std::int16_t dims[4] = {3, 32767, 32767, 1024};
  std::memcpy(nii.data() + 40, dims, sizeof dims);
  write_bytes(tmp("big.nii"), nii);
  write_bytes(tmp("big.nii.gz"), gzip(nii.data(), nii.size()));
  write_text(tmp("big.mha"), "ObjectType = Image\nNDims = 3\nDimSize = 1024 1024 1048576\nElementType = MET_UCHAR\n"
                             "ElementDataFile = LOCAL\n0123");
  write_text(tmp("bigz.mha"), "ObjectType = Image\nNDims = 3\nDimSize = 1024 1024 1048576\nElementType = MET_UCHAR\n"
                              "CompressedData = True\nElementDataFile = LOCAL\n0123");
  write_text(tmp("big.nrrd"), "NRRD0004\ntype: uint8\ndimension: 3\nsizes: 1024 1024 1048576\nencoding: raw\n\n0123");
  write_text(tmp("bigz.nrrd"), "NRRD0004\ntype: uint8\ndimension: 3\nsizes: 1024 1024 1048576\nencoding: gzip\n\n");
  {
    auto z = gzip(nullptr, 0);
    std::ofstream(tmp("bigz.nrrd"), std::ios::app | std::ios::binary).write(reinterpret_cast<const char*>(z.data()), std::streamsize(z.size()));
  }
  write_text(tmp("big.json"), "{\"format\": \"vseg-raw\", \"dims\": [1024, 1024, 1048576], \"dtype\": \"uint8\"}");
  write_text(tmp("big.raw"), "0123");
  std::string inr = "#INRIMAGE-4#{\nXDIM=1024\nYDIM=1024\nZDIM=1048576\nVDIM=1\nTYPE=unsigned fixed\nPIXSIZE=8 bits\nCPU=decm\n";
  inr += std::string(252 - inr.size(), '\n') + "##}\n";
  write_text(tmp("big.inr"), inr + "0123");
  for (const char* f : {"big.nii", "big.nii.gz", "big.mha", "bigz.mha", "big.nrrd", "bigz.nrrd", "big.json", "big.inr"}) {
    CAPTURE(f);
    const std::string e = error_of([&] { read_volume(tmp(f)); });
    CHECK(e != "<no error>");
    CHECK(contains(e, tmp(f).substr(0, tmp(f).rfind('.'))));  // names the file (or its .raw)
  }
}

TEST_CASE("gzip bombs: inflating stops at the declared size") {
  std::vector<std::uint8_t> zeros(50u << 20);  // 50 MiB of zeros: about 50 KB compressed
  const auto z = gzip(zeros.data(), zeros.size(), 9);
  CHECK(z.size() < zeros.size() / 500);
  CHECK(error_of([&] { gunzip(z.data(), z.size(), "bomb.gz", 4096); }) ==
        "bomb.gz: compressed data inflate beyond the 4096 bytes the header declares");
  CHECK(gunzip_prefix(z.data(), z.size(), "bomb.gz", 4096).size() == 4096);
  CHECK(gunzip(z.data(), z.size(), "bomb.gz", zeros.size()).size() == zeros.size());  // exactly: no error
  const auto zl = zlib_compress(zeros.data(), zeros.size(), 9);
  CHECK(error_of([&] { zlib_decompress(zl.data(), zl.size(), "bomb.zraw", 1000); }) ==
        "bomb.zraw: compressed data inflate beyond the 1000 bytes the header declares");

  Scratch tmp("vseg_limits");
  // A .nii.gz whose 24 declared voxels are followed by 50 MiB of zeros in the same stream.
  write_volume(tmp("v.nii"), small_volume());
  std::vector<std::uint8_t> nii = read_file_bytes(tmp("v.nii"));
  nii.insert(nii.end(), zeros.begin(), zeros.end());
  write_bytes(tmp("bomb.nii.gz"), gzip(nii.data(), nii.size(), 9));
  CHECK(std::get<Volume<std::uint8_t>>(read_volume(tmp("bomb.nii.gz"))).data == small_volume().data);
  // The same for .inr.gz.
  write_volume(tmp("v.inr"), small_volume());
  std::vector<std::uint8_t> inr = read_file_bytes(tmp("v.inr"));
  inr.insert(inr.end(), zeros.begin(), zeros.end());
  write_bytes(tmp("bomb.inr.gz"), gzip(inr.data(), inr.size(), 9));
  CHECK(std::get<Volume<std::uint8_t>>(read_volume(tmp("bomb.inr.gz"))).data == small_volume().data);
  // A header declaring more than 1032:1 of its compressed size: refused before inflating.
  inr.resize(256);
  const std::string h(inr.begin(), inr.end());
  std::string big = h;
  big.replace(big.find("XDIM=4"), 6, "XDIM=400000");
  write_bytes(tmp("claim.inr.gz"), gzip(reinterpret_cast<const std::uint8_t*>(big.data()), big.size(), 9));
  CHECK(contains(error_of([&] { read_volume(tmp("claim.inr.gz")); }), "compressed bytes cannot hold the"));
  // MetaImage with zlib data: the stream inflates beyond DimSize.
  {
    std::string mhd = "ObjectType = Image\nNDims = 3\nDimSize = 4 3 2\nElementType = MET_UCHAR\nCompressedData = True\n"
                      "ElementDataFile = LOCAL\n";
    std::vector<std::uint8_t> f = bytes_of(mhd);
    f.insert(f.end(), zl.begin(), zl.end());
    write_bytes(tmp("bomb.mha"), f);
    CHECK(contains(error_of([&] { read_volume(tmp("bomb.mha")); }), "inflate beyond the 24 bytes"));
  }
  // NRRD gzip: read as far as the 24 voxels.
  {
    std::vector<std::uint8_t> f = bytes_of("NRRD0004\ntype: uint8\ndimension: 3\nsizes: 4 3 2\nencoding: gzip\n\n");
    const Volume<std::uint8_t> sv = small_volume();
    std::vector<std::uint8_t> payload(sv.data.begin(), sv.data.end());
    payload.insert(payload.end(), zeros.begin(), zeros.end());
    const auto pz = gzip(payload.data(), payload.size(), 9);
    f.insert(f.end(), pz.begin(), pz.end());
    write_bytes(tmp("bomb.nrrd"), f);
    CHECK(std::get<Volume<std::uint8_t>>(read_volume(tmp("bomb.nrrd"))).data == small_volume().data);
  }
}

// ---- the memory ceiling (core/memory.hpp, --max-memory) ------------------------------------

TEST_CASE("memory ceiling: sizes parse, a request beyond the ceiling is an Error with the figures, nothing leaks") {
  CHECK(parse_memory_size("4G") == 4ull << 30);
  CHECK(parse_memory_size("512m") == 512ull << 20);
  CHECK(parse_memory_size("1.5GiB") == 3ull << 29);
  CHECK(parse_memory_size("2000000000") == 2000000000ull);
  CHECK(parse_memory_size("64KB") == 64ull << 10);
  for (const char* bad : {"", "G", "4X", "-1G", "0", "1e3", "4 G", "nan"})
    CHECK_MESSAGE(error_of([&] { parse_memory_size(bad); }).find("is not a memory size") != std::string::npos, bad);
  CHECK(format_bytes(1536ull << 20) == "1.5 GiB");
  CHECK(format_bytes(100) == "100 bytes");

  const std::uint64_t saved = memory_ceiling();
  CHECK(saved > 0);  // 80% of physical memory by default
  const std::uint64_t before = memory_in_use();
  set_memory_ceiling(64ull << 20);
  {
    Volume<float> fits(128, 128, 128);  // 8 MiB: counted
    CHECK(memory_in_use() == before + (8ull << 20));
    const std::string e = error_of([] { Volume<float> big(256, 256, 512); });  // 128 MiB
    CHECK(e.find("128.0 MiB") != std::string::npos);
    CHECK(e.find("ceiling of 64.0 MiB") != std::string::npos);
    CHECK(memory_in_use() == before + (8ull << 20));  // the refused request is not counted
  }
  CHECK(memory_in_use() == before);  // released with the volume
  set_memory_ceiling(saved);
}

TEST_CASE("--max-memory: a command whose arrays exceed it exits 2 with the figures and writes nothing") {
  Scratch tmp("vseg_limits");
  const std::string out = tmp("sphere.nii.gz");
  auto r = vseg::testing::run_vseg("phantom sphere --size 256 --max-memory 32M -q -o " + vseg::testing::shell_quote(out));
  CHECK(r.code == 2);
  CHECK(r.out.find("out of memory") != std::string::npos);
  CHECK(r.out.find("ceiling of 32.0 MiB") != std::string::npos);
  CHECK(!fs::exists(out));
  r = vseg::testing::run_vseg("phantom sphere --size 16 --max-memory 12Q -q -o " + vseg::testing::shell_quote(out));
  CHECK(r.code == 2);
  CHECK(r.out.find("--max-memory: '12Q' is not a memory size") != std::string::npos);
  r = vseg::testing::run_vseg("phantom sphere --size 16 --max-memory 64M -q -o " + vseg::testing::shell_quote(out));
  CHECK(r.code == 0);
  CHECK(fs::exists(out));
}

TEST_CASE(".inv3: a gzip'd archive inflating beyond a third of the memory left under the ceiling is refused") {
  Scratch tmp("vseg_limits");
  const std::vector<std::uint8_t> zeros(std::size_t(48) << 20, 0);  // 48 MiB of zeros: ~48 KB compressed
  const std::vector<std::uint8_t> bomb = gzip(zeros.data(), zeros.size(), 9);
  CHECK(bomb.size() < (std::size_t(1) << 20));
  write_bytes(tmp("bomb.inv3"), bomb);
  const std::uint64_t saved = memory_ceiling();
  set_memory_ceiling(std::uint64_t(60) << 20);  // a third of it: 20 MiB
  const std::string e = error_of([&] { read_volume(tmp("bomb.inv3")); });
  set_memory_ceiling(saved);
  CHECK(e.find("bomb.inv3: the archive inflates beyond") != std::string::npos);
  CHECK(e.find("(--max-memory)") != std::string::npos);
  // Under the default ceiling the same file inflates and is then refused for what it is.
  const std::string e2 = error_of([&] { read_volume(tmp("bomb.inv3")); });
  CHECK(e2.find("not an InVesalius project") != std::string::npos);
}
