// tools/run_experiment's program end to end on its smallest part: `segmented --quick` (the head
// phantom's labels at 64^3 meshed at three L_min), into a temporary directory. Checks the
// report, the CSV, the figure and the claims row, that one run at a time on two threads gives the
// same numbers as two side by side on one each, and that bad arguments fail with exit 2.
#include <doctest/doctest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>
#include <vector>

#include "cli_runner.hpp"

namespace fs = std::filesystem;
using vseg::testing::shell_quote;

namespace {

std::string experiment_binary() { return (fs::path(VSEG_CLI).parent_path() / "vseg_experiment").string(); }

std::string read_text(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
}

int run(const std::string& args, std::string* out) {
  const std::string cmd = shell_quote(experiment_binary()) + " " + args + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  REQUIRE(p);
  char buf[4096];
  while (std::size_t n = std::fread(buf, 1, sizeof buf, p)) out->append(buf, n);
  const int status = pclose(p);
  return status != -1 && WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> cells;
  std::stringstream ss(line);
  std::string c;
  while (std::getline(ss, c, ',')) cells.push_back(c);
  return cells;
}

}  // namespace

TEST_CASE("run_experiment: segmented --quick end to end writes the report, its CSV, figure and claim") {
  REQUIRE_MESSAGE(fs::exists(experiment_binary()), "build the vseg_experiment target: " << experiment_binary());
  const fs::path dir = fs::temp_directory_path() / ("vseg_test_experiment_" + std::to_string(getpid()));
  fs::remove_all(dir);
  std::string out;
  const int code = run("segmented --quick --jobs 2 --threads 1 -o " + shell_quote(dir.string()) + " --vseg " + shell_quote(VSEG_CLI), &out);
  CAPTURE(out);
  REQUIRE(code == 0);
  const std::string md = read_text(dir / "report.md");
  CHECK(md.find("## 6.3 Meshing segmented data") != std::string::npos);
  CHECK(md.find("--quick") != std::string::npos);
  CHECK(md.find("![Fig. 6.6") != std::string::npos);
  const std::string html = read_text(dir / "report.html");
  CHECK(html.find("<img src=\"fig6_6_f_vs_lmin.svg\"") != std::string::npos);
  CHECK(html.find("</html>") != std::string::npos);
  const std::string svg = read_text(dir / "fig6_6_f_vs_lmin.svg");
  CHECK(svg.find("<svg") == 0);
  CHECK(svg.find("inter-expert F") != std::string::npos);
  CHECK(svg.find("<polyline") != std::string::npos);
  CHECK(fs::file_size(dir / "fig6_7_small_structures.png") > 1000);
  // the F table: one row per L_min, F soft and bone in (0, 1]
  std::stringstream csv(read_text(dir / "segmented_f_vs_lmin.csv"));
  std::string line;
  REQUIRE(std::getline(csv, line));
  CHECK(line.rfind("L_min (mm),vertices,tets,F soft tissue,F bone", 0) == 0);
  int rows = 0;
  while (std::getline(csv, line)) {
    const std::vector<std::string> c = split(line);
    REQUIRE(c.size() >= 5);
    CHECK(std::stod(c[3]) > 0.5);
    CHECK(std::stod(c[3]) <= 1.0);
    CHECK(std::stod(c[4]) > 0.3);
    CHECK(std::stod(c[4]) <= 1.0);
    CHECK(std::stol(c[2]) > 1000);
    ++rows;
  }
  CHECK(rows == 3);
  const std::string claims = read_text(dir / "claims.csv");
  CHECK(claims.find("meshing segmented data reaches the inter-expert F") != std::string::npos);

  // the same part with one run at a time on two threads: the same numbers (the run seconds,
  // the last column of the F table, aside)
  const fs::path dir1 = dir.string() + "_serial";
  fs::remove_all(dir1);
  std::string out1;
  REQUIRE(run("segmented --quick --jobs 1 --threads 2 -o " + shell_quote(dir1.string()) + " --vseg " + shell_quote(VSEG_CLI),
              &out1) == 0);
  CHECK(read_text(dir1 / "segmented_per_label.csv") == read_text(dir / "segmented_per_label.csv"));
  auto without_last_column = [](const std::string& text) {
    std::stringstream in(text);
    std::string row, kept;
    while (std::getline(in, row)) kept += row.substr(0, row.rfind(',')) + "\n";
    return kept;
  };
  const std::string f2 = without_last_column(read_text(dir / "segmented_f_vs_lmin.csv"));
  CHECK(f2.size() > 100);
  CHECK(without_last_column(read_text(dir1 / "segmented_f_vs_lmin.csv")) == f2);
  CHECK(read_text(dir1 / "claims.csv") == claims);
  fs::remove_all(dir);
  fs::remove_all(dir1);
}

TEST_CASE("run_experiment: an unknown part or a missing vseg is one error line and exit 2") {
  REQUIRE(fs::exists(experiment_binary()));
  std::string out;
  CHECK(run("nonsense", &out) == 2);
  CHECK(out.find("unknown argument 'nonsense'") != std::string::npos);
  out.clear();
  CHECK(run("segmented --vseg /nonexistent/vseg", &out) == 2);
  CHECK(out.find("/nonexistent/vseg: not an executable vseg binary") != std::string::npos);
  out.clear();
  CHECK(run("segmented --jobs 0", &out) == 2);
  CHECK(out.find("--jobs: must be in 1..64") != std::string::npos);
}
