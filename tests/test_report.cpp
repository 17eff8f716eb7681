// The report writers (src/report): SVG plots put data where the header's mapping says, ticks
// cover the range, legends and text escaped; the document's Markdown and HTML carry the same
// blocks; CSV quoting.
#include <doctest/doctest.h>

#include <cmath>
#include <regex>
#include <string>
#include <vector>

#include "core/error.hpp"
#include "report/document.hpp"
#include "report/svg_plot.hpp"

using namespace vseg;
using namespace vseg::report;

namespace {

std::size_t count(const std::string& s, const std::string& what) {
  std::size_t n = 0;
  for (std::size_t p = s.find(what); p != std::string::npos; p = s.find(what, p + 1)) ++n;
  return n;
}

// The circles' centres, in order.
std::vector<std::pair<double, double>> circles(const std::string& svg) {
  std::vector<std::pair<double, double>> out;
  const std::regex re(R"re(<circle cx="([-0-9.]+)" cy="([-0-9.]+)")re");
  for (auto it = std::sregex_iterator(svg.begin(), svg.end(), re); it != std::sregex_iterator(); ++it)
    out.push_back({std::stod((*it)[1]), std::stod((*it)[2])});
  return out;
}

}  // namespace

TEST_CASE("svg plot: points land where the header's mapping puts them, linear and log") {
  Plot p;
  p.width = 400, p.height = 300;
  p.x.lo = 0, p.x.hi = 10;
  p.y.lo = 0, p.y.hi = 100;
  p.series.push_back({"a", {0, 5, 10}, {0, 50, 100}});
  const std::string svg = plot_svg(p);
  const auto c = circles(svg);
  REQUIRE(c.size() == 3);
  // legend present: plot area x 64 .. 400 - 16 - 170 = 214, y 32 .. 300 - 48 = 252
  CHECK(c[0].first == doctest::Approx(64));
  CHECK(c[0].second == doctest::Approx(252));
  CHECK(c[1].first == doctest::Approx(139));
  CHECK(c[1].second == doctest::Approx(142));
  CHECK(c[2].first == doctest::Approx(214));
  CHECK(c[2].second == doctest::Approx(32));
  CHECK(count(svg, "<polyline") == 1);
  CHECK(svg.find(">a</text>") != std::string::npos);

  Plot q;
  q.width = 400, q.height = 300;
  q.x.log = true;
  q.series.push_back({"", {10, 100, 1000}, {1, 2, 3}});  // no legend: area x 64 .. 384
  const auto d = circles(plot_svg(q));
  REQUIRE(d.size() == 3);
  // log x from the data: 10 .. 1000 exactly (whole decades), 100 in the middle
  CHECK(d[0].first == doctest::Approx(64));
  CHECK(d[1].first == doctest::Approx(224));
  CHECK(d[2].first == doctest::Approx(384));
}

TEST_CASE("svg plot: NaN breaks the line, text is escaped, bad input throws") {
  Plot p;
  p.title = "a < b & c";
  p.series.push_back({"s", {1, 2, 3, 4}, {1, std::nan(""), 3, 4}});
  const std::string svg = plot_svg(p);
  CHECK(count(svg, "<polyline") == 2);  // {1} and {3, 4}
  CHECK(count(svg, "<circle") == 3);
  CHECK(svg.find("a &lt; b &amp; c") != std::string::npos);
  CHECK(svg.find("a < b") == std::string::npos);

  Plot bad;
  bad.series.push_back({"s", {1, 2}, {1}});
  CHECK_THROWS_AS(plot_svg(bad), Error);
  Plot empty;
  CHECK_THROWS_AS(plot_svg(empty), Error);
  Plot neg;
  neg.y.log = true;
  neg.series.push_back({"s", {1, 2}, {1, -1}});
  CHECK_THROWS_AS(plot_svg(neg), Error);
}

TEST_CASE("svg plot: a histogram's steps are as high as its values, bands span the area") {
  Plot p;
  p.width = 400, p.height = 300;
  p.y.lo = 0, p.y.hi = 10;
  p.histograms.push_back({"h", 0, 4, {10, 5, 0, 2.5}});
  p.bands.push_back({"band", 2, 4});
  const std::string svg = plot_svg(p);
  // area: x 64 .. 214, y 32 .. 252 (220 px for 10 units); bins 37.5 px wide
  const std::regex re(R"re(<path class="hist" d="([^"]+)")re");
  std::smatch m;
  REQUIRE(std::regex_search(svg, m, re));
  const std::string d = m[1];
  CHECK(d.find("L64.00,32.00 L101.50,32.00") != std::string::npos);     // bin 0 at 10
  CHECK(d.find("L101.50,142.00 L139.00,142.00") != std::string::npos);  // bin 1 at 5
  CHECK(d.find("L139.00,252.00 L176.50,252.00") != std::string::npos);  // bin 2 at 0
  CHECK(d.find("L176.50,197.00 L214.00,197.00") != std::string::npos);  // bin 3 at 2.5
  // the band from y = 2 (208) to 4 (164)
  CHECK(svg.find("<rect x=\"64.00\" y=\"164.00\" width=\"150.00\" height=\"44.00\"") != std::string::npos);
}

TEST_CASE("svg plot: ticks cover the range; log ticks are decades or 1-2-5") {
  const std::vector<double> t = log_ticks(1, 1000);
  CHECK(t == std::vector<double>{1, 10, 100, 1000});
  const std::vector<double> u = log_ticks(1000, 60000);
  CHECK(u == std::vector<double>{1000, 2000, 5000, 10000, 20000, 50000});
  CHECK_THROWS_AS(log_ticks(0, 1), Error);
  Plot p;
  p.x.lo = 0, p.x.hi = 1;
  p.y.lo = 0.9, p.y.hi = 1.0;
  p.series.push_back({"", {0, 1}, {0.9, 1.0}});
  const std::string svg = plot_svg(p);
  CHECK(svg.find(">0.92</text>") != std::string::npos);
  CHECK(svg.find(">0.98</text>") != std::string::npos);
}

TEST_CASE("bar chart: one bar per series and category, heights from the value") {
  BarChart b;
  b.width = 400, b.height = 300;
  b.categories = {"soft", "bone"};
  b.series_labels = {"A", "B", "C"};
  b.values = {{1, 0.5}, {0.8, std::nan("")}, {0.2, 0.4}};
  b.y.lo = 0, b.y.hi = 1;
  const std::string svg = bar_chart_svg(b);
  CHECK(count(svg, "class=\"bar\"") == 5);
  // value 1: from the bottom (252) to the top (32)
  CHECK(svg.find("height=\"220.00\" fill=\"#1f5fa8\" class=\"bar\"") != std::string::npos);
  b.series_labels.pop_back();
  CHECK_THROWS_AS(bar_chart_svg(b), Error);
}

TEST_CASE("document: markdown and html carry the same blocks; inline forms; csv quoting") {
  Document d;
  d.heading(1, "Title");
  d.paragraph("see `code` and **bold** and [the link](a/b.svg) & <tag>");
  Table t{{"name", "value"}, {{"a|b", "1"}, {"c,d", "say \"hi\""}}};
  d.table(t, "caption", "t.csv");
  d.figure("fig.svg", "a figure");
  d.preformatted("x < y\n");
  const std::string md = d.markdown();
  CHECK(md.find("# Title\n") == 0);
  CHECK(md.find("| a\\|b | 1 |") != std::string::npos);
  CHECK(md.find("caption [CSV](t.csv)") != std::string::npos);
  CHECK(md.find("![a figure](fig.svg)") != std::string::npos);
  CHECK(md.find("```\nx < y\n```") != std::string::npos);
  const std::string html = d.html("T");
  CHECK(html.find("<h1>Title</h1>") != std::string::npos);
  CHECK(html.find("<code>code</code>") != std::string::npos);
  CHECK(html.find("<b>bold</b>") != std::string::npos);
  CHECK(html.find("<a href=\"a/b.svg\">the link</a>") != std::string::npos);
  CHECK(html.find("&amp; &lt;tag&gt;") != std::string::npos);
  CHECK(html.find("<img src=\"fig.svg\"") != std::string::npos);
  CHECK(html.find("<pre>x &lt; y\n</pre>") != std::string::npos);
  CHECK(count(html, "<tr>") == 3);
  CHECK(t.csv() == "name,value\na|b,1\n\"c,d\",\"say \"\"hi\"\"\"\n");
  CHECK_THROWS_AS(d.table(Table{{"a"}, {{"1", "2"}}}), Error);
  CHECK_THROWS_AS(d.heading(5, "x"), Error);
  CHECK(inline_html("unclosed `tick and [bracket") == "unclosed `tick and [bracket");
}

TEST_CASE("svg plot: a long legend label widens the legend column; long bar labels take two lines") {
  Plot p;
  p.width = 800, p.height = 300;
  p.x.lo = 0, p.x.hi = 1;
  p.y.lo = 0, p.y.hi = 1;
  p.series.push_back({"short", {1}, {1}});
  const auto narrow = circles(plot_svg(p));
  REQUIRE(narrow.size() == 1);
  CHECK(narrow[0].first == doctest::Approx(800 - 16 - 170));  // x = hi sits at the area's right edge
  p.series[0].label = std::string(40, 'x');                  // 36 + 6.5 * 40 = 296 pixels
  const auto wide = circles(plot_svg(p));
  REQUIRE(wide.size() == 1);
  CHECK(wide[0].first == doctest::Approx(800 - 16 - 296));
  p.series[0].label = std::string(100, 'x');  // capped at 45% of the canvas
  CHECK(circles(plot_svg(p))[0].first == doctest::Approx(800 - 16 - 360));

  BarChart b;
  b.width = 400, b.height = 300;
  b.categories = {"thin skull (1.0 vox)", "thick skull (3.0 vox)", "a"};
  b.series_labels = {"A"};
  b.values = {{1, 1, 1}};
  const std::string svg = bar_chart_svg(b);
  CHECK(svg.find(">thin skull</text>") != std::string::npos);
  CHECK(svg.find(">(1.0 vox)</text>") != std::string::npos);
  CHECK(svg.find(">a</text>") != std::string::npos);
}
