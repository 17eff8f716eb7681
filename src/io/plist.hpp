// Apple XML property lists (the format of InVesalius' main.plist), read into a value tree.
//
// Grammar handled: <plist> holding one value; values <dict> (<key>K</key> value)*,
// <array> value*, <string>, <integer>, <real>, <true/>, <false/>, <date> (kept as text),
// <data> (base64, kept as text); empty-element forms (<string/>, <dict/>, <array/>); the XML
// declaration, DOCTYPE and comments are skipped; entities &amp; &lt; &gt; &quot; &apos; and
// numeric &#N; / &#xH; are decoded (to UTF-8). Binary plists ("bplist00") are refused.
#pragma once
#include <cstdint>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace vseg {

struct PlistValue {
  enum class Kind { string, integer, real, boolean, date, data, array, dict };
  // Declared (not implicit) so that clang accepts the recursive std::pair below: with an
  // implicit one, std::pair<std::string, PlistValue> asks whether PlistValue is implicitly
  // default-constructible while PlistValue is still incomplete (libstdc++ 12).
  PlistValue() = default;
  Kind kind = Kind::string;
  std::string text;                                     // string, date, data
  std::int64_t integer = 0;
  double real = 0;
  bool boolean = false;
  std::vector<PlistValue> items;                        // array
  std::vector<std::pair<std::string, PlistValue>> dict; // dict, in file order

  bool is_number() const { return kind == Kind::integer || kind == Kind::real; }
  double number() const { return kind == Kind::integer ? double(integer) : real; }
  // The value under `key` in a dict, nullptr when absent (or not a dict).
  const PlistValue* find(std::string_view key) const;
};

// Parses an XML plist; `what` names the source in errors ("head.inv3:main.plist: ...").
PlistValue parse_plist(std::string_view xml, const std::string& what);

}  // namespace vseg
