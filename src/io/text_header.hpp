// Small string helpers shared by the readers of text headers (MetaImage, NRRD).
#pragma once
#include <cctype>
#include <string>

namespace vseg {

// s without leading and trailing white space (space, tab, CR, LF).
inline std::string trim(const std::string& s) {
  std::size_t a = s.find_first_not_of(" \t\r\n");
  if (a == std::string::npos) return "";
  std::size_t b = s.find_last_not_of(" \t\r\n");
  return s.substr(a, b - a + 1);
}

inline std::string lower(std::string s) {
  for (char& c : s) c = char(std::tolower((unsigned char)c));
  return s;
}

}  // namespace vseg
