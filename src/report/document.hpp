// A report written once and emitted twice: as Markdown and as a self-contained HTML page
// (inline style sheet; figures are relative links to files beside it). Blocks are headings,
// paragraphs, tables, figures and preformatted text. Paragraph and table-cell text may use
// three inline forms, which both outputs render: `code`, **bold** and [text](link).
// Tables also write themselves as CSV (RFC 4180 quoting), one file per table.
#pragma once
#include <string>
#include <vector>

namespace vseg::report {

struct Table {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;  // each of header.size() cells
  std::string csv() const;                     // header line, then the rows; cells quoted when needed
};

class Document {
 public:
  void heading(int level, const std::string& text);  // level 1..4
  void paragraph(const std::string& text);
  // The table, an optional caption below it and, when csv_link is not empty, a link to the
  // table's CSV (the caller writes the file).
  void table(const Table& t, const std::string& caption = "", const std::string& csv_link = "");
  void figure(const std::string& path, const std::string& caption, int width_px = 0);
  // Several figures side by side (HTML) or one after the other (Markdown), one caption.
  void figure_row(const std::vector<std::string>& paths, const std::string& caption, int width_px = 0);
  void preformatted(const std::string& text);
  void append(const Document& other);  // other's blocks after these

  std::string markdown() const;
  std::string html(const std::string& title) const;

 private:
  struct Block {
    enum Kind { heading, paragraph, table, figures, pre } kind = paragraph;
    int level = 0;
    std::string text, link;
    Table t;
    std::vector<std::string> paths;
    int width = 0;
  };
  std::vector<Block> blocks_;
};

// The inline forms above rendered as HTML (the rest escaped).
std::string inline_html(const std::string& text);
// One CSV cell: quoted (with doubled quotes) when it holds a comma, quote or line break.
std::string csv_cell(const std::string& s);

}  // namespace vseg::report
