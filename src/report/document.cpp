#include "report/document.hpp"

#include "core/error.hpp"
#include "report/svg_plot.hpp"

namespace vseg::report {

std::string csv_cell(const std::string& s) {
  if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
  std::string o = "\"";
  for (char c : s) {
    if (c == '"') o += '"';
    o += c;
  }
  return o + "\"";
}

std::string Table::csv() const {
  std::string o;
  auto line = [&](const std::vector<std::string>& cells) {
    for (std::size_t i = 0; i < cells.size(); ++i) o += (i ? "," : "") + csv_cell(cells[i]);
    o += "\n";
  };
  line(header);
  for (const auto& r : rows) line(r);
  return o;
}

std::string inline_html(const std::string& text) {
  std::string o;
  std::size_t i = 0;
  while (i < text.size()) {
    const char c = text[i];
    if (c == '`') {
      const std::size_t e = text.find('`', i + 1);
      if (e != std::string::npos) {
        o += "<code>" + xml_escape(text.substr(i + 1, e - i - 1)) + "</code>";
        i = e + 1;
        continue;
      }
    } else if (c == '*' && i + 1 < text.size() && text[i + 1] == '*') {
      const std::size_t e = text.find("**", i + 2);
      if (e != std::string::npos) {
        o += "<b>" + inline_html(text.substr(i + 2, e - i - 2)) + "</b>";
        i = e + 2;
        continue;
      }
    } else if (c == '[') {
      const std::size_t m = text.find("](", i + 1);
      const std::size_t e = m == std::string::npos ? m : text.find(')', m + 2);
      if (m != std::string::npos && e != std::string::npos && text.find('[', i + 1) > m) {
        o += "<a href=\"" + xml_escape(text.substr(m + 2, e - m - 2)) + "\">" + inline_html(text.substr(i + 1, m - i - 1)) +
             "</a>";
        i = e + 1;
        continue;
      }
    }
    o += xml_escape(std::string(1, c));
    ++i;
  }
  return o;
}

void Document::heading(int level, const std::string& text) {
  if (level < 1 || level > 4) throw Error("report: heading level must be 1..4");
  Block b;
  b.kind = Block::heading;
  b.level = level, b.text = text;
  blocks_.push_back(b);
}

void Document::paragraph(const std::string& text) {
  Block b;
  b.kind = Block::paragraph;
  b.text = text;
  blocks_.push_back(b);
}

void Document::table(const Table& t, const std::string& caption, const std::string& csv_link) {
  for (const auto& r : t.rows)
    if (r.size() != t.header.size())
      throw Error("report: a table row has " + std::to_string(r.size()) + " cells, the header " +
                  std::to_string(t.header.size()));
  Block b;
  b.kind = Block::table;
  b.t = t, b.text = caption, b.link = csv_link;
  blocks_.push_back(b);
}

void Document::figure(const std::string& path, const std::string& caption, int width_px) {
  figure_row({path}, caption, width_px);
}

void Document::figure_row(const std::vector<std::string>& paths, const std::string& caption, int width_px) {
  Block b;
  b.kind = Block::figures;
  b.paths = paths, b.text = caption, b.width = width_px;
  blocks_.push_back(b);
}

void Document::preformatted(const std::string& text) {
  Block b;
  b.kind = Block::pre;
  b.text = text;
  blocks_.push_back(b);
}

void Document::append(const Document& other) { blocks_.insert(blocks_.end(), other.blocks_.begin(), other.blocks_.end()); }

namespace {
std::string md_cell(const std::string& s) {
  std::string o;
  for (char c : s) o += c == '|' ? std::string("\\|") : std::string(1, c);
  return o;
}
}  // namespace

std::string Document::markdown() const {
  std::string o;
  for (const Block& b : blocks_) {
    switch (b.kind) {
      case Block::heading: o += std::string(std::size_t(b.level), '#') + " " + b.text + "\n\n"; break;
      case Block::paragraph: o += b.text + "\n\n"; break;
      case Block::table: {
        o += "|";
        for (const std::string& h : b.t.header) o += " " + md_cell(h) + " |";
        o += "\n|";
        for (std::size_t i = 0; i < b.t.header.size(); ++i) o += "---|";
        o += "\n";
        for (const auto& r : b.t.rows) {
          o += "|";
          for (const std::string& c : r) o += " " + md_cell(c) + " |";
          o += "\n";
        }
        o += "\n";
        if (!b.text.empty() || !b.link.empty())
          o += b.text + (b.link.empty() ? "" : (b.text.empty() ? "" : " ") + std::string("[CSV](") + b.link + ")") + "\n\n";
        break;
      }
      case Block::figures:
        for (const std::string& p : b.paths) o += "![" + b.text + "](" + p + ")\n";
        o += "\n" + b.text + "\n\n";
        break;
      case Block::pre: o += "```\n" + b.text + (b.text.empty() || b.text.back() == '\n' ? "" : "\n") + "```\n\n"; break;
    }
  }
  return o;
}

std::string Document::html(const std::string& title) const {
  std::string o =
      "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>" + xml_escape(title) +
      "</title>\n<style>\n"
      "body{font-family:'DejaVu Sans',Helvetica,Arial,sans-serif;max-width:1100px;margin:2em auto;padding:0 1em;"
      "color:#222;line-height:1.45}\n"
      "table{border-collapse:collapse;margin:0.6em 0;font-size:0.88em}\n"
      "th,td{border:1px solid #bbb;padding:3px 7px;text-align:left}\nth{background:#eef1f5}\n"
      "tr:nth-child(even) td{background:#fafafa}\n"
      "figure{margin:1em 0}\nfigure img{max-width:100%;border:1px solid #ddd;margin:2px}\n"
      "figcaption{font-size:0.88em;color:#444}\n.caption{font-size:0.88em;color:#444;margin-top:-0.3em}\n"
      "pre{background:#f4f4f4;padding:0.6em;overflow-x:auto;font-size:0.85em}\ncode{background:#f4f4f4;padding:0 2px}\n"
      "</style>\n</head>\n<body>\n";
  for (const Block& b : blocks_) {
    switch (b.kind) {
      case Block::heading: {
        const std::string h = "h" + std::to_string(b.level);
        o += "<" + h + ">" + inline_html(b.text) + "</" + h + ">\n";
        break;
      }
      case Block::paragraph: o += "<p>" + inline_html(b.text) + "</p>\n"; break;
      case Block::table: {
        o += "<table>\n<tr>";
        for (const std::string& h : b.t.header) o += "<th>" + inline_html(h) + "</th>";
        o += "</tr>\n";
        for (const auto& r : b.t.rows) {
          o += "<tr>";
          for (const std::string& c : r) o += "<td>" + inline_html(c) + "</td>";
          o += "</tr>\n";
        }
        o += "</table>\n";
        if (!b.text.empty() || !b.link.empty())
          o += "<p class=\"caption\">" + inline_html(b.text) +
               (b.link.empty() ? "" : " <a href=\"" + xml_escape(b.link) + "\">CSV</a>") + "</p>\n";
        break;
      }
      case Block::figures: {
        o += "<figure>\n";
        for (const std::string& p : b.paths)
          o += "<a href=\"" + xml_escape(p) + "\"><img src=\"" + xml_escape(p) + "\" alt=\"" + xml_escape(b.text) + "\"" +
               (b.width > 0 ? " width=\"" + std::to_string(b.width) + "\"" : "") + "></a>\n";
        o += "<figcaption>" + inline_html(b.text) + "</figcaption>\n</figure>\n";
        break;
      }
      case Block::pre: o += "<pre>" + xml_escape(b.text) + "</pre>\n"; break;
    }
  }
  o += "</body>\n</html>\n";
  return o;
}

}  // namespace vseg::report
