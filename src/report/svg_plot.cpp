#include "report/svg_plot.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "core/error.hpp"
#include "surface/render.hpp"

namespace vseg::report {
namespace {

constexpr double kLeft = 64, kRight = 16, kTop = 32, kBottom = 48, kLegendWidth = 170;
constexpr double kCharWidth = 6.5;  // estimated width of an 11-pixel character, for layout

// The legend column: 170 pixels, wider for long labels (at most 45% of the canvas).
double legend_width(const std::vector<std::string>& labels, int width) {
  std::size_t longest = 0;
  for (const std::string& l : labels) longest = std::max(longest, l.size());
  return std::max(kLegendWidth, std::min(0.45 * width, 36 + kCharWidth * double(longest)));
}

std::string fmt(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.2f", v);
  return b;
}

struct Scale {
  double lo = 0, hi = 1;
  bool log = false;
  double a = 0, b = 1;  // pixel range: a at lo, b at hi
  double t(double v) const { return log ? std::log10(v) : v; }
  double map(double v) const { return a + (t(v) - t(lo)) / (t(hi) - t(lo)) * (b - a); }
};

// The range of `values` (finite ones) fixed for an axis: see the header.
void fix_range(Axis& ax, const std::vector<double>& values, const std::string& what) {
  if (ax.lo != ax.hi) {
    if (!(ax.hi > ax.lo)) throw Error(what + ": axis range hi <= lo");
    if (ax.log && !(ax.lo > 0)) throw Error(what + ": log axis with lo <= 0");
    return;
  }
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (double v : values) {
    if (!std::isfinite(v)) continue;
    if (ax.log && !(v > 0)) throw Error(what + ": log axis with a value <= 0 (" + fmt(v) + ")");
    lo = std::min(lo, v), hi = std::max(hi, v);
  }
  if (!(lo <= hi)) throw Error(what + ": no finite data");
  if (ax.log) {
    ax.lo = std::pow(10.0, std::floor(std::log10(lo) + 1e-12));
    ax.hi = std::pow(10.0, std::ceil(std::log10(hi) - 1e-12));
    if (!(ax.hi > ax.lo)) ax.hi = ax.lo * 10;
    return;
  }
  if (lo >= 0 && lo < 0.5 * (hi - lo)) lo = 0;
  if (hi == lo) {
    const double d = lo == 0 ? 1 : 0.1 * std::fabs(lo);
    lo -= d, hi += d;
  }
  const double pad = 0.04 * (hi - lo);
  ax.lo = lo == 0 ? 0 : lo - pad;
  ax.hi = hi + pad;
}

std::vector<double> ticks_of(const Axis& ax) {
  if (ax.log) return log_ticks(ax.lo, ax.hi);
  return nice_ticks(ax.lo, ax.hi, 6);
}

std::string tick_text(const Axis& ax, double v, const std::vector<double>& ticks) {
  if (ax.log) {
    char b[32];
    std::snprintf(b, sizeof b, "%g", v);
    return b;
  }
  const double step = ticks.size() > 1 ? ticks[1] - ticks[0] : std::fabs(v) > 0 ? std::fabs(v) : 1;
  return tick_label(v, step);
}

struct Canvas {
  std::string s;
  double w, h, x0, x1, y0, y1;  // the plot area: x0..x1, y0 (top)..y1 (bottom)
  void text(double x, double y, const std::string& t, const char* anchor = "middle", int size = 12,
            const char* extra = "") {
    s += "<text x=\"" + fmt(x) + "\" y=\"" + fmt(y) + "\" font-size=\"" + std::to_string(size) +
         "\" text-anchor=\"" + anchor + "\"" + extra + ">" + xml_escape(t) + "</text>\n";
  }
  void line(double ax, double ay, double bx, double by, const std::string& stroke, double width = 1,
            const char* extra = "") {
    s += "<line x1=\"" + fmt(ax) + "\" y1=\"" + fmt(ay) + "\" x2=\"" + fmt(bx) + "\" y2=\"" + fmt(by) +
         "\" stroke=\"" + stroke + "\" stroke-width=\"" + fmt(width) + "\"" + extra + "/>\n";
  }
  void rect(double x, double y, double rw, double rh, const std::string& fill, const char* extra = "") {
    s += "<rect x=\"" + fmt(x) + "\" y=\"" + fmt(y) + "\" width=\"" + fmt(rw) + "\" height=\"" + fmt(rh) +
         "\" fill=\"" + fill + "\"" + extra + "/>\n";
  }
};

Canvas begin(int width, int height, double legend, const std::string& title) {
  if (width < 200 || height < 150) throw Error("plot: canvas smaller than 200 x 150 pixels");
  Canvas c;
  c.w = width, c.h = height;
  c.x0 = kLeft, c.x1 = width - kRight - legend;
  c.y0 = kTop, c.y1 = height - kBottom;
  c.s = "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" + std::to_string(width) + "\" height=\"" +
        std::to_string(height) + "\" viewBox=\"0 0 " + std::to_string(width) + " " + std::to_string(height) +
        "\" font-family=\"DejaVu Sans, Helvetica, Arial, sans-serif\">\n";
  c.rect(0, 0, width, height, "#ffffff");
  c.s += "<defs><clipPath id=\"area\"><rect x=\"" + fmt(c.x0) + "\" y=\"" + fmt(c.y0) + "\" width=\"" +
         fmt(c.x1 - c.x0) + "\" height=\"" + fmt(c.y1 - c.y0) + "\"/></clipPath></defs>\n";
  // the title over the plot area, or over the canvas when it is wider than the plot area
  const double tw = 8.0 * double(title.size());
  if (!title.empty())
    c.text(tw > c.x1 - c.x0 ? 0.5 * width : 0.5 * (c.x0 + c.x1), 20, title, "middle", tw > width ? 12 : 14,
           " font-weight=\"bold\"");
  return c;
}

void draw_y_axis(Canvas& c, const Axis& ax, const Scale& sy) {
  const std::vector<double> ticks = ticks_of(ax);
  for (double v : ticks) {
    const double py = sy.map(v);
    if (py < c.y0 - 0.5 || py > c.y1 + 0.5) continue;
    c.line(c.x0, py, c.x1, py, "#e4e4e4");
    c.line(c.x0 - 5, py, c.x0, py, "#000000");
    c.text(c.x0 - 8, py + 4, tick_text(ax, v, ticks), "end", 11);
  }
  if (!ax.label.empty()) {
    const double cy = 0.5 * (c.y0 + c.y1);
    c.s += "<text x=\"14\" y=\"" + fmt(cy) + "\" font-size=\"12\" text-anchor=\"middle\" transform=\"rotate(-90 14 " +
           fmt(cy) + ")\">" + xml_escape(ax.label) + "</text>\n";
  }
}

void draw_frame(Canvas& c) {
  c.s += "<rect x=\"" + fmt(c.x0) + "\" y=\"" + fmt(c.y0) + "\" width=\"" + fmt(c.x1 - c.x0) + "\" height=\"" +
         fmt(c.y1 - c.y0) + "\" fill=\"none\" stroke=\"#000000\"/>\n";
}

void draw_bands(Canvas& c, const std::vector<Band>& bands, const Scale& sy) {
  for (const Band& b : bands) {
    const double top = std::max(c.y0, std::min(c.y1, sy.map(b.hi)));
    const double bot = std::max(c.y0, std::min(c.y1, sy.map(b.lo)));
    c.rect(c.x0, top, c.x1 - c.x0, std::max(0.0, bot - top), b.color, " fill-opacity=\"0.35\"");
  }
}

struct LegendEntry {
  std::string label, color;
  enum Kind { line, dashed, box } kind;
};

void draw_legend(Canvas& c, const std::vector<LegendEntry>& entries) {
  double y = c.y0 + 10;
  const double x = c.x1 + 12;
  for (const LegendEntry& e : entries) {
    if (e.kind == LegendEntry::box)
      c.rect(x, y - 6, 18, 10, e.color, " fill-opacity=\"0.5\" stroke=\"#333333\" stroke-width=\"0.5\"");
    else
      c.line(x, y - 1, x + 18, y - 1, e.color, 2, e.kind == LegendEntry::dashed ? " stroke-dasharray=\"5,3\"" : "");
    c.text(x + 24, y + 3, e.label, "start", 11);
    y += 18;
  }
}

}  // namespace

std::string xml_escape(const std::string& s) {
  std::string o;
  o.reserve(s.size());
  for (char ch : s) {
    switch (ch) {
      case '&': o += "&amp;"; break;
      case '<': o += "&lt;"; break;
      case '>': o += "&gt;"; break;
      case '"': o += "&quot;"; break;
      default: o += ch;
    }
  }
  return o;
}

std::string palette_color(std::size_t k) {
  static const char* p[] = {"#1f5fa8", "#d1495b", "#2a9d5c", "#e08e0b", "#7b4fa0", "#4a4a4a", "#17a2b8", "#a0522d"};
  return p[k % (sizeof p / sizeof p[0])];
}

std::vector<double> log_ticks(double lo, double hi) {
  if (!(lo > 0) || !(hi > lo)) throw Error("log_ticks: need 0 < lo < hi");
  std::vector<double> decades, all;
  for (int e = int(std::floor(std::log10(lo))) - 1; e <= int(std::ceil(std::log10(hi))) + 1; ++e) {
    for (double m : {1.0, 2.0, 5.0}) {
      const double v = m * std::pow(10.0, e);
      if (v < lo * (1 - 1e-9) || v > hi * (1 + 1e-9)) continue;
      all.push_back(v);
      if (m == 1.0) decades.push_back(v);
    }
  }
  return decades.size() >= 3 ? decades : all;
}

std::string plot_svg(const Plot& plot_in) {
  Plot p = plot_in;
  std::vector<double> xs, ys;
  for (const Series& s : p.series) {
    if (s.x.size() != s.y.size()) throw Error("plot '" + p.title + "': series '" + s.label + "' has x and y of different lengths");
    xs.insert(xs.end(), s.x.begin(), s.x.end());
    ys.insert(ys.end(), s.y.begin(), s.y.end());
  }
  for (const HistogramSeries& h : p.histograms) {
    if (h.values.empty() || !(h.hi > h.lo)) throw Error("plot '" + p.title + "': histogram '" + h.label + "' is empty");
    xs.push_back(h.lo), xs.push_back(h.hi);
    ys.insert(ys.end(), h.values.begin(), h.values.end());
    if (!p.y.log) ys.push_back(0);
  }
  for (const Band& b : p.bands) ys.push_back(b.lo), ys.push_back(b.hi);
  if (xs.empty()) throw Error("plot '" + p.title + "': nothing to draw");
  if (p.series.empty() && !p.histograms.empty() && p.x.lo == p.x.hi && !p.x.log) {  // exactly the bins' range
    p.x.lo = p.histograms[0].lo, p.x.hi = p.histograms[0].hi;
    for (const HistogramSeries& h : p.histograms) p.x.lo = std::min(p.x.lo, h.lo), p.x.hi = std::max(p.x.hi, h.hi);
  }
  fix_range(p.x, xs, "plot '" + p.title + "' x");
  fix_range(p.y, ys, "plot '" + p.title + "' y");

  std::vector<LegendEntry> legend;
  std::size_t colour = 0;
  std::vector<std::string> hist_colors, series_colors;
  for (const HistogramSeries& h : p.histograms) {
    hist_colors.push_back(h.color.empty() ? palette_color(colour++) : h.color);
    if (!h.label.empty()) legend.push_back({h.label, hist_colors.back(), LegendEntry::box});
  }
  for (const Series& s : p.series) {
    series_colors.push_back(s.color.empty() ? palette_color(colour++) : s.color);
    if (!s.label.empty()) legend.push_back({s.label, series_colors.back(), s.dashed ? LegendEntry::dashed : LegendEntry::line});
  }
  for (const Band& b : p.bands)
    if (!b.label.empty()) legend.push_back({b.label, b.color, LegendEntry::box});

  std::vector<std::string> labels;
  for (const LegendEntry& e : legend) labels.push_back(e.label);
  Canvas c = begin(p.width, p.height, legend.empty() ? 0.0 : legend_width(labels, p.width), p.title);
  const Scale sx{p.x.lo, p.x.hi, p.x.log, c.x0, c.x1};
  const Scale sy{p.y.lo, p.y.hi, p.y.log, c.y1, c.y0};
  draw_bands(c, p.bands, sy);
  draw_y_axis(c, p.y, sy);
  const std::vector<double> xt = ticks_of(p.x);
  for (double v : xt) {
    const double px = sx.map(v);
    if (px < c.x0 - 0.5 || px > c.x1 + 0.5) continue;
    c.line(px, c.y0, px, c.y1, "#f0f0f0");
    c.line(px, c.y1, px, c.y1 + 5, "#000000");
    c.text(px, c.y1 + 18, tick_text(p.x, v, xt), "middle", 11);
  }
  if (!p.x.label.empty()) c.text(0.5 * (c.x0 + c.x1), c.h - 10, p.x.label, "middle", 12);

  c.s += "<g clip-path=\"url(#area)\">\n";
  const double base = p.y.log ? c.y1 : sy.map(std::max(p.y.lo, std::min(p.y.hi, 0.0)));
  for (std::size_t k = 0; k < p.histograms.size(); ++k) {
    const HistogramSeries& h = p.histograms[k];
    const double bw = (h.hi - h.lo) / double(h.values.size());
    std::string d = "M" + fmt(sx.map(h.lo)) + "," + fmt(base);
    for (std::size_t i = 0; i < h.values.size(); ++i) {
      const double v = h.values[i];
      const double py = std::isfinite(v) && (!p.y.log || v > 0) ? sy.map(v) : base;
      d += " L" + fmt(sx.map(h.lo + double(i) * bw)) + "," + fmt(py) + " L" + fmt(sx.map(h.lo + double(i + 1) * bw)) +
           "," + fmt(py);
    }
    d += " L" + fmt(sx.map(h.hi)) + "," + fmt(base) + " Z";
    c.s += "<path class=\"hist\" d=\"" + d + "\" fill=\"" + hist_colors[k] + "\" fill-opacity=\"0.25\" stroke=\"" +
           hist_colors[k] + "\" stroke-width=\"1.5\"/>\n";
  }
  for (std::size_t k = 0; k < p.series.size(); ++k) {
    const Series& s = p.series[k];
    const std::string& col = series_colors[k];
    if (s.line) {
      std::string pts;
      auto flush = [&] {
        if (pts.empty()) return;
        c.s += "<polyline class=\"series\" points=\"" + pts + "\" fill=\"none\" stroke=\"" + col +
               "\" stroke-width=\"2\"" + (s.dashed ? " stroke-dasharray=\"6,4\"" : "") + "/>\n";
        pts.clear();
      };
      for (std::size_t i = 0; i < s.x.size(); ++i) {
        if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) {
          flush();
          continue;
        }
        if (!pts.empty()) pts += ' ';
        pts += fmt(sx.map(s.x[i])) + "," + fmt(sy.map(s.y[i]));
      }
      flush();
    }
    if (s.markers)
      for (std::size_t i = 0; i < s.x.size(); ++i)
        if (std::isfinite(s.x[i]) && std::isfinite(s.y[i]))
          c.s += "<circle cx=\"" + fmt(sx.map(s.x[i])) + "\" cy=\"" + fmt(sy.map(s.y[i])) + "\" r=\"3\" fill=\"" + col +
                 "\"/>\n";
  }
  c.s += "</g>\n";
  double ny = c.y0 + 14;
  for (const std::string& n : p.notes) {
    c.text(c.x0 + 6, ny, n, "start", 10, " fill=\"#444444\"");
    ny += 13;
  }
  draw_frame(c);
  draw_legend(c, legend);
  c.s += "</svg>\n";
  return c.s;
}

std::string bar_chart_svg(const BarChart& chart) {
  BarChart b = chart;
  if (b.categories.empty() || b.values.empty()) throw Error("bar chart '" + b.title + "': nothing to draw");
  if (b.series_labels.size() != b.values.size())
    throw Error("bar chart '" + b.title + "': " + std::to_string(b.values.size()) + " series, " +
                std::to_string(b.series_labels.size()) + " labels");
  std::vector<double> ys;
  for (const std::vector<double>& v : b.values) {
    if (v.size() != b.categories.size()) throw Error("bar chart '" + b.title + "': a series of the wrong length");
    ys.insert(ys.end(), v.begin(), v.end());
  }
  for (const Band& band : b.bands) ys.push_back(band.lo), ys.push_back(band.hi);
  if (b.y.log) throw Error("bar chart '" + b.title + "': log axis not supported");
  fix_range(b.y, ys, "bar chart '" + b.title + "' y");
  std::vector<std::string> labels = b.series_labels;
  for (const Band& band : b.bands) labels.push_back(band.label);
  Canvas c = begin(b.width, b.height, legend_width(labels, b.width), b.title);
  const Scale sy{b.y.lo, b.y.hi, false, c.y1, c.y0};
  draw_bands(c, b.bands, sy);
  draw_y_axis(c, b.y, sy);
  const double cw = (c.x1 - c.x0) / double(b.categories.size());
  const double bw = 0.8 * cw / double(b.values.size());
  const double base = sy.map(std::max(b.y.lo, std::min(b.y.hi, 0.0)));
  std::vector<LegendEntry> legend;
  for (std::size_t s = 0; s < b.values.size(); ++s) legend.push_back({b.series_labels[s], palette_color(s), LegendEntry::box});
  for (const Band& band : b.bands)
    if (!band.label.empty()) legend.push_back({band.label, band.color, LegendEntry::box});
  c.s += "<g clip-path=\"url(#area)\">\n";
  for (std::size_t k = 0; k < b.categories.size(); ++k)
    for (std::size_t s = 0; s < b.values.size(); ++s) {
      const double v = b.values[s][k];
      if (!std::isfinite(v)) continue;
      const double x = c.x0 + double(k) * cw + 0.1 * cw + double(s) * bw;
      const double top = std::min(base, sy.map(v)), bot = std::max(base, sy.map(v));
      c.rect(x, top, bw * 0.92, bot - top, palette_color(s), " class=\"bar\"");
    }
  c.s += "</g>\n";
  for (std::size_t k = 0; k < b.categories.size(); ++k)
  {
    // a label wider than its category: two lines, split at the space nearest its middle
    const std::string& t = b.categories[k];
    const std::size_t sp = t.find(' ', t.size() / 2), sq = t.rfind(' ', t.size() / 2);
    const std::size_t cut = sp == std::string::npos ? sq : sq == std::string::npos ? sp
                            : sp - t.size() / 2 < t.size() / 2 - sq ? sp : sq;
    const double x = c.x0 + (double(k) + 0.5) * cw;
    if (kCharWidth * double(t.size()) > cw && cut != std::string::npos) {
      c.text(x, c.y1 + 16, t.substr(0, cut), "middle", 11);
      c.text(x, c.y1 + 29, t.substr(cut + 1), "middle", 11);
    } else {
      c.text(x, c.y1 + 18, t, "middle", 11);
    }
  }
  draw_frame(c);
  draw_legend(c, legend);
  c.s += "</svg>\n";
  return c.s;
}

}  // namespace vseg::report
