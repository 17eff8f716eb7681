// Outputs of a run into a directory that holds an earlier run's (issue 16): never a mix of
// old and new files. Outputs (vseg/stages.hpp) removes the earlier run's files first, those
// its report.json lists under "outputs"; other files stay.
#include <doctest/doctest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <set>
#include <string>
#include <vector>

#include "cli_runner.hpp"
#include "core/file_util.hpp"
#include "io/json.hpp"

namespace fs = std::filesystem;
using namespace vseg;
using vseg::testing::run_vseg;
using vseg::testing::shell_quote;

namespace {

std::set<std::string> files_in(const fs::path& dir) {
  std::set<std::string> names;
  for (const fs::directory_entry& e : fs::directory_iterator(dir)) names.insert(e.path().filename().string());
  return names;
}

std::set<std::string> listed_outputs(const fs::path& dir) {
  const std::vector<std::uint8_t> b = read_file_bytes((dir / "report.json").string());
  const Json j = Json::parse(std::string(b.begin(), b.end()));
  std::set<std::string> names;
  for (const Json& o : j.at("outputs").items()) names.insert(o.as_string());
  return names;
}

}  // namespace

TEST_CASE("vseg run into an earlier run's directory: its files are replaced or removed, others stay") {
  const fs::path dir = fs::temp_directory_path() / ("vseg_outputs_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  const std::string run = "run phantom:head --size 40 --quiet -o " + shell_quote(dir.string());
  auto r = run_vseg(run + " --write-intermediates");
  REQUIRE_MESSAGE(r.code == 0, r.out);
  const std::set<std::string> first = files_in(dir);
  CHECK(first.count("input.nii.gz") == 1);
  CHECK(first.count("sizing.nii.gz") == 1);
  CHECK(listed_outputs(dir) == first);  // the report lists exactly what the run wrote
  std::ofstream(dir / "notes.txt") << "a user's file\n";
  std::ofstream(dir / "region_1.stl") << "not listed: a file of the user's that looks like ours\n";

  r = run_vseg(run);  // no intermediates this time
  REQUIRE_MESSAGE(r.code == 0, r.out);
  std::set<std::string> second = files_in(dir);
  CHECK(second.count("input.nii.gz") == 0);  // the first run's intermediates are gone
  CHECK(second.count("sizing.nii.gz") == 0);
  CHECK(second.count("edges.xyz") == 0);
  CHECK(second.count("notes.txt") == 1);     // not the run's: kept
  CHECK(second.count("region_1.stl") == 1);
  second.erase("notes.txt");
  second.erase("region_1.stl");
  CHECK(listed_outputs(dir) == second);  // nothing else from the first run

  // An older report without the list: every name the pipeline writes goes (region_*.stl too).
  {
    std::ofstream(dir / "report.json") << "{\"stage_seconds\": {}}\n";
    std::ofstream(dir / "sizing.nii.gz") << "stale\n";
  }
  r = run_vseg(run);
  REQUIRE_MESSAGE(r.code == 0, r.out);
  const std::set<std::string> third = files_in(dir);
  CHECK(third.count("sizing.nii.gz") == 0);
  CHECK(third.count("region_1.stl") == 0);
  CHECK(third.count("notes.txt") == 1);
  fs::remove_all(dir);
}
