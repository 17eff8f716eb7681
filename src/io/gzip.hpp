// zlib wrappers: gzip (RFC 1952) files and raw zlib (RFC 1950) streams.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

namespace vseg {

bool is_gzip(const std::uint8_t* data, std::size_t n);  // starts with 1f 8b
// Decompresses a gzip stream (also concatenated members); `what` names the source in errors.
std::vector<std::uint8_t> gunzip(const std::uint8_t* data, std::size_t n, const std::string& what);
std::vector<std::uint8_t> gzip(const std::uint8_t* data, std::size_t n, int level = 6);
// zlib-format (deflate with zlib header), as VTK and MetaImage use.
std::vector<std::uint8_t> zlib_compress(const std::uint8_t* data, std::size_t n, int level = 6);
// expected_size: the decompressed size when known (0 = unknown, grow as needed).
std::vector<std::uint8_t> zlib_decompress(const std::uint8_t* data, std::size_t n, const std::string& what,
                                          std::size_t expected_size = 0);

// Reads a file and gunzips it when it starts with the gzip magic.
std::vector<std::uint8_t> read_maybe_gzipped(const std::string& path);

}  // namespace vseg
