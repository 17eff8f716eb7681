#include "cohort/summary.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>

#include "classify/segment_mesh.hpp"
#include "core/error.hpp"
#include "core/file_util.hpp"
#include "io/volume_io.hpp"
#include "report/document.hpp"
#include "report/svg_plot.hpp"
#include "volume/label_metrics.hpp"
#include "volume/phantom_head.hpp"
#include "vseg/stages.hpp"

namespace vseg {
namespace {

namespace fs = std::filesystem;

// The last non-empty line of a text file ("" when there is none or no file).
std::string last_line(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::string line, last;
  while (std::getline(f, line)) {
    while (!line.empty() && (line.back() == '\r' || line.back() == ' ')) line.pop_back();
    if (!line.empty()) last = line;
  }
  return last;
}

const Json* path_find(const Json& j, std::initializer_list<const char*> keys) {
  const Json* p = &j;
  for (const char* k : keys) {
    if (!p->is_object() || !(p = p->find(k))) return nullptr;
  }
  return p;
}

// Fills the outputs of a finished run; throws Error for anything missing or unreadable.
void read_outputs(const fs::path& dir, const std::string& truth, TruthLegend legend, Json& s) {
  const fs::path report = dir / "report.json";
  const Json r = Json::parse(read_file_text(report.string()), report.string());
  const Volume<std::int32_t> tissues = convert_volume<std::int32_t>(read_volume((dir / "tissues.nii.gz").string()));
  const Vec3 h = tissues.grid().spacing;
  std::size_t soft = 0, bone = 0;
  for (std::int32_t t : tissues.data) soft += t == kTissueSoft, bone += t == kTissueBone;
  s.set("soft_mm3", double(soft) * h.x * h.y * h.z);
  s.set("bone_mm3", double(bone) * h.x * h.y * h.z);
  const Json* v = path_find(r, {"adapted_mesh", "sliver_removal", "vertices"});
  const Json* t = path_find(r, {"adapted_mesh", "sliver_removal", "tets"});
  if (!v || !t) v = path_find(r, {"adapted_mesh", "vertices"}), t = path_find(r, {"adapted_mesh", "tets"});
  if (!v || !t) fail(report.string(), "no adapted_mesh vertices and tets");
  s.set("vertices", v->as_number());
  s.set("tets", t->as_number());
  Json steps = Json::array();
  double total = 0;
  if (const Json* ps = r.find("pipeline_steps"); ps && ps->is_array()) {
    for (const Json& e : ps->items()) {
      const double sec = e.at("seconds").as_number();
      steps.push_back(Json::object({{"step", e.at("step").as_string()}, {"seconds", sec}}));
      total += sec;
    }
  }
  s.set("steps", steps);
  s.set("seconds_total", total);
  if (!truth.empty()) {
    const Volume<std::int32_t> labels = convert_volume<std::int32_t>(read_volume(truth));
    if (labels.grid().dims != tissues.grid().dims) fail(truth, "the truth's grid differs from the case's tissues.nii.gz");
    if (legend == TruthLegend::head)
      for (std::int32_t l : labels.data)
        if (l < 0 || l >= kHeadLabelCount)
          fail(truth, "label " + std::to_string(l) + " is not one of the head phantom's (0.." +
                          std::to_string(kHeadLabelCount - 1) + "): a study of other labels needs --truth-legend overlap");
    // The truth's labels grouped into tissues, then tissue against tissue (a tissue in
    // neither has no F-measure).
    const Volume<std::int32_t> grouped =
        legend == TruthLegend::head ? head_truth_tissues(labels) : match_labels(labels, tissues);
    s.set("truth_legend", truth_legend_name(legend));
    for (const LabelScore& ls : label_scores(tissues, grouped)) {
      if (ls.label == kTissueSoft) s.set("f_soft", ls.f_measure);
      if (ls.label == kTissueBone) s.set("f_bone", ls.f_measure);
    }
  }
}

std::string fmt(const char* f, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

std::string number_cell(const Json& s, const char* key, const char* f) {
  const Json* v = s.find(key);
  return v && v->is_number() ? fmt(f, v->as_number()) : "";
}

}  // namespace

TruthLegend parse_truth_legend(const std::string& name) {
  if (name == "head") return TruthLegend::head;
  if (name == "overlap") return TruthLegend::overlap;
  throw Error("--truth-legend: expected head or overlap, got '" + name + "'");
}

const char* truth_legend_name(TruthLegend l) { return l == TruthLegend::head ? "head" : "overlap"; }

Json cohort_case_status(const std::string& case_dir, int exit_code, const std::string& input, const std::string& truth,
                        TruthLegend legend) {
  const fs::path dir(case_dir);
  Json s = Json::object();
  s.set("case", fs::path(case_dir).lexically_normal().filename().string());
  s.set("input", input);
  s.set("truth", truth);
  s.set("exit_code", exit_code);
  std::string error;
  if (exit_code != 0) {
    error = last_line(dir / "stderr.txt");
    if (exit_code > 128) error = "killed by signal " + std::to_string(exit_code - 128) + (error.empty() ? "" : ": " + error);
    if (error.empty()) error = "vseg run exited with status " + std::to_string(exit_code) + " and no message";
  } else {
    try {
      Json o = s;  // all of the figures or none
      read_outputs(dir, truth, legend, o);
      s = std::move(o);
    } catch (const std::exception& e) {
      error = std::string("vseg cohort-status: ") + e.what();
    }
  }
  s.set("status", error.empty() ? "done" : "failed");
  s.set("error", error);
  return s;
}

CohortSummary cohort_summary(const std::vector<std::string>& case_dirs, const std::string& svg_name) {
  CohortSummary out;
  std::vector<Json> st;
  std::vector<std::string> steps;  // union of the step names, in order of first appearance
  for (const std::string& d : case_dirs) {
    const fs::path p = fs::path(d) / "status.json";
    Json s;
    std::error_code ec;
    if (fs::exists(p, ec)) {
      s = Json::parse(read_file_text(p.string()), p.string());
    } else {
      s = Json::object({{"case", fs::path(d).lexically_normal().filename().string()}, {"status", "missing"},
                        {"error", "no status.json (the case's job did not finish)"}});
    }
    const std::string status = s.at("status").as_string();
    out.done += status == "done";
    out.failed += status == "failed";
    out.missing += status == "missing";
    if (const Json* ss = s.find("steps"))
      for (const Json& e : ss->items())
        if (std::find(steps.begin(), steps.end(), e.at("step").as_string()) == steps.end())
          steps.push_back(e.at("step").as_string());
    st.push_back(std::move(s));
  }

  report::Table t;
  t.header = {"case", "status", "error", "soft_mm3", "bone_mm3", "vertices", "tets", "f_soft", "f_bone", "seconds_total"};
  for (const std::string& n : steps) t.header.push_back("seconds " + n);
  for (const Json& s : st) {
    std::vector<std::string> row = {s.at("case").as_string(), s.at("status").as_string(),
                                    s.find("error") ? s.at("error").as_string() : "",
                                    number_cell(s, "soft_mm3", "%.1f"), number_cell(s, "bone_mm3", "%.1f"),
                                    number_cell(s, "vertices", "%.0f"), number_cell(s, "tets", "%.0f"),
                                    number_cell(s, "f_soft", "%.4f"), number_cell(s, "f_bone", "%.4f"),
                                    number_cell(s, "seconds_total", "%.3f")};
    std::map<std::string, double> sec;
    if (const Json* ss = s.find("steps"))
      for (const Json& e : ss->items()) sec[e.at("step").as_string()] += e.at("seconds").as_number();
    for (const std::string& n : steps) row.push_back(sec.count(n) ? fmt("%.3f", sec[n]) : "");
    t.rows.push_back(std::move(row));
  }
  out.csv = t.csv();

  // The plot: per finished case the three steps that take longest on average, and the rest.
  report::BarChart chart;
  chart.title = "wall seconds per case";
  chart.y.label = "seconds";
  std::vector<std::pair<double, std::string>> mean;
  for (const std::string& n : steps) {
    double sum = 0;
    for (const Json& s : st)
      if (const Json* ss = s.find("steps"))
        for (const Json& e : ss->items())
          if (e.at("step").as_string() == n) sum += e.at("seconds").as_number();
    mean.push_back({-sum, n});
  }
  std::sort(mean.begin(), mean.end());
  const std::size_t top = std::min<std::size_t>(3, mean.size());
  for (std::size_t k = 0; k < top; ++k) chart.series_labels.push_back(mean[k].second);
  if (mean.size() > top) chart.series_labels.push_back("other steps");
  chart.values.assign(chart.series_labels.size(), {});
  for (const Json& s : st) {
    if (s.at("status").as_string() != "done") continue;
    chart.categories.push_back(s.at("case").as_string());
    std::vector<double> v(chart.series_labels.size(), 0.0);
    for (const Json& e : s.at("steps").items()) {
      std::size_t k = 0;
      while (k < top && mean[k].second != e.at("step").as_string()) ++k;
      v[std::min(k, v.size() - 1)] += e.at("seconds").as_number();
    }
    for (std::size_t k = 0; k < v.size(); ++k) chart.values[k].push_back(v[k]);
  }
  chart.width = std::max(480, 60 + 40 * int(chart.categories.size() * std::max<std::size_t>(1, chart.series_labels.size())) / 2);
  out.svg = chart.categories.empty() || chart.series_labels.empty()
                ? std::string("<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"320\" height=\"40\"><text x=\"10\" y=\"25\">"
                              "no finished case</text></svg>\n")
                : report::bar_chart_svg(chart);

  report::Document doc;
  doc.heading(1, "Study summary");
  doc.paragraph(std::to_string(st.size()) + " cases: " + std::to_string(out.done) + " done, " +
                std::to_string(out.failed) + " failed" +
                (out.missing ? ", " + std::to_string(out.missing) + " without a status" : "") +
                ". Volumes in mm³ from each case's tissues.nii.gz; vertices and tets of the final mesh; "
                "F-measures against the truth beside the case (its labels grouped into tissues by the study's truth_legend); "
                "wall seconds of the pipeline steps from report.json.");
  doc.figure(svg_name, "Wall seconds of each finished case: its three longest steps on average, and the rest.");
  doc.table(t, "", "summary.csv");
  out.html = doc.html("Study summary");
  return out;
}

}  // namespace vseg
