// A small JSON value type (RFC 8259): parse with line/column errors, pretty or compact write.
//
// Used for raw-volume sidecars, report.json and --config files. Properties:
//   - numbers are IEEE doubles; write uses the shortest of %.15g/%.16g/%.17g that reads back
//     to the identical double, so write -> parse round-trips every finite number exactly.
//     NaN and infinities are not JSON: writing one throws vseg::Error.
//   - strings are UTF-8; escapes \" \\ \/ \b \f \n \r \t \uXXXX (surrogate pairs joined) are
//     decoded; write escapes '"', '\\' and control characters.
//   - objects keep insertion order (a vector of key/value pairs); duplicate keys are an
//     error on parse; set() replaces an existing key in place.
//   - parse rejects trailing garbage, comments, trailing commas and nesting deeper than 512.
#pragma once
#include <cstdint>
#include <initializer_list>
#include <string>
#include <utility>
#include <vector>

namespace vseg {

class Json {
 public:
  enum class Kind : std::uint8_t { null, boolean, number, string, array, object };
  using Member = std::pair<std::string, Json>;

  Json() = default;                                  // null
  Json(std::nullptr_t) {}
  Json(bool b) : kind_(Kind::boolean), bool_(b) {}
  Json(double d) : kind_(Kind::number), num_(d) {}
  Json(int d) : kind_(Kind::number), num_(d) {}
  Json(long d) : kind_(Kind::number), num_(double(d)) {}
  Json(long long d) : kind_(Kind::number), num_(double(d)) {}
  Json(unsigned d) : kind_(Kind::number), num_(d) {}
  Json(unsigned long d) : kind_(Kind::number), num_(double(d)) {}
  Json(unsigned long long d) : kind_(Kind::number), num_(double(d)) {}
  Json(const char* s) : kind_(Kind::string), str_(s) {}
  Json(std::string s) : kind_(Kind::string), str_(std::move(s)) {}

  static Json array(std::vector<Json> items = {});
  static Json object(std::vector<Member> members = {});

  Kind kind() const { return kind_; }
  bool is_null() const { return kind_ == Kind::null; }
  bool is_bool() const { return kind_ == Kind::boolean; }
  bool is_number() const { return kind_ == Kind::number; }
  bool is_string() const { return kind_ == Kind::string; }
  bool is_array() const { return kind_ == Kind::array; }
  bool is_object() const { return kind_ == Kind::object; }

  // Typed access; throws vseg::Error("expected <kind>, found <kind>") on a mismatch.
  bool as_bool() const;
  double as_number() const;
  // Integral number within [lo, hi]; throws otherwise.
  long long as_int(long long lo = -(1LL << 53), long long hi = (1LL << 53)) const;
  const std::string& as_string() const;
  const std::vector<Json>& items() const;     // array elements
  std::vector<Json>& items();
  const std::vector<Member>& members() const;  // object members in insertion order
  std::vector<Member>& members();

  // Arrays.
  std::size_t size() const;  // array or object size
  const Json& operator[](std::size_t i) const;
  void push_back(Json v);

  // Objects: find returns nullptr when absent; at throws Error("missing key 'k'").
  const Json* find(const std::string& key) const;
  const Json& at(const std::string& key) const;
  bool contains(const std::string& key) const { return find(key) != nullptr; }
  Json& set(const std::string& key, Json v);  // insert at the end or replace in place

  bool operator==(const Json& o) const;

  // Parses a complete JSON text. Errors: Error("<what>:<line>:<col>: <problem>").
  static Json parse(const std::string& text, const std::string& what = "json");
  // indent < 0: compact one line; otherwise pretty with `indent` spaces per level.
  std::string dump(int indent = 2) const;

 private:
  Kind kind_ = Kind::null;
  bool bool_ = false;
  double num_ = 0;
  std::string str_;
  std::vector<Json> arr_;
  std::vector<Member> obj_;
  void dump_to(std::string& out, int indent, int level) const;
};

const char* json_kind_name(Json::Kind k);
// Shortest decimal form of a finite double that parses back to the same value.
std::string format_double_exact(double d);

}  // namespace vseg
