// DIMACS max-flow reader; see dimacs.hpp.
#include "cluster/dimacs.hpp"

#include <charconv>
#include <cmath>
#include <string>

#include "core/error.hpp"
#include "core/file_util.hpp"

namespace vseg::cluster {

namespace {

struct LineReader {
  std::string_view text;
  std::size_t pos = 0;
  std::size_t line = 0;
  bool next(std::string_view& out) {
    if (pos >= text.size()) return false;
    std::size_t e = text.find('\n', pos);
    if (e == std::string_view::npos) e = text.size();
    out = text.substr(pos, e - pos);
    if (!out.empty() && out.back() == '\r') out.remove_suffix(1);
    pos = e + 1;
    ++line;
    return true;
  }
};

// Splits on blanks into at most 8 tokens.
int tokens(std::string_view s, std::string_view* t) {
  int n = 0;
  std::size_t i = 0;
  while (i < s.size() && n < 8) {
    while (i < s.size() && (s[i] == ' ' || s[i] == '\t')) ++i;
    if (i >= s.size()) break;
    std::size_t j = i;
    while (j < s.size() && s[j] != ' ' && s[j] != '\t') ++j;
    t[n++] = s.substr(i, j - i);
    i = j;
  }
  return n;
}

}  // namespace

DimacsGraph parse_dimacs_max(std::string_view text, const std::string& name) {
  DimacsGraph g;
  LineReader r{text};
  std::string_view ln, t[8];
  bool have_p = false, have_s = false, have_t = false;
  std::uint64_t m_declared = 0;
  auto where = [&]() { return name + ":" + std::to_string(r.line); };
  auto to_u64 = [&](std::string_view s, const char* what) {
    std::uint64_t v = 0;
    auto res = std::from_chars(s.data(), s.data() + s.size(), v);
    if (res.ec != std::errc() || res.ptr != s.data() + s.size())
      throw Error(where() + ": " + what + " '" + std::string(s) + "' is not a non-negative integer");
    return v;
  };
  auto node_id = [&](std::string_view s, const char* what) -> std::uint32_t {
    std::uint64_t v = to_u64(s, what);
    if (v < 1 || v > g.num_nodes)
      throw Error(where() + ": " + what + " " + std::string(s) + " is outside 1.." + std::to_string(g.num_nodes));
    return std::uint32_t(v - 1);
  };
  while (r.next(ln)) {
    int k = tokens(ln, t);
    if (k == 0 || t[0][0] == 'c') continue;
    if (t[0] == "p") {
      if (have_p) throw Error(where() + ": second problem line");
      if (k != 4 || t[1] != "max") throw Error(where() + ": expected 'p max NODES ARCS'");
      std::uint64_t n = to_u64(t[2], "node count");
      m_declared = to_u64(t[3], "arc count");
      if (n < 2 || n >= (std::uint64_t(1) << 32) - 3) throw Error(where() + ": node count " + std::to_string(n) + " out of range");
      g.num_nodes = std::uint32_t(n);
      // Every arc line takes at least 8 bytes ("a 1 2 0\n", the last one 7): a count the
      // rest of the text cannot hold is refused before room is reserved for it.
      const std::size_t rest = r.pos < text.size() ? text.size() - r.pos : 0;
      if (m_declared > (rest + 1) / 8)
        throw Error(where() + ": arc count " + std::to_string(m_declared) + " is more than the " +
                    std::to_string(rest) + " bytes after the problem line can hold");
      g.tail.reserve(m_declared);
      g.head.reserve(m_declared);
      g.cap.reserve(m_declared);
      have_p = true;
    } else if (t[0] == "n") {
      if (!have_p) throw Error(where() + ": node line before the problem line");
      if (k != 3 || (t[2] != "s" && t[2] != "t")) throw Error(where() + ": expected 'n ID s' or 'n ID t'");
      std::uint32_t id = node_id(t[1], "node");
      if (t[2] == "s") {
        if (have_s) throw Error(where() + ": second source line");
        g.source = id;
        have_s = true;
      } else {
        if (have_t) throw Error(where() + ": second sink line");
        g.sink = id;
        have_t = true;
      }
    } else if (t[0] == "a") {
      if (!have_p) throw Error(where() + ": arc line before the problem line");
      if (k != 4) throw Error(where() + ": expected 'a FROM TO CAPACITY'");
      std::uint32_t u = node_id(t[1], "arc tail"), v = node_id(t[2], "arc head");
      double c = 0;
      auto res = std::from_chars(t[3].data(), t[3].data() + t[3].size(), c);
      if (res.ec != std::errc() || res.ptr != t[3].data() + t[3].size() || !(c >= 0) || !std::isfinite(c))
        throw Error(where() + ": capacity '" + std::string(t[3]) + "' is not a finite number >= 0");
      if (c != std::floor(c) || c >= 9007199254740992.0) g.integral = false;
      g.tail.push_back(u);
      g.head.push_back(v);
      g.cap.push_back(c);
    } else {
      throw Error(where() + ": unknown line type '" + std::string(t[0]) + "'");
    }
  }
  if (!have_p) throw Error(name + ": no problem line 'p max N M'");
  if (!have_s) throw Error(name + ": no source line 'n ID s'");
  if (!have_t) throw Error(name + ": no sink line 'n ID t'");
  if (g.source == g.sink) throw Error(name + ": source and sink are the same node");
  if (g.tail.size() != m_declared)
    throw Error(name + ": problem line declares " + std::to_string(m_declared) + " arcs, file has " +
                std::to_string(g.tail.size()));
  // Loading allocates per declared node (node_of, the graph's nodes): 30 bytes claiming 4e8
  // nodes took 14 GB. Nodes no arc touches carry no flow, so a count beyond what the arcs can
  // touch (2 M + 2) is accepted only while it stays small.
  constexpr std::uint64_t kMaxIsolatedNodes = std::uint64_t(1) << 20;
  if (g.num_nodes > 2 * std::uint64_t(m_declared) + 2 && g.num_nodes > kMaxIsolatedNodes)
    throw Error(name + ": " + std::to_string(g.num_nodes) + " nodes declared, but the " + std::to_string(m_declared) +
                " arcs touch at most " + std::to_string(2 * m_declared + 2) + " (more than " +
                std::to_string(kMaxIsolatedNodes) + " nodes need arcs that touch them)");
  return g;
}

DimacsGraph read_dimacs_max(const std::string& path) {
  std::vector<std::uint8_t> bytes = read_file_bytes(path);
  return parse_dimacs_max(std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()), path);
}

template <class T>
void load_dimacs(const DimacsGraph& in, MaxFlow<T>& g, std::vector<std::uint32_t>& node_of) {
  if (g.num_nodes() != 0) throw Error("load_dimacs: the target graph is not empty");
  if constexpr (std::is_integral_v<T>)
    if (!in.integral) throw Error("load_dimacs: non-integral capacities need a floating-point graph");
  node_of.assign(in.num_nodes, MaxFlow<T>::NONE);
  std::uint32_t n = 0;
  for (std::uint32_t v = 0; v < in.num_nodes; ++v)
    if (v != in.source && v != in.sink) node_of[v] = n++;
  g.add_nodes(n == 0 ? 1 : n);  // a lone dummy node carries s -> t arcs of a 2-node graph
  for (std::size_t a = 0; a < in.tail.size(); ++a) {
    std::uint32_t u = in.tail[a], v = in.head[a];
    T c = T(in.cap[a]);
    if (u == v || u == in.sink || v == in.source) continue;
    if (u == in.source && v == in.sink) {
      // s -> t directly: flow c at once (one node's tweights pair would do the same).
      g.add_tweights(0, c, c);
    } else if (u == in.source) {
      g.add_tweights(node_of[v], c, T(0));
    } else if (v == in.sink) {
      g.add_tweights(node_of[u], T(0), c);
    } else {
      g.add_edge(node_of[u], node_of[v], c, T(0));
    }
  }
}

template void load_dimacs<std::int64_t>(const DimacsGraph&, MaxFlow<std::int64_t>&, std::vector<std::uint32_t>&);
template void load_dimacs<double>(const DimacsGraph&, MaxFlow<double>&, std::vector<std::uint32_t>&);

}  // namespace vseg::cluster
