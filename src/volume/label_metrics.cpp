#include "volume/label_metrics.hpp"

#include <algorithm>
#include <map>

namespace vseg {

std::vector<LabelScore> label_scores(const Volume<std::int32_t>& a, const Volume<std::int32_t>& b) {
  if (a.dims != b.dims) throw Error("label_scores: the two label volumes have different dimensions");
  std::map<std::int32_t, LabelScore> rows;
  for (std::size_t n = 0; n < a.data.size(); ++n) {
    std::int32_t la = a.data[n], lb = b.data[n];
    rows[la].in_a++;
    rows[lb].in_b++;
    if (la == lb) rows[la].both++;
  }
  std::vector<LabelScore> out;
  for (auto& [label, s] : rows) {
    s.label = label;
    s.precision = s.in_a ? double(s.both) / double(s.in_a) : 0;
    s.recall = s.in_b ? double(s.both) / double(s.in_b) : 0;
    s.f_measure = s.in_a + s.in_b ? 2.0 * double(s.both) / double(s.in_a + s.in_b) : 0;
    out.push_back(s);
  }
  return out;
}

Volume<std::int32_t> match_labels(const Volume<std::int32_t>& a, const Volume<std::int32_t>& b) {
  if (a.dims != b.dims) throw Error("match_labels: the two label volumes have different dimensions");
  std::map<std::pair<std::int32_t, std::int32_t>, std::size_t> overlap;
  for (std::size_t n = 0; n < a.data.size(); ++n) overlap[{a.data[n], b.data[n]}]++;
  std::map<std::int32_t, std::pair<std::size_t, std::int32_t>> best;  // label of a -> (count, label of b)
  for (auto& [key, count] : overlap) {
    auto& cur = best[key.first];
    if (count > cur.first) cur = {count, key.second};
  }
  Volume<std::int32_t> out = a;
  for (auto& v : out.data) v = best[v].second;
  return out;
}

}  // namespace vseg
