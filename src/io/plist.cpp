// XML property-list parser: a small recursive-descent reader over the tags in plist.hpp.
#include "io/plist.hpp"

#include <charconv>
#include <cmath>

#include "core/error.hpp"

namespace vseg {
namespace {

class PlistParser {
 public:
  PlistParser(std::string_view s, const std::string& what) : s_(s), what_(what) {}

  PlistValue parse_document() {
    if (s_.substr(0, 8) == "bplist00") fail(what_, "binary property lists are not supported (XML expected)");
    skip_misc();
    Tag t = read_tag();
    if (t.name != "plist" || t.closing) error("expected <plist>");
    if (t.self_closing) error("empty <plist>");
    skip_misc();
    PlistValue v = parse_value(read_tag(), 0);
    skip_misc();
    Tag end = read_tag();
    if (end.name != "plist" || !end.closing) error("expected </plist>");
    return v;
  }

 private:
  struct Tag {
    std::string name;
    bool closing = false, self_closing = false;
  };

  [[noreturn]] void error(const std::string& msg) const {
    // line number of the current position, for a readable message
    std::size_t line = 1;
    for (std::size_t i = 0; i < pos_ && i < s_.size(); ++i) line += s_[i] == '\n';
    fail(what_, "invalid plist, line " + std::to_string(line) + ": " + msg);
  }

  void skip_ws() {
    while (pos_ < s_.size() && (s_[pos_] == ' ' || s_[pos_] == '\t' || s_[pos_] == '\n' || s_[pos_] == '\r')) ++pos_;
  }
  // Whitespace, <?xml ...?>, <!DOCTYPE ...>, <!-- ... -->.
  void skip_misc() {
    for (;;) {
      skip_ws();
      if (s_.compare(pos_, 4, "<!--") == 0) {
        std::size_t e = s_.find("-->", pos_ + 4);
        if (e == std::string_view::npos) error("unterminated comment");
        pos_ = e + 3;
      } else if (s_.compare(pos_, 2, "<?") == 0) {
        std::size_t e = s_.find("?>", pos_ + 2);
        if (e == std::string_view::npos) error("unterminated processing instruction");
        pos_ = e + 2;
      } else if (s_.compare(pos_, 2, "<!") == 0) {
        std::size_t e = s_.find('>', pos_ + 2);
        if (e == std::string_view::npos) error("unterminated declaration");
        pos_ = e + 1;
      } else {
        return;
      }
    }
  }

  Tag read_tag() {
    if (pos_ >= s_.size() || s_[pos_] != '<') error("expected a tag");
    std::size_t e = s_.find('>', pos_);
    if (e == std::string_view::npos) error("unterminated tag");
    std::string_view body = s_.substr(pos_ + 1, e - pos_ - 1);
    pos_ = e + 1;
    Tag t;
    if (!body.empty() && body.front() == '/') {
      t.closing = true;
      body.remove_prefix(1);
    }
    if (!body.empty() && body.back() == '/') {
      t.self_closing = true;
      body.remove_suffix(1);
    }
    std::size_t n = 0;
    while (n < body.size() && body[n] != ' ' && body[n] != '\t' && body[n] != '\n' && body[n] != '\r') ++n;
    t.name = std::string(body.substr(0, n));  // attributes (plist version="1.0") ignored
    return t;
  }

  static void append_utf8(std::string& out, std::uint32_t cp) {
    if (cp < 0x80) {
      out += char(cp);
    } else if (cp < 0x800) {
      out += char(0xC0 | (cp >> 6));
      out += char(0x80 | (cp & 0x3F));
    } else if (cp < 0x10000) {
      out += char(0xE0 | (cp >> 12));
      out += char(0x80 | ((cp >> 6) & 0x3F));
      out += char(0x80 | (cp & 0x3F));
    } else {
      out += char(0xF0 | (cp >> 18));
      out += char(0x80 | ((cp >> 12) & 0x3F));
      out += char(0x80 | ((cp >> 6) & 0x3F));
      out += char(0x80 | (cp & 0x3F));
    }
  }

  // Character data up to the closing </name>, entities decoded.
  std::string read_text(const std::string& name) {
    std::string close = "</" + name + ">";
    std::size_t e = s_.find(close, pos_);
    if (e == std::string_view::npos) error("missing " + close);
    std::string_view raw = s_.substr(pos_, e - pos_);
    pos_ = e + close.size();
    std::string out;
    out.reserve(raw.size());
    for (std::size_t i = 0; i < raw.size(); ++i) {
      if (raw[i] != '&') {
        if (raw[i] == '<') error("unexpected '<' inside <" + name + ">");
        out += raw[i];
        continue;
      }
      std::size_t semi = raw.find(';', i);
      if (semi == std::string_view::npos) error("unterminated entity");
      std::string_view ent = raw.substr(i + 1, semi - i - 1);
      if (ent == "amp") out += '&';
      else if (ent == "lt") out += '<';
      else if (ent == "gt") out += '>';
      else if (ent == "quot") out += '"';
      else if (ent == "apos") out += '\'';
      else if (ent.size() > 1 && ent[0] == '#') {
        std::uint32_t cp = 0;
        bool hex = ent[1] == 'x' || ent[1] == 'X';
        std::string_view digits = ent.substr(hex ? 2 : 1);
        auto [p, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), cp, hex ? 16 : 10);
        if (ec != std::errc() || p != digits.data() + digits.size() || cp > 0x10FFFF)
          error("bad character reference &" + std::string(ent) + ";");
        append_utf8(out, cp);
      } else {
        error("unknown entity &" + std::string(ent) + ";");
      }
      i = semi;
    }
    return out;
  }

  static std::string_view trim(std::string_view v) {
    while (!v.empty() && (v.front() == ' ' || v.front() == '\n' || v.front() == '\t' || v.front() == '\r')) v.remove_prefix(1);
    while (!v.empty() && (v.back() == ' ' || v.back() == '\n' || v.back() == '\t' || v.back() == '\r')) v.remove_suffix(1);
    return v;
  }

  PlistValue parse_value(const Tag& t, int depth) {
    if (depth > 256) error("nesting too deep");
    if (t.closing) error("unexpected </" + t.name + ">");
    PlistValue v;
    if (t.name == "dict") {
      v.kind = PlistValue::Kind::dict;
      if (t.self_closing) return v;
      for (;;) {
        skip_misc();
        Tag k = read_tag();
        if (k.closing && k.name == "dict") return v;
        if (k.name != "key" || k.closing) error("expected <key> in <dict>, found <" + k.name + ">");
        std::string key = k.self_closing ? std::string() : read_text("key");
        skip_misc();
        v.dict.emplace_back(std::move(key), parse_value(read_tag(), depth + 1));
      }
    }
    if (t.name == "array") {
      v.kind = PlistValue::Kind::array;
      if (t.self_closing) return v;
      for (;;) {
        skip_misc();
        Tag k = read_tag();
        if (k.closing && k.name == "array") return v;
        v.items.push_back(parse_value(k, depth + 1));
      }
    }
    if (t.name == "true" || t.name == "false") {
      v.kind = PlistValue::Kind::boolean;
      v.boolean = t.name == "true";
      if (!t.self_closing) {
        skip_ws();
        Tag e = read_tag();
        if (!e.closing || e.name != t.name) error("expected </" + t.name + ">");
      }
      return v;
    }
    std::string text = t.self_closing ? std::string() : read_text(t.name);
    if (t.name == "string") {
      v.kind = PlistValue::Kind::string;
      v.text = std::move(text);
    } else if (t.name == "date" || t.name == "data") {
      v.kind = t.name == "date" ? PlistValue::Kind::date : PlistValue::Kind::data;
      v.text = std::move(text);
    } else if (t.name == "integer") {
      v.kind = PlistValue::Kind::integer;
      std::string_view d = trim(text);
      if (!d.empty() && d.front() == '+') d.remove_prefix(1);
      auto [p, ec] = std::from_chars(d.data(), d.data() + d.size(), v.integer);
      if (ec != std::errc() || p != d.data() + d.size() || d.empty()) error("bad <integer> '" + text + "'");
    } else if (t.name == "real") {
      v.kind = PlistValue::Kind::real;
      std::string_view d = trim(text);
      if (!d.empty() && d.front() == '+') d.remove_prefix(1);
      auto [p, ec] = std::from_chars(d.data(), d.data() + d.size(), v.real);
      if (ec != std::errc() || p != d.data() + d.size() || d.empty()) {
        // plistlib writes non-finite reals as "nan" / "inf"
        if (d == "nan") v.real = std::nan("");
        else if (d == "inf") v.real = INFINITY;
        else if (d == "-inf") v.real = -INFINITY;
        else error("bad <real> '" + text + "'");
      }
    } else {
      error("unknown element <" + t.name + ">");
    }
    return v;
  }

  std::string_view s_;
  const std::string& what_;
  std::size_t pos_ = 0;
};

}  // namespace

const PlistValue* PlistValue::find(std::string_view key) const {
  if (kind != Kind::dict) return nullptr;
  for (const auto& [k, v] : dict)
    if (k == key) return &v;
  return nullptr;
}

PlistValue parse_plist(std::string_view xml, const std::string& what) {
  // A UTF-8 byte-order mark is allowed before the XML declaration.
  if (xml.substr(0, 3) == "\xEF\xBB\xBF") xml.remove_prefix(3);
  return PlistParser(xml, what).parse_document();
}

}  // namespace vseg
