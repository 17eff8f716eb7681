// zlib wrappers: gzip (RFC 1952) files and raw zlib (RFC 1950) streams.
#pragma once
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace vseg {

bool is_gzip(const std::uint8_t* data, std::size_t n);  // starts with 1f 8b
// Decompresses a gzip stream (also concatenated members); `what` names the source in errors.
// max_out > 0: a stream that inflates beyond max_out bytes is an error, raised once max_out
// bytes are out (a gzip bomb stops there instead of filling memory).
std::vector<std::uint8_t> gunzip(const std::uint8_t* data, std::size_t n, const std::string& what,
                                 std::size_t max_out = 0);
// The first max_out (> 0) bytes of the inflated stream, or all of it when shorter; the rest
// is not inflated (to read a header before deciding how much data it declares).
std::vector<std::uint8_t> gunzip_prefix(const std::uint8_t* data, std::size_t n, const std::string& what,
                                        std::size_t max_out);
std::vector<std::uint8_t> gzip(const std::uint8_t* data, std::size_t n, int level = 6);
// Parallel gzip: `data` cut into pieces of member_bytes, each deflated at `level` (0 stored
// .. 9) into its own gzip member (RFC 1952 lets a file hold several; zlib's gzread, Python's
// gzip and our gunzip read them as one stream), OpenMP over the pieces, handed to `sink` in
// order a batch at a time (memory: one batch of compressed pieces). The bytes do not depend
// on the thread count. n = 0 gives one empty member.
void gzip_members(const std::uint8_t* data, std::size_t n, int level,
                  const std::function<void(const std::uint8_t*, std::size_t)>& sink,
                  std::size_t member_bytes = std::size_t(4) << 20);
// zlib-format (deflate with zlib header), as VTK and MetaImage use.
std::vector<std::uint8_t> zlib_compress(const std::uint8_t* data, std::size_t n, int level = 6);
// expected_size: the decompressed size when known (0 = unknown, grow as needed); a stream
// that inflates beyond it is an error, raised once expected_size bytes are out.
std::vector<std::uint8_t> zlib_decompress(const std::uint8_t* data, std::size_t n, const std::string& what,
                                          std::size_t expected_size = 0);

// Reads a file and gunzips it when it starts with the gzip magic.
std::vector<std::uint8_t> read_maybe_gzipped(const std::string& path);

}  // namespace vseg
