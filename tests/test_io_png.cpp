// Tests of the PNG writer: chunk layout, CRCs and the pixel rows decoded back with zlib.
#include <doctest/doctest.h>
#include <zlib.h>

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <vector>

#include "core/error.hpp"
#include "core/file_util.hpp"
#include "io/gzip.hpp"
#include "io/png.hpp"
#include "scratch_dir.hpp"

using namespace vseg;

namespace {
std::uint32_t be32(const std::uint8_t* p) { return std::uint32_t(p[0]) << 24 | p[1] << 16 | p[2] << 8 | p[3]; }
}  // namespace

TEST_CASE("encode_png: signature, IHDR/IDAT/IEND with valid CRCs, rows decode to the pixels") {
  for (int ch : {1, 3}) {
    CAPTURE(ch);
    const int w = 7, h = 5;
    std::vector<std::uint8_t> px(std::size_t(w * h * ch));
    for (std::size_t i = 0; i < px.size(); ++i) px[i] = std::uint8_t(i * 37 + 11);
    std::vector<std::uint8_t> f = encode_png(w, h, ch, px);
    const std::uint8_t sig[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
    REQUIRE(f.size() > 8 + 25 + 12 + 12);
    CHECK(std::equal(sig, sig + 8, f.begin()));
    std::size_t pos = 8;
    std::vector<std::string> types;
    std::vector<std::uint8_t> idat;
    while (pos + 12 <= f.size()) {
      const std::uint32_t len = be32(&f[pos]);
      const std::string type(reinterpret_cast<const char*>(&f[pos + 4]), 4);
      types.push_back(type);
      const std::uint32_t crc = be32(&f[pos + 8 + len]);
      CHECK(crc == std::uint32_t(crc32(0, &f[pos + 4], len + 4)));
      if (type == "IHDR") {
        CHECK(be32(&f[pos + 8]) == std::uint32_t(w));
        CHECK(be32(&f[pos + 12]) == std::uint32_t(h));
        CHECK(f[pos + 16] == 8);
        CHECK(f[pos + 17] == (ch == 1 ? 0 : 2));
      }
      if (type == "IDAT") idat.insert(idat.end(), f.begin() + std::ptrdiff_t(pos + 8), f.begin() + std::ptrdiff_t(pos + 8 + len));
      pos += 12 + len;
    }
    CHECK(pos == f.size());
    CHECK(types == std::vector<std::string>{"IHDR", "IDAT", "IEND"});
    std::vector<std::uint8_t> raw = zlib_decompress(idat.data(), idat.size(), "idat");
    REQUIRE(raw.size() == std::size_t(h * (1 + w * ch)));
    for (int y = 0; y < h; ++y) {
      CHECK(raw[std::size_t(y * (1 + w * ch))] == 0);
      for (int x = 0; x < w * ch; ++x) CHECK(raw[std::size_t(y * (1 + w * ch) + 1 + x)] == px[std::size_t(y * w * ch + x)]);
    }
  }
}

TEST_CASE("write_png: bad sizes throw naming the file, nothing is left behind") {
  namespace fs = std::filesystem;
  const std::string p = (vseg::testing::temp_path("vseg_test_png_bad.png")).string();
  fs::remove(p);
  try {
    write_png(p, 4, 4, 1, std::vector<std::uint8_t>(15));
    FAIL("no throw");
  } catch (const Error& e) {
    CHECK(std::string(e.what()).find(p) != std::string::npos);
  }
  CHECK(!fs::exists(p));
  CHECK_THROWS_AS(encode_png(4, 4, 2, std::vector<std::uint8_t>(32)), Error);
  write_png(p, 2, 1, 3, {255, 0, 0, 0, 255, 0});
  CHECK(read_file_bytes(p).size() > 40);
  fs::remove(p);
}
