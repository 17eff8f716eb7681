#include "io/gzip.hpp"

#include <omp.h>
#include <zlib.h>

#include <algorithm>

#include "core/error.hpp"
#include "core/file_util.hpp"

namespace vseg {
namespace {

// window_bits: 15 + 16 = gzip, 15 = zlib; + 32 = auto-detect on inflate.
// limit > 0: at most `limit` bytes of output; a stream that inflates beyond them stops there
// with an error (stop_at_limit false) or is cut there (true: the caller wants a prefix).
std::vector<std::uint8_t> inflate_all(const std::uint8_t* data, std::size_t n, int window_bits,
                                      const std::string& what, std::size_t expected, std::size_t limit = 0,
                                      bool stop_at_limit = false) {
  std::size_t first = expected ? expected : std::max<std::size_t>(n * 4, 1024);
  if (limit) first = std::min(first, limit);
  std::vector<std::uint8_t> out(first);
  z_stream s{};
  if (inflateInit2(&s, window_bits) != Z_OK) fail(what, "zlib initialisation failed");
  s.next_in = const_cast<Bytef*>(data);
  std::size_t in_left = n, produced = 0;
  int rc = Z_OK;
  for (;;) {
    if (produced == out.size()) {
      if (limit && produced >= limit) {
        // Room for one more byte tells whether the stream goes on.
        std::uint8_t probe;
        s.next_out = &probe;
        s.avail_out = 1;
        s.avail_in = uInt(std::min<std::size_t>(in_left, 1u << 30));
        const uInt before = s.avail_in;
        int r2 = inflate(&s, Z_NO_FLUSH);
        in_left -= before - s.avail_in;
        const bool more = s.avail_out == 0 ||
                          (r2 == Z_STREAM_END && in_left > 0 && (window_bits & 16) && s.next_in[0] == 0x1f);
        const char* msg = s.msg;
        inflateEnd(&s);
        if (!stop_at_limit && r2 != Z_OK && r2 != Z_STREAM_END && r2 != Z_BUF_ERROR)
          fail(what, std::string("corrupt compressed data (") + (msg ? msg : "zlib error") + ")");
        if (more && !stop_at_limit)
          fail(what, "compressed data inflate beyond the " + std::to_string(limit) + " bytes the header declares");
        out.resize(produced);
        return out;
      }
      out.resize(limit ? std::min(out.size() * 2, limit) : out.size() * 2);
    }
    uInt in_chunk = uInt(std::min<std::size_t>(in_left, 1u << 30));
    uInt out_chunk = uInt(std::min<std::size_t>(out.size() - produced, 1u << 30));
    s.avail_in = in_chunk;
    s.next_out = out.data() + produced;
    s.avail_out = out_chunk;
    rc = inflate(&s, Z_NO_FLUSH);
    in_left -= in_chunk - s.avail_in;
    produced += out_chunk - s.avail_out;
    if (rc == Z_STREAM_END) {
      // gzip files may hold several concatenated members.
      if (in_left > 0 && (window_bits & 16) && s.next_in[0] == 0x1f) {
        inflateReset(&s);
        continue;
      }
      break;
    }
    if (rc != Z_OK && rc != Z_BUF_ERROR) {
      inflateEnd(&s);
      fail(what, std::string("corrupt compressed data (") + (s.msg ? s.msg : "zlib error") + ")");
    }
    if (rc == Z_BUF_ERROR && in_left == 0 && s.avail_out != 0) {
      inflateEnd(&s);
      fail(what, "truncated compressed data");
    }
  }
  inflateEnd(&s);
  out.resize(produced);
  return out;
}

std::vector<std::uint8_t> deflate_all(const std::uint8_t* data, std::size_t n, int level, int window_bits) {
  z_stream s{};
  if (deflateInit2(&s, level, Z_DEFLATED, window_bits, 8, Z_DEFAULT_STRATEGY) != Z_OK)
    throw Error("zlib initialisation failed");
  std::vector<std::uint8_t> out(deflateBound(&s, uLong(n)) + 64);
  s.next_in = const_cast<Bytef*>(data);
  s.avail_in = uInt(n);
  s.next_out = out.data();
  s.avail_out = uInt(out.size());
  int rc = deflate(&s, Z_FINISH);
  std::size_t produced = out.size() - s.avail_out;
  deflateEnd(&s);
  if (rc != Z_STREAM_END) throw Error("zlib compression failed");
  out.resize(produced);
  return out;
}

}  // namespace

bool is_gzip(const std::uint8_t* data, std::size_t n) { return n >= 2 && data[0] == 0x1f && data[1] == 0x8b; }

std::vector<std::uint8_t> gunzip(const std::uint8_t* data, std::size_t n, const std::string& what,
                                 std::size_t max_out) {
  return inflate_all(data, n, 15 + 16, what, 0, max_out);
}
std::vector<std::uint8_t> gunzip_prefix(const std::uint8_t* data, std::size_t n, const std::string& what,
                                        std::size_t max_out) {
  return inflate_all(data, n, 15 + 16, what, 0, max_out, true);
}
std::vector<std::uint8_t> gzip(const std::uint8_t* data, std::size_t n, int level) {
  if (n > (std::size_t(1) << 31)) throw Error("gzip: buffer larger than 2 GiB not supported");
  return deflate_all(data, n, level, 15 + 16);
}
void gzip_members(const std::uint8_t* data, std::size_t n, int level,
                  const std::function<void(const std::uint8_t*, std::size_t)>& sink, std::size_t member_bytes) {
  if (level < 0 || level > 9) throw Error("gzip: level must be 0..9, got " + std::to_string(level));
  if (member_bytes == 0 || member_bytes > (std::size_t(1) << 30)) throw Error("gzip: member size must be 1 B .. 1 GiB");
  const std::size_t pieces = std::max<std::size_t>(1, (n + member_bytes - 1) / member_bytes);
  const std::size_t batch = std::size_t(2 * std::max(1, omp_get_max_threads()));
  std::vector<std::vector<std::uint8_t>> z(batch);
  for (std::size_t first = 0; first < pieces; first += batch) {
    const std::size_t count = std::min(batch, pieces - first);
    bool failed = false;
#pragma omp parallel for schedule(dynamic, 1)
    for (std::size_t q = 0; q < count; ++q) {
      const std::size_t lo = (first + q) * member_bytes, len = std::min(member_bytes, n - std::min(n, lo));
      try {
        z[q] = deflate_all(data + std::min(n, lo), len, level, 15 + 16);
      } catch (const Error&) {
#pragma omp atomic write
        failed = true;
      }
    }
    if (failed) throw Error("zlib compression failed");
    for (std::size_t q = 0; q < count; ++q) {
      sink(z[q].data(), z[q].size());
      std::vector<std::uint8_t>().swap(z[q]);
    }
  }
}
std::vector<std::uint8_t> zlib_compress(const std::uint8_t* data, std::size_t n, int level) {
  if (n > (std::size_t(1) << 31)) throw Error("zlib: buffer larger than 2 GiB not supported");
  return deflate_all(data, n, level, 15);
}
std::vector<std::uint8_t> zlib_decompress(const std::uint8_t* data, std::size_t n, const std::string& what,
                                          std::size_t expected_size) {
  return inflate_all(data, n, 15, what, expected_size, expected_size);
}

std::vector<std::uint8_t> read_maybe_gzipped(const std::string& path) {
  auto bytes = read_file_bytes(path);
  if (is_gzip(bytes.data(), bytes.size())) return gunzip(bytes.data(), bytes.size(), path);
  return bytes;
}

}  // namespace vseg
