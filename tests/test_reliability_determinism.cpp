// Determinism (issue 16): the whole pipeline and the mesher give the same outputs for 1 and 2
// threads, byte for byte, apart from timings (report.json's "seconds" keys and the peak RSS).
// OMP_NUM_THREADS sets the thread count of the vseg process run by the test.
#include <doctest/doctest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include "cli_runner.hpp"
#include "core/file_util.hpp"
#include "io/json.hpp"
#include "scratch_dir.hpp"

namespace fs = std::filesystem;
using namespace vseg;
using vseg::testing::Scratch;
using vseg::testing::run_vseg;
using vseg::testing::shell_quote;

namespace {

std::string read_text(const fs::path& p) {
  const std::vector<std::uint8_t> b = read_file_bytes(p.string());
  return std::string(b.begin(), b.end());
}

// j without its timings: every member whose key holds "seconds" (a number or a table of
// them) and the peak resident sizes. Counted: how many were dropped.
Json without_timings(const Json& j, std::size_t& dropped) {
  if (j.is_array()) {
    std::vector<Json> items;
    for (const Json& x : j.items()) items.push_back(without_timings(x, dropped));
    return Json::array(std::move(items));
  }
  if (!j.is_object()) return j;
  Json out = Json::object();
  for (const auto& [key, value] : j.members()) {
    if (key.find("seconds") != std::string::npos || key.find("peak_rss") != std::string::npos) {
      ++dropped;
      continue;
    }
    out.set(key, without_timings(value, dropped));
  }
  return out;
}

// vseg run with OMP_NUM_THREADS = threads (the child inherits the variable), restored after.
vseg::testing::CliRun run_threads(int threads, const std::string& args) {
  const char* old = std::getenv("OMP_NUM_THREADS");
  const std::string saved = old ? old : "";
  ::setenv("OMP_NUM_THREADS", std::to_string(threads).c_str(), 1);
  vseg::testing::CliRun r = run_vseg(args);
  if (old) ::setenv("OMP_NUM_THREADS", saved.c_str(), 1);
  else ::unsetenv("OMP_NUM_THREADS");
  return r;
}

std::set<std::string> files_in(const fs::path& dir) {
  std::set<std::string> names;
  for (const fs::directory_entry& e : fs::directory_iterator(dir)) names.insert(e.path().filename().string());
  return names;
}

}  // namespace

TEST_CASE("vseg run: the same outputs for 1 and 2 threads, byte for byte, apart from timings") {
  Scratch tmp("vseg_determinism");
  const fs::path one = tmp.dir / "t1", two = tmp.dir / "t2";
  const std::string args = "run phantom:head --size 56 --quiet -o ";
  auto r1 = run_threads(1, args + shell_quote(one.string()));
  REQUIRE_MESSAGE(r1.code == 0, r1.out);
  auto r2 = run_threads(2, args + shell_quote(two.string()));
  REQUIRE_MESSAGE(r2.code == 0, r2.out);
  // The summary on stdout, but for its last line (the directory and the total time).
  const std::string_view o1 = r1.out, o2 = r2.out;
  CHECK(o1.substr(0, o1.find("outputs in")) == o2.substr(0, o2.find("outputs in")));
  const std::set<std::string> names = files_in(one);
  CHECK(names == files_in(two));
  CHECK(names.count("mesh.vtu") == 1);
  CHECK(names.count("labels.nii.gz") == 1);
  CHECK(names.count("bone.stl") == 1);
  for (const std::string& n : names) {
    if (n == "report.json") continue;
    CHECK_MESSAGE(read_text(one / n) == read_text(two / n), n, " differs between 1 and 2 threads");
  }
  std::size_t d1 = 0, d2 = 0;
  const Json j1 = without_timings(Json::parse(read_text(one / "report.json")), d1);
  const Json j2 = without_timings(Json::parse(read_text(two / "report.json")), d2);
  CHECK(d1 > 10);  // the timings were there, and dropped
  CHECK(d1 == d2);
  CHECK(j1.dump() == j2.dump());
}

TEST_CASE("vseg mesh: the same mesh for 1 and 2 threads") {
  Scratch tmp("vseg_determinism");
  const std::string in = (tmp.dir / "head.nii.gz").string();
  REQUIRE(run_vseg("phantom head --size 64 -q -o " + shell_quote(in)).code == 0);
  for (int t = 1; t <= 2; ++t) {
    const std::string out = (tmp.dir / (t == 1 ? "m1.vtu" : "m2.vtu")).string();
    auto r = run_threads(t, "mesh " + shell_quote(in) + " -q -o " + shell_quote(out));
    REQUIRE_MESSAGE(r.code == 0, r.out);
  }
  const std::string m1 = read_text(tmp.dir / "m1.vtu");
  CHECK(m1.size() > 100000);  // a mesh of thousands of tets
  CHECK(m1 == read_text(tmp.dir / "m2.vtu"));
}
