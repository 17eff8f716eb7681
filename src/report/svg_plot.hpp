// A small SVG plot writer for the experiment report (issue 15): line plots, step
// histograms, horizontal bands and grouped bar charts, with axes, ticks, labels and a legend.
// Plain text out, no dependencies beyond the renderer's tick rule (surface/render.hpp).
//
// Layout: a `width` x `height` canvas; the plot area is inset by fixed margins (left 64,
// right 16 + the legend column when there is one, top 32, bottom 48 pixels). The legend
// column is 170 pixels, or 36 + 6.5 per character of the longest label when that is wider
// (at most 45% of the canvas); bar labels wider than their category take two lines. Data (x, y) maps
// to the pixel
//   px = left + (X(x) - X(lo_x)) / (X(hi_x) - X(lo_x)) * plot_width
//   py = top + plot_height - (Y(y) - Y(lo_y)) / (Y(hi_y) - Y(lo_y)) * plot_height
// with X = identity or log10 (log axes), so a test can find a data point in the output. Axis
// ranges default to the data's range (histograms alone: exactly their bins' range; a log axis: whole decades around it; a linear axis
// that the data keep positive starts at 0 when the data come within half their span of it).
// Points outside the range are clipped by the plot area's clip path. Colours cycle through
// a fixed palette unless a series names its own. Text is XML-escaped.
#pragma once
#include <string>
#include <utility>
#include <vector>

namespace vseg::report {

struct Series {
  Series() = default;
  Series(std::string l, std::vector<double> xs, std::vector<double> ys)
      : label(std::move(l)), x(std::move(xs)), y(std::move(ys)) {}
  std::string label;             // legend entry ("" = none)
  std::vector<double> x, y;      // same length; NaN y leaves a gap in the line
  bool line = true;              // polyline through the points
  bool markers = true;           // a circle at every point
  bool dashed = false;
  std::string color;             // "" = the palette's next colour
};

// Counts (or fractions) per bin of equal width over [lo, hi], drawn as an outlined step
// curve with a light fill.
struct HistogramSeries {
  HistogramSeries() = default;
  HistogramSeries(std::string l, double from, double to, std::vector<double> v, std::string c = "")
      : label(std::move(l)), lo(from), hi(to), values(std::move(v)), color(std::move(c)) {}
  std::string label;
  double lo = 0, hi = 1;
  std::vector<double> values;    // one per bin
  std::string color;
};

// A horizontal band lo <= y <= hi across the plot (e.g. the inter-expert F range).
struct Band {
  Band() = default;
  Band(std::string l, double from, double to, std::string c = "#f2c14e")
      : label(std::move(l)), lo(from), hi(to), color(std::move(c)) {}
  std::string label;
  double lo = 0, hi = 0;
  std::string color = "#f2c14e";
};

struct Axis {
  std::string label;
  bool log = false;              // log10 scale (all data > 0)
  double lo = 0, hi = 0;         // lo == hi: from the data
};

struct Plot {
  std::string title;
  Axis x, y;
  int width = 640, height = 420;
  std::vector<Series> series;
  std::vector<HistogramSeries> histograms;
  std::vector<Band> bands;
  std::vector<std::string> notes;  // lines of small text in the top left of the plot area
};

// Categories along x, one bar per series in each category.
struct BarChart {
  std::string title;
  std::vector<std::string> categories;
  std::vector<std::string> series_labels;
  std::vector<std::vector<double>> values;  // values[s][c]; NaN = no bar
  Axis y;
  int width = 640, height = 420;
  std::vector<Band> bands;
};

// The SVG document. Throws vseg::Error on inconsistent input (x/y of different lengths,
// a log axis with a value <= 0, an empty plot, hi <= lo after the range is fixed).
std::string plot_svg(const Plot& plot);
std::string bar_chart_svg(const BarChart& chart);

// The palette's k-th colour (k cycles), "#rrggbb".
std::string palette_color(std::size_t k);

// "&", "<", ">", '"' escaped for XML text and attribute values.
std::string xml_escape(const std::string& s);

// Ticks of a log axis over [lo, hi] (lo > 0): the powers of ten within it, and when there are
// fewer than three of them also 2 and 5 times those powers.
std::vector<double> log_ticks(double lo, double hi);

}  // namespace vseg::report
