// PNG encoder: signature, IHDR, one IDAT (zlib stream of filter-0 rows), IEND.
#include "io/png.hpp"

#include <zlib.h>

#include <string>

#include "core/error.hpp"
#include "core/file_util.hpp"
#include "io/gzip.hpp"

namespace vseg {

namespace {

void put_u32(std::vector<std::uint8_t>& o, std::uint32_t v) {
  o.push_back(std::uint8_t(v >> 24));
  o.push_back(std::uint8_t(v >> 16));
  o.push_back(std::uint8_t(v >> 8));
  o.push_back(std::uint8_t(v));
}

// Chunk = length, type, data, CRC-32 over type and data.
void put_chunk(std::vector<std::uint8_t>& o, const char type[4], const std::vector<std::uint8_t>& data) {
  put_u32(o, std::uint32_t(data.size()));
  const std::size_t start = o.size();
  o.insert(o.end(), type, type + 4);
  o.insert(o.end(), data.begin(), data.end());
  uLong crc = crc32(0L, Z_NULL, 0);
  crc = crc32(crc, o.data() + start, uInt(o.size() - start));
  put_u32(o, std::uint32_t(crc));
}

}  // namespace

std::vector<std::uint8_t> encode_png(int width, int height, int channels, const std::vector<std::uint8_t>& pixels) {
  if (width <= 0 || height <= 0 || (channels != 1 && channels != 3))
    throw Error("encode_png: need width, height > 0 and 1 or 3 channels, got " + std::to_string(width) + "x" +
                std::to_string(height) + "x" + std::to_string(channels));
  const std::size_t row = std::size_t(width) * std::size_t(channels);
  if (pixels.size() != row * std::size_t(height))
    throw Error("encode_png: " + std::to_string(pixels.size()) + " pixel bytes for " + std::to_string(width) + "x" +
                std::to_string(height) + "x" + std::to_string(channels));
  std::vector<std::uint8_t> out = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  std::vector<std::uint8_t> ihdr;
  put_u32(ihdr, std::uint32_t(width));
  put_u32(ihdr, std::uint32_t(height));
  ihdr.push_back(8);                           // bit depth
  ihdr.push_back(channels == 1 ? 0 : 2);       // colour type: grey / truecolour
  ihdr.push_back(0);                           // deflate
  ihdr.push_back(0);                           // adaptive filtering (each row's filter byte)
  ihdr.push_back(0);                           // no interlace
  put_chunk(out, "IHDR", ihdr);
  std::vector<std::uint8_t> raw;
  raw.reserve((row + 1) * std::size_t(height));
  for (int y = 0; y < height; ++y) {
    raw.push_back(0);  // filter type None
    raw.insert(raw.end(), pixels.begin() + std::ptrdiff_t(row * std::size_t(y)),
               pixels.begin() + std::ptrdiff_t(row * std::size_t(y + 1)));
  }
  put_chunk(out, "IDAT", zlib_compress(raw.data(), raw.size(), 6));
  put_chunk(out, "IEND", {});
  return out;
}

void write_png(const std::string& path, int width, int height, int channels, const std::vector<std::uint8_t>& pixels) {
  std::vector<std::uint8_t> bytes;
  try {
    bytes = encode_png(width, height, channels, pixels);
  } catch (const Error& e) {
    fail(path, e.what());
  }
  write_file_atomic(path, std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
}

}  // namespace vseg
