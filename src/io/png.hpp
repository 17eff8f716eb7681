// Minimal PNG writer (RFC 2083 / ISO 15948): 8-bit greyscale or RGB, no interlace, filter
// type 0 (None) on every row, one IDAT chunk compressed with zlib (io/gzip.hpp), CRC-32 from
// zlib. Enough for figures and slice previews.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

namespace vseg {

// pixels: width*height grey values (row-major, top row first) or width*height*3 RGB triples.
// channels: 1 (grey) or 3 (RGB). Written atomically; throws Error naming the path.
void write_png(const std::string& path, int width, int height, int channels, const std::vector<std::uint8_t>& pixels);

// The encoded file, for tests and in-memory use.
std::vector<std::uint8_t> encode_png(int width, int height, int channels, const std::vector<std::uint8_t>& pixels);

}  // namespace vseg
