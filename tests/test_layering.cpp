// The module structure checks itself: every `#include "module/..."` under src/ must be
// allowed by the dependency table of docs/architecture.md, and the CMake links of each
// module (vseg_module(NAME DEPS ...) in CMakeLists.txt) must be exactly the modules its code
// includes (no link that no code uses, no include that only works through another link).
// The documents' file references must name files that exist.
#include <doctest/doctest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>
#include "scratch_dir.hpp"

namespace fs = std::filesystem;

namespace {

using ModuleSet = std::map<std::string, std::set<std::string>>;  // module -> modules

std::string read_text(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  REQUIRE_MESSAGE(f, p.string());
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

std::string trim(std::string s) {
  const auto b = s.find_first_not_of(" \t`");
  const auto e = s.find_last_not_of(" \t`");
  return b == std::string::npos ? "" : s.substr(b, e - b + 1);
}

// The "| module | owns | depends on |" table under "## Modules": depends-on entries that
// name a module (a folder of src/) are kept; std, OpenMP, Eigen, zlib are not modules.
ModuleSet table_dependencies(const std::string& markdown, const std::set<std::string>& modules) {
  ModuleSet out;
  std::istringstream in(markdown);
  std::string line;
  bool in_section = false;
  while (std::getline(in, line)) {
    if (line.rfind("## ", 0) == 0) in_section = line.rfind("## Modules", 0) == 0;
    if (!in_section || line.empty() || line[0] != '|') continue;
    std::vector<std::string> cells;
    std::string cell;
    for (std::size_t i = 1; i < line.size(); ++i) {
      if (line[i] == '|') {
        cells.push_back(trim(cell));
        cell.clear();
      } else {
        cell += line[i];
      }
    }
    if (cells.size() < 3 || !modules.count(cells[0])) continue;  // the header and rule rows
    std::set<std::string>& deps = out[cells[0]];
    std::istringstream d(cells[2]);
    std::string dep;
    while (std::getline(d, dep, ',')) {
      dep = trim(dep);
      if (modules.count(dep)) deps.insert(dep);
    }
  }
  return out;
}

// vseg_module(NAME DEPS vseg_a vseg_b Other::Target): the vseg_* names, without the prefix.
ModuleSet cmake_dependencies(const std::string& cmake) {
  ModuleSet out;
  const std::regex call(R"(\n\s*vseg_module\((\w+)\s+DEPS([^)]*)\))");
  for (std::sregex_iterator it(cmake.begin(), cmake.end(), call), end; it != end; ++it) {
    std::set<std::string>& deps = out[(*it)[1].str()];
    std::istringstream d((*it)[2].str());
    std::string dep;
    while (d >> dep)
      if (dep.rfind("vseg_", 0) == 0) deps.insert(dep.substr(5));
  }
  return out;
}

struct Include {
  std::string file;  // relative to src/
  int line;
  std::string target;  // module of the included header
};

// Every quoted include of the form "module/..." in src/<module>/, by module.
std::map<std::string, std::vector<Include>> module_includes(const fs::path& src) {
  std::map<std::string, std::vector<Include>> out;
  const std::regex inc(R"(^\s*#\s*include\s*"([A-Za-z0-9_]+)/[^"]+")");
  for (const auto& m : fs::directory_iterator(src)) {
    if (!m.is_directory()) continue;
    std::vector<Include>& list = out[m.path().filename().string()];
    for (const auto& f : fs::recursive_directory_iterator(m.path())) {
      if (!f.is_regular_file()) continue;
      std::istringstream text(read_text(f.path()));
      std::string line;
      int n = 0;
      std::smatch mm;
      while (std::getline(text, line)) {
        ++n;
        if (std::regex_search(line, mm, inc))
          list.push_back({fs::relative(f.path(), src).string(), n, mm[1].str()});
      }
    }
  }
  return out;
}

// The violations, one line each ("surface/x.cpp:12 includes delaunay/, not in surface's
// row of docs/architecture.md"); empty when the tree keeps the table.
std::vector<std::string> layering_violations(const fs::path& src, const ModuleSet& allowed) {
  std::vector<std::string> out;
  for (const auto& [module, includes] : module_includes(src)) {
    auto row = allowed.find(module);
    if (row == allowed.end()) {
      out.push_back("src/" + module + " has no row in the module table of docs/architecture.md");
      continue;
    }
    for (const Include& i : includes)
      if (i.target != module && !row->second.count(i.target))
        out.push_back(i.file + ":" + std::to_string(i.line) + " includes " + i.target + "/, not in " + module +
                      "'s row of docs/architecture.md");
  }
  return out;
}

std::set<std::string> module_names(const fs::path& src) {
  std::set<std::string> out;
  for (const auto& m : fs::directory_iterator(src))
    if (m.is_directory()) out.insert(m.path().filename().string());
  return out;
}

std::string joined(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += x + "\n";
  return s;
}

const fs::path kRoot = VSEG_SOURCE_DIR;

}  // namespace

TEST_CASE("layering: every include under src/ is allowed by docs/architecture.md's module table") {
  const std::set<std::string> modules = module_names(kRoot / "src");
  const ModuleSet allowed = table_dependencies(read_text(kRoot / "docs/architecture.md"), modules);
  CHECK(allowed.size() == modules.size());  // one row per module
  const std::vector<std::string> v = layering_violations(kRoot / "src", allowed);
  CHECK_MESSAGE(v.empty(), joined(v));
}

TEST_CASE("layering: each module's CMake links are exactly the modules its code includes") {
  const ModuleSet links = cmake_dependencies(read_text(kRoot / "CMakeLists.txt"));
  for (const auto& [module, includes] : module_includes(kRoot / "src")) {
    CAPTURE(module);
    std::set<std::string> used;
    for (const Include& i : includes)
      if (i.target != module) used.insert(i.target);
    REQUIRE(links.count(module));
    std::vector<std::string> unused, missing;
    for (const auto& l : links.at(module))
      if (!used.count(l)) unused.push_back("vseg_" + module + " links vseg_" + l + ", which no code of it includes");
    for (const auto& u : used)
      if (!links.at(module).count(u)) missing.push_back("src/" + module + " includes " + u + "/ without linking vseg_" + u);
    CHECK_MESSAGE(unused.empty(), joined(unused));
    CHECK_MESSAGE(missing.empty(), joined(missing));
  }
}

TEST_CASE("layering: the checker reports a forbidden include, an unknown module and nothing else") {
  // A small tree of its own: b may include a; a including b is forbidden; c has no row.
  const fs::path root = vseg::testing::temp_path("vseg_test_layering");
  fs::remove_all(root);
  fs::create_directories(root / "a");
  fs::create_directories(root / "b" / "detail");
  fs::create_directories(root / "c");
  std::ofstream(root / "a" / "a.hpp") << "#pragma once\n#include <vector>\n#include \"a/other.hpp\"\n";
  std::ofstream(root / "a" / "a.cpp") << "#include \"a/a.hpp\"\n\n  #  include \"b/b.hpp\"  // forbidden\n";
  std::ofstream(root / "b" / "detail" / "b.hpp") << "#include \"a/a.hpp\"\n// #include \"c/c.hpp\" is text\n";
  std::ofstream(root / "c" / "c.cpp") << "int c;\n";
  const std::string table =
      "# x\n\n## Modules\n\n| module | owns | depends on |\n|---|---|---|\n| a | things | core, std |\n"
      "| b | more | a, Eigen |\n\n## Other\n\n| c | not | a table row |\n";
  const std::set<std::string> modules = module_names(root);
  const ModuleSet allowed = table_dependencies(table, modules);
  CHECK(allowed.size() == 2);
  CHECK(allowed.at("b") == std::set<std::string>{"a"});
  const std::vector<std::string> v = layering_violations(root, allowed);
  REQUIRE(v.size() == 2);
  CHECK(std::count_if(v.begin(), v.end(), [](const std::string& s) {
          return s.find("a/a.cpp:3 includes b/") == 0;
        }) == 1);
  CHECK(std::count_if(v.begin(), v.end(), [](const std::string& s) { return s.find("src/c has no row") == 0; }) == 1);

  const ModuleSet links = cmake_dependencies(
      "x\nvseg_module(a DEPS vseg_core Eigen3::Eigen)\n  vseg_module(b   DEPS vseg_core vseg_a)\n"
      "function(vseg_module name)\n");
  CHECK(links.at("a") == std::set<std::string>{"core"});
  CHECK(links.at("b") == std::set<std::string>{"core", "a"});
  fs::remove_all(root);
}

TEST_CASE("docs: every repository path named in README.md and docs/*.md exists (or is marked planned)") {
  // "src/volume/edt" names edt.hpp/.cpp; a line that says "planned" may name what is not built.
  const std::regex path(R"(\b(?:src|tools|tests|docs|paper)/[A-Za-z0-9_./-]*[A-Za-z0-9_])");
  std::vector<fs::path> docs = {kRoot / "README.md"};
  for (const auto& e : fs::directory_iterator(kRoot / "docs"))
    if (e.path().extension() == ".md") docs.push_back(e.path());
  std::vector<std::string> missing;
  for (const fs::path& doc : docs) {
    std::istringstream text(read_text(doc));
    std::string line;
    int n = 0;
    while (std::getline(text, line)) {
      ++n;
      if (line.find("planned") != std::string::npos) continue;
      for (std::sregex_iterator it(line.begin(), line.end(), path), end; it != end; ++it) {
        const std::string p = it->str();
        const std::string next = line.substr(it->position() + it->length(), 1);
        if (next == "<" || next == "*") continue;  // a pattern such as tests/test_<module>.cpp
        const fs::path f = kRoot / p;
        if (fs::exists(f) || fs::exists(f.string() + ".hpp") || fs::exists(f.string() + ".cpp")) continue;
        missing.push_back(doc.filename().string() + ":" + std::to_string(n) + " names " + p);
      }
    }
  }
  CHECK_MESSAGE(missing.empty(), joined(missing));
}
