#include "io/json.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "core/error.hpp"

namespace vseg {

const char* json_kind_name(Json::Kind k) {
  switch (k) {
    case Json::Kind::null: return "null";
    case Json::Kind::boolean: return "boolean";
    case Json::Kind::number: return "number";
    case Json::Kind::string: return "string";
    case Json::Kind::array: return "array";
    case Json::Kind::object: return "object";
  }
  return "?";
}

std::string format_double_exact(double d) {
  char buf[40];
  for (int prec = 15; prec <= 17; ++prec) {
    std::snprintf(buf, sizeof buf, "%.*g", prec, d);
    if (prec == 17 || std::strtod(buf, nullptr) == d) break;
  }
  return buf;
}

Json Json::array(std::vector<Json> items) {
  Json j;
  j.kind_ = Kind::array;
  j.arr_ = std::move(items);
  return j;
}

Json Json::object(std::vector<Member> members) {
  Json j;
  j.kind_ = Kind::object;
  for (auto& m : members) j.set(m.first, std::move(m.second));
  return j;
}

[[noreturn]] static void kind_error(Json::Kind want, Json::Kind have) {
  throw Error(std::string("json: expected ") + json_kind_name(want) + ", found " + json_kind_name(have));
}

bool Json::as_bool() const {
  if (kind_ != Kind::boolean) kind_error(Kind::boolean, kind_);
  return bool_;
}
double Json::as_number() const {
  if (kind_ != Kind::number) kind_error(Kind::number, kind_);
  return num_;
}
long long Json::as_int(long long lo, long long hi) const {
  double d = as_number();
  if (!(d >= double(lo) && d <= double(hi)) || std::floor(d) != d)
    throw Error("json: expected an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) +
                "], found " + format_double_exact(d));
  return (long long)d;
}
const std::string& Json::as_string() const {
  if (kind_ != Kind::string) kind_error(Kind::string, kind_);
  return str_;
}
const std::vector<Json>& Json::items() const {
  if (kind_ != Kind::array) kind_error(Kind::array, kind_);
  return arr_;
}
std::vector<Json>& Json::items() {
  if (kind_ != Kind::array) kind_error(Kind::array, kind_);
  return arr_;
}
const std::vector<Json::Member>& Json::members() const {
  if (kind_ != Kind::object) kind_error(Kind::object, kind_);
  return obj_;
}
std::vector<Json::Member>& Json::members() {
  if (kind_ != Kind::object) kind_error(Kind::object, kind_);
  return obj_;
}
std::size_t Json::size() const {
  if (kind_ == Kind::array) return arr_.size();
  if (kind_ == Kind::object) return obj_.size();
  throw Error(std::string("json: size() of a ") + json_kind_name(kind_));
}
const Json& Json::operator[](std::size_t i) const {
  const auto& a = items();
  if (i >= a.size())
    throw Error("json: index " + std::to_string(i) + " out of range (array of " + std::to_string(a.size()) + ")");
  return a[i];
}
void Json::push_back(Json v) { items().push_back(std::move(v)); }

const Json* Json::find(const std::string& key) const {
  for (const auto& m : members())
    if (m.first == key) return &m.second;
  return nullptr;
}
const Json& Json::at(const std::string& key) const {
  const Json* j = find(key);
  if (!j) throw Error("json: missing key '" + key + "'");
  return *j;
}
Json& Json::set(const std::string& key, Json v) {
  for (auto& m : members())
    if (m.first == key) return m.second = std::move(v);
  obj_.emplace_back(key, std::move(v));
  return obj_.back().second;
}

bool Json::operator==(const Json& o) const {
  if (kind_ != o.kind_) return false;
  switch (kind_) {
    case Kind::null: return true;
    case Kind::boolean: return bool_ == o.bool_;
    case Kind::number: return num_ == o.num_;
    case Kind::string: return str_ == o.str_;
    case Kind::array: return arr_ == o.arr_;
    case Kind::object: return obj_ == o.obj_;
  }
  return false;
}

// ---- parser ------------------------------------------------------------------
namespace {

struct Parser {
  const std::string& s;
  const std::string& what;
  std::size_t p = 0;
  int depth = 0;

  [[noreturn]] void error(const std::string& msg, std::size_t at) const {
    int line = 1, col = 1;
    for (std::size_t i = 0; i < at && i < s.size(); ++i) {
      if (s[i] == '\n') { ++line; col = 1; } else { ++col; }
    }
    throw Error(what + ":" + std::to_string(line) + ":" + std::to_string(col) + ": " + msg);
  }
  [[noreturn]] void error(const std::string& msg) const { error(msg, p); }

  void skip_ws() {
    while (p < s.size() && (s[p] == ' ' || s[p] == '\t' || s[p] == '\n' || s[p] == '\r')) ++p;
  }
  std::string near() const {
    if (p >= s.size()) return "end of input";
    unsigned char c = (unsigned char)s[p];
    if (c < 0x20 || c >= 0x7f) {
      char b[16];
      std::snprintf(b, sizeof b, "byte 0x%02x", c);
      return b;
    }
    return std::string("'") + char(c) + "'";
  }
  void expect_word(const char* w) {
    std::size_t n = std::strlen(w);
    if (s.compare(p, n, w) != 0) error("invalid literal (expected '" + std::string(w) + "')");
    p += n;
  }

  Json value() {
    skip_ws();
    if (p >= s.size()) error("unexpected end of input, expected a value");
    char c = s[p];
    if (c == '{') return object();
    if (c == '[') return array();
    if (c == '"') return Json(string());
    if (c == 't') { expect_word("true"); return Json(true); }
    if (c == 'f') { expect_word("false"); return Json(false); }
    if (c == 'n') { expect_word("null"); return Json(); }
    if (c == '-' || (c >= '0' && c <= '9')) return Json(number());
    error("unexpected " + near() + ", expected a value");
  }

  void enter() {
    if (++depth > 512) error("nesting deeper than 512 levels");
  }

  Json object() {
    enter();
    ++p;  // '{'
    Json obj = Json::object();
    skip_ws();
    if (p < s.size() && s[p] == '}') { ++p; --depth; return obj; }
    for (;;) {
      skip_ws();
      if (p >= s.size() || s[p] != '"') error("unexpected " + near() + ", expected a string key");
      std::size_t key_at = p;
      std::string key = string();
      if (obj.find(key)) error("duplicate key \"" + key + "\"", key_at);
      skip_ws();
      if (p >= s.size() || s[p] != ':') error("unexpected " + near() + ", expected ':'");
      ++p;
      Json v = value();
      obj.members().emplace_back(std::move(key), std::move(v));
      skip_ws();
      if (p < s.size() && s[p] == ',') { ++p; continue; }
      if (p < s.size() && s[p] == '}') { ++p; break; }
      error("unexpected " + near() + ", expected ',' or '}'");
    }
    --depth;
    return obj;
  }

  Json array() {
    enter();
    ++p;  // '['
    Json arr = Json::array();
    skip_ws();
    if (p < s.size() && s[p] == ']') { ++p; --depth; return arr; }
    for (;;) {
      arr.items().push_back(value());
      skip_ws();
      if (p < s.size() && s[p] == ',') { ++p; continue; }
      if (p < s.size() && s[p] == ']') { ++p; break; }
      error("unexpected " + near() + ", expected ',' or ']'");
    }
    --depth;
    return arr;
  }

  unsigned hex4() {
    if (p + 4 > s.size()) error("truncated \\u escape");
    unsigned v = 0;
    for (int i = 0; i < 4; ++i) {
      char c = s[p++];
      v <<= 4;
      if (c >= '0' && c <= '9') v |= unsigned(c - '0');
      else if (c >= 'a' && c <= 'f') v |= unsigned(c - 'a' + 10);
      else if (c >= 'A' && c <= 'F') v |= unsigned(c - 'A' + 10);
      else error("invalid hex digit in \\u escape", p - 1);
    }
    return v;
  }

  static void put_utf8(std::string& out, unsigned cp) {
    if (cp < 0x80) out += char(cp);
    else if (cp < 0x800) { out += char(0xc0 | (cp >> 6)); out += char(0x80 | (cp & 0x3f)); }
    else if (cp < 0x10000) {
      out += char(0xe0 | (cp >> 12)); out += char(0x80 | ((cp >> 6) & 0x3f)); out += char(0x80 | (cp & 0x3f));
    } else {
      out += char(0xf0 | (cp >> 18)); out += char(0x80 | ((cp >> 12) & 0x3f));
      out += char(0x80 | ((cp >> 6) & 0x3f)); out += char(0x80 | (cp & 0x3f));
    }
  }

  std::string string() {
    std::size_t start = p;
    ++p;  // '"'
    std::string out;
    for (;;) {
      if (p >= s.size()) error("unterminated string", start);
      unsigned char c = (unsigned char)s[p];
      if (c == '"') { ++p; break; }
      if (c < 0x20) error("control character in string (must be escaped)");
      if (c != '\\') { out += char(c); ++p; continue; }
      ++p;
      if (p >= s.size()) error("unterminated string", start);
      char e = s[p++];
      switch (e) {
        case '"': out += '"'; break;
        case '\\': out += '\\'; break;
        case '/': out += '/'; break;
        case 'b': out += '\b'; break;
        case 'f': out += '\f'; break;
        case 'n': out += '\n'; break;
        case 'r': out += '\r'; break;
        case 't': out += '\t'; break;
        case 'u': {
          unsigned cp = hex4();
          if (cp >= 0xd800 && cp <= 0xdbff) {
            if (p + 2 > s.size() || s[p] != '\\' || s[p + 1] != 'u') error("unpaired high surrogate in \\u escape");
            p += 2;
            unsigned lo = hex4();
            if (lo < 0xdc00 || lo > 0xdfff) error("invalid low surrogate in \\u escape");
            cp = 0x10000 + ((cp - 0xd800) << 10) + (lo - 0xdc00);
          } else if (cp >= 0xdc00 && cp <= 0xdfff) {
            error("unpaired low surrogate in \\u escape");
          }
          put_utf8(out, cp);
          break;
        }
        default: error(std::string("invalid escape '\\") + e + "'", p - 1);
      }
    }
    return out;
  }

  double number() {
    std::size_t start = p;
    if (s[p] == '-') ++p;
    if (p >= s.size() || !(s[p] >= '0' && s[p] <= '9')) error("invalid number", start);
    if (s[p] == '0') {
      ++p;
      if (p < s.size() && s[p] >= '0' && s[p] <= '9') error("invalid number (leading zero)", start);
    } else {
      while (p < s.size() && s[p] >= '0' && s[p] <= '9') ++p;
    }
    if (p < s.size() && s[p] == '.') {
      ++p;
      if (p >= s.size() || !(s[p] >= '0' && s[p] <= '9')) error("invalid number (digit expected after '.')", start);
      while (p < s.size() && s[p] >= '0' && s[p] <= '9') ++p;
    }
    if (p < s.size() && (s[p] == 'e' || s[p] == 'E')) {
      ++p;
      if (p < s.size() && (s[p] == '+' || s[p] == '-')) ++p;
      if (p >= s.size() || !(s[p] >= '0' && s[p] <= '9')) error("invalid number (digit expected in exponent)", start);
      while (p < s.size() && s[p] >= '0' && s[p] <= '9') ++p;
    }
    std::string tok = s.substr(start, p - start);
    double d = std::strtod(tok.c_str(), nullptr);
    if (!std::isfinite(d)) error("number out of range", start);
    return d;
  }
};

void dump_string(std::string& out, const std::string& s) {
  out += '"';
  for (unsigned char c : s) {
    switch (c) {
      case '"': out += "\\\""; break;
      case '\\': out += "\\\\"; break;
      case '\b': out += "\\b"; break;
      case '\f': out += "\\f"; break;
      case '\n': out += "\\n"; break;
      case '\r': out += "\\r"; break;
      case '\t': out += "\\t"; break;
      default:
        if (c < 0x20) {
          char b[8];
          std::snprintf(b, sizeof b, "\\u%04x", c);
          out += b;
        } else {
          out += char(c);
        }
    }
  }
  out += '"';
}

}  // namespace

Json Json::parse(const std::string& text, const std::string& what) {
  Parser ps{text, what};
  Json v = ps.value();
  ps.skip_ws();
  if (ps.p != text.size()) ps.error("unexpected " + ps.near() + " after the JSON value");
  return v;
}

void Json::dump_to(std::string& out, int indent, int level) const {
  auto newline = [&](int lv) {
    if (indent < 0) return;
    out += '\n';
    out.append(std::size_t(indent) * std::size_t(lv), ' ');
  };
  switch (kind_) {
    case Kind::null: out += "null"; break;
    case Kind::boolean: out += bool_ ? "true" : "false"; break;
    case Kind::number:
      if (!std::isfinite(num_)) throw Error("json: cannot write a non-finite number (" + format_double_exact(num_) + ")");
      out += format_double_exact(num_);
      break;
    case Kind::string: dump_string(out, str_); break;
    case Kind::array: {
      if (arr_.empty()) { out += "[]"; break; }
      // Arrays of scalars stay on one line ("spacing": [0.5, 0.5, 1.25]).
      bool flat = true;
      for (const auto& v : arr_) flat = flat && !v.is_array() && !v.is_object();
      out += '[';
      for (std::size_t i = 0; i < arr_.size(); ++i) {
        if (i) out += indent < 0 || flat ? (indent < 0 ? "," : ", ") : ",";
        if (!flat) newline(level + 1);
        arr_[i].dump_to(out, indent, level + 1);
      }
      if (!flat) newline(level);
      out += ']';
      break;
    }
    case Kind::object: {
      if (obj_.empty()) { out += "{}"; break; }
      out += '{';
      for (std::size_t i = 0; i < obj_.size(); ++i) {
        if (i) out += ',';
        newline(level + 1);
        dump_string(out, obj_[i].first);
        out += indent < 0 ? ":" : ": ";
        obj_[i].second.dump_to(out, indent, level + 1);
      }
      newline(level);
      out += '}';
      break;
    }
  }
}

std::string Json::dump(int indent) const {
  std::string out;
  dump_to(out, indent, 0);
  if (indent >= 0) out += '\n';
  return out;
}

}  // namespace vseg
