// A tar writer for the tests and the fuzz seeds (tests/fuzz/make_corpus.cpp): ustar headers
// (octal fields, checksum), GNU 'L' long names or pax 'x' path records, data padded to 512
// bytes, two zero blocks at the end. The layout is the one io/tar.hpp reads.
#pragma once
#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

namespace vseg::testing {

inline void tar_header(std::vector<std::uint8_t>& out, const std::string& name, std::size_t size, char type) {
  std::uint8_t h[512] = {};
  std::memcpy(h, name.data(), std::min<std::size_t>(name.size(), 100));
  std::snprintf(reinterpret_cast<char*>(h + 100), 8, "%07o", 0644);
  std::snprintf(reinterpret_cast<char*>(h + 108), 8, "%07o", 0);
  std::snprintf(reinterpret_cast<char*>(h + 116), 8, "%07o", 0);
  std::snprintf(reinterpret_cast<char*>(h + 124), 12, "%011llo", static_cast<unsigned long long>(size));
  std::snprintf(reinterpret_cast<char*>(h + 136), 12, "%011o", 0);
  h[156] = std::uint8_t(type);
  std::memcpy(h + 257, "ustar\0" "00", 8);
  std::memset(h + 148, ' ', 8);
  unsigned sum = 0;
  for (std::uint8_t c : h) sum += c;
  std::snprintf(reinterpret_cast<char*>(h + 148), 8, "%06o", sum);
  h[155] = ' ';
  out.insert(out.end(), h, h + 512);
}
inline void tar_data(std::vector<std::uint8_t>& out, const std::string& data) {
  out.insert(out.end(), data.begin(), data.end());
  out.resize((out.size() + 511) / 512 * 512, 0);
}
enum class LongName { gnu, pax };
inline void tar_add(std::vector<std::uint8_t>& out, const std::string& name, const std::string& data,
             LongName style = LongName::gnu) {
  if (name.size() >= 100) {
    if (style == LongName::gnu) {
      tar_header(out, "././@LongLink", name.size() + 1, 'L');
      tar_data(out, name + '\0');
    } else {
      std::string rec = " path=" + name + "\n";
      std::size_t len = rec.size() + 1;
      while (std::to_string(len).size() + rec.size() != len) ++len;
      rec = std::to_string(len) + rec;
      tar_header(out, "PaxHeader/x", rec.size(), 'x');
      tar_data(out, rec);
    }
  }
  tar_header(out, name.substr(0, std::min<std::size_t>(name.size(), 99)), data.size(), '0');
  tar_data(out, data);
}
inline void tar_end(std::vector<std::uint8_t>& out) { out.resize(out.size() + 1024, 0); }

}  // namespace vseg::testing
