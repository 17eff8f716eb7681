// Tests of the cohort module (src/cohort) and `vseg cohort`: case discovery, the workflow's
// files, each case's status and the study's summary; the Snakefile parsed and run by
// snakemake on a study of broken cases (skipped, visibly, where snakemake is missing).
// tools/test_cohort.sh runs real studies locally and on Slurm.
#include <doctest/doctest.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "classify/segment_mesh.hpp"
#include "cli_runner.hpp"
#include "cohort/cases.hpp"
#include "cohort/summary.hpp"
#include "cohort/workflow.hpp"
#include "core/file_util.hpp"
#include "io/json.hpp"
#include "io/volume_io.hpp"
#include "skip.hpp"
#include "volume/phantom_head.hpp"

using namespace vseg;
namespace fs = std::filesystem;

namespace {

fs::path fresh_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("vseg_cohort_" + std::to_string(::getpid())) / name;
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

void write_text(const fs::path& p, const std::string& s) {
  std::ofstream f(p, std::ios::binary);
  f << s;
}

Volume<std::uint8_t> small_volume(int nx, int ny, int nz) {
  Volume<std::uint8_t> v(nx, ny, nz);
  for (std::size_t i = 0; i < v.data.size(); ++i) v.data[i] = std::uint8_t(i % 3);
  return v;
}

bool have_snakemake() { return std::system("command -v snakemake >/dev/null 2>&1") == 0; }

std::string read_text(const fs::path& p) { return read_file_text(p.string()); }

int count(const std::string& s, const std::string& what) {
  int n = 0;
  for (std::size_t p = s.find(what); p != std::string::npos; p = s.find(what, p + 1)) ++n;
  return n;
}

}  // namespace

TEST_CASE("cohort cases: a directory's volumes and DICOM folders, truths beside them, the rest skipped") {
  const fs::path d = fresh_dir("cases");
  write_volume((d / "ct 01.nii.gz").string(), small_volume(5, 6, 7));
  write_volume((d / "ct 01_labels.nii.gz").string(), small_volume(5, 6, 7));
  write_volume((d / "b.nii").string(), small_volume(4, 4, 4));
  write_volume((d / "c.mhd").string(), small_volume(3, 3, 3));  // c.mhd + c.raw: one case
  write_text(d / "notes.txt", "not a volume");
  write_text(d / ".hidden.nii", "hidden");
  fs::create_directories(d / "series1");
  std::string dcm(132, '\0');
  dcm.replace(128, 4, "DICM");
  write_text(d / "series1" / "IM0001", dcm);
  fs::create_directories(d / "other");
  write_text(d / "other" / "x.bin", "xyz");
  fs::create_directories(d / "out");  // the cohort's own output folder

  const CaseList list = find_cohort_cases(d.string(), (d / "out").string());
  REQUIRE(list.cases.size() == 4);
  CHECK(list.cases[0].name == "b");
  CHECK(list.cases[1].name == "c");
  CHECK(list.cases[2].name == "ct_01");
  CHECK(list.cases[3].name == "series1");
  CHECK(list.cases[2].truth == fs::absolute(d / "ct 01_labels.nii.gz").lexically_normal().string());
  CHECK(list.cases[0].truth.empty());
  CHECK(list.cases[0].voxels == 64);
  CHECK(list.cases[0].voxels_from_header);
  CHECK(list.cases[2].voxels == 210);  // 5 x 6 x 7 from the gzip'd header
  CHECK(list.cases[2].voxels_from_header);
  CHECK(!list.cases[3].voxels_from_header);
  CHECK(list.cases[3].voxels == 66);  // 132 bytes on disk / 2
  for (const CohortCase& c : list.cases) CHECK(c.mem_mb == cohort_mem_mb(c.voxels));
  CHECK(list.skipped.size() == 2);  // notes.txt and other/
  CHECK(fs::path(list.cases[3].input).is_absolute());
}

TEST_CASE("cohort cases: a list file, relative to its folder; errors name the line or the clash") {
  const fs::path d = fresh_dir("list");
  write_volume((d / "a.nii.gz").string(), small_volume(2, 3, 4));
  write_text(d / "broken.nii.gz", "this is not gzip");
  write_text(d / "list.txt", "# a study\n\na.nii.gz\n  broken.nii.gz  \n");
  const CaseList list = find_cohort_cases((d / "list.txt").string());
  REQUIRE(list.cases.size() == 2);
  CHECK(list.cases[0].name == "a");
  CHECK(list.cases[0].voxels == 24);
  CHECK(list.cases[1].name == "broken");
  CHECK(!list.cases[1].voxels_from_header);  // no header: the size estimate, no exception
  CHECK(list.cases[1].voxels == 16);  // a .gz file: its bytes

  write_text(d / "missing.txt", "a.nii.gz\nnope.nii\n");
  CHECK_THROWS_WITH(find_cohort_cases((d / "missing.txt").string()), doctest::Contains("line 2: no such file"));
  write_volume((d / "a.nii").string(), small_volume(2, 2, 2));
  write_text(d / "twice.txt", "a.nii.gz\na.nii\n");
  CHECK_THROWS_WITH(find_cohort_cases((d / "twice.txt").string()), doctest::Contains("two cases named 'a'"));
  CHECK_THROWS_WITH(find_cohort_cases((d / "a.nii").string()), doctest::Contains("a volume file"));
  const fs::path empty = fresh_dir("empty");
  CHECK_THROWS_WITH(find_cohort_cases(empty.string()), doctest::Contains("no case found"));
  CHECK(cohort_case_name("/x/y/ct 2+3.inr.gz") == "ct_2_3");
  CHECK(cohort_case_name("/x/series/") == "series");
}

TEST_CASE("cohort workflow: config.yaml holds the study, quoted; the Snakefile is the same for every study") {
  CohortConfig c;
  c.vseg = "/opt/vseg \"x\"/vseg";
  c.run_options = {"--K", "0.5", "--tissue", "bone,soft"};
  c.threads = 3;
  CohortCase k;
  k.name = "a";
  k.input = "/data/a\\b.nii.gz";
  k.truth = "/data/a_labels.nii.gz";
  k.voxels = 1000;
  k.voxels_from_header = true;
  k.mem_mb = cohort_mem_mb(1000);
  c.cases = {k};
  const std::string y = cohort_config_yaml(c);
  CHECK(y.find("vseg: \"/opt/vseg \\\"x\\\"/vseg\"\n") != std::string::npos);
  CHECK(y.find("run_options: [\"--K\", \"0.5\", \"--tissue\", \"bone,soft\"]\n") != std::string::npos);
  CHECK(y.find("threads: 3\n") != std::string::npos);
  CHECK(y.find("    input: \"/data/a\\\\b.nii.gz\"\n") != std::string::npos);
  CHECK(y.find("    mem_mb: 256\n") != std::string::npos);
  CHECK(yaml_quote("tab\there") == "\"tab\\x09here\"");
  CHECK(cohort_mem_mb(0) == 256);
  CHECK(cohort_mem_mb(std::uint64_t(1) << 20) == 356);  // 256 MB + 100 bytes per voxel
  const std::string s = cohort_snakefile();
  CHECK(s.find("configfile: \"config.yaml\"") != std::string::npos);
  CHECK(s.find("cohort-status") != std::string::npos);
  CHECK(s.find("cohort-summary") != std::string::npos);
}

TEST_CASE("cohort status: tissue volumes, mesh counts, step times and tissue F-measures of a finished case") {
  const fs::path d = fresh_dir("status_done");
  Grid g;
  g.dims = {6, 5, 4};
  g.spacing = {0.5, 1, 2};  // 1 mm^3 per voxel
  Volume<std::uint8_t> tissues(g), truth(g);
  // Tissues: slab x < 2 air, 2 <= x < 4 soft, x >= 4 bone. Truth labels: 0 air, 5 and 6 soft
  // tissue (split in y), 9 bone, shifted by one voxel in x from the segmentation.
  for (int k = 0; k < 4; ++k)
    for (int j = 0; j < 5; ++j)
      for (int i = 0; i < 6; ++i) {
        tissues(i, j, k) = std::uint8_t(i < 2 ? kTissueAir : i < 4 ? kTissueSoft : kTissueBone);
        truth(i, j, k) = std::uint8_t(i < 2 ? 0 : i < 5 ? (j < 2 ? 5 : 6) : 9);
      }
  write_volume((d / "tissues.nii.gz").string(), tissues);
  write_volume((d / "truth.nii.gz").string(), truth);
  write_text(d / "report.json",
             R"({"adapted_mesh": {"vertices": 10, "tets": 20, "sliver_removal": {"vertices": 8, "tets": 17}},
                 "pipeline_steps": [{"step": "input", "seconds": 0.5}, {"step": "adapted mesh", "seconds": 2.25}]})");
  const Json s = cohort_case_status(d.string(), 0, "/in/x.nii.gz", (d / "truth.nii.gz").string(), TruthLegend::overlap);
  CHECK(s.at("status").as_string() == "done");
  CHECK(s.at("error").as_string() == "");
  CHECK(s.at("case").as_string() == "status_done");
  CHECK(s.at("soft_mm3").as_number() == 2 * 5 * 4);
  CHECK(s.at("bone_mm3").as_number() == 2 * 5 * 4);
  CHECK(s.at("vertices").as_number() == 8);
  CHECK(s.at("tets").as_number() == 17);
  CHECK(s.at("seconds_total").as_number() == 2.75);
  CHECK(s.at("steps").size() == 2);
  // By hand: truth soft (5, 6) = x in 2..4 (60 voxels), truth bone = x = 5 (20); ours soft 40
  // (inside truth soft), bone 40 (20 of them truth bone). F = 2|A n B| / (|A| + |B|).
  CHECK(s.at("f_soft").as_number() == doctest::Approx(2.0 * 40 / (40 + 60)));
  CHECK(s.at("f_bone").as_number() == doctest::Approx(2.0 * 20 / (40 + 20)));

  // Label 9 is not the head phantom's: under its legend the case fails, saying so, with none
  // of the figures it did read.
  const Json h = cohort_case_status(d.string(), 0, "/in/x.nii.gz", (d / "truth.nii.gz").string(), TruthLegend::head);
  CAPTURE(h.dump(-1));
  CHECK(h.at("status").as_string() == "failed");
  CHECK(h.at("error").as_string().find("label 9 is not one of the head phantom's") != std::string::npos);
  CHECK(!h.contains("soft_mm3"));

  // Without a truth no F-measure; without tissues.nii.gz the case has failed, saying why.
  CHECK(!cohort_case_status(d.string(), 0, "/in/x.nii.gz", "").contains("f_soft"));
  fs::remove(d / "tissues.nii.gz");
  const Json f = cohort_case_status(d.string(), 0, "/in/x.nii.gz", "");
  CHECK(f.at("status").as_string() == "failed");
  CHECK(f.at("error").as_string().find("tissues.nii.gz") != std::string::npos);
}

TEST_CASE("cohort status: the head legend groups as vseg run scores the phantom; overlap follows the segmentation") {
  const fs::path d = fresh_dir("status_legend");
  Grid g;
  g.dims = {6, 5, 4};
  Volume<std::uint8_t> tissues(g), truth(g);
  // Ours: air for x < 3, soft beyond. Truth: air x < 2, fat at x = 2 (segmented as air), skin
  // and brain (soft) beyond, one voxel of sinus (air) at the far corner, segmented as soft.
  for (int k = 0; k < 4; ++k)
    for (int j = 0; j < 5; ++j)
      for (int i = 0; i < 6; ++i) {
        tissues(i, j, k) = std::uint8_t(i < 3 ? kTissueAir : kTissueSoft);
        truth(i, j, k) = std::uint8_t(i < 2 ? HeadLabel::air : i == 2 ? HeadLabel::fat : j < 2 ? HeadLabel::soft : HeadLabel::grey);
      }
  truth(5, 4, 3) = std::uint8_t(HeadLabel::sinus);
  write_volume((d / "tissues.nii.gz").string(), tissues);
  write_volume((d / "truth.nii.gz").string(), truth);
  write_text(d / "report.json", R"({"adapted_mesh": {"vertices": 1, "tets": 1}, "pipeline_steps": []})");
  const std::string t = (d / "truth.nii.gz").string();
  const Json head = cohort_case_status(d.string(), 0, "x", t, TruthLegend::head);
  const Json overlap = cohort_case_status(d.string(), 0, "x", t, TruthLegend::overlap);
  REQUIRE(head.at("status").as_string() == "done");
  REQUIRE(overlap.at("status").as_string() == "done");
  // Head legend: truth soft = fat + skin + brain = x >= 2 minus the sinus voxel (79); ours 60,
  // 59 of them in it. Overlap: fat goes to air, the sinus voxel to soft: truth soft = ours.
  CHECK(head.at("f_soft").as_number() == doctest::Approx(2.0 * 59 / (60 + 79)));
  CHECK(overlap.at("f_soft").as_number() == doctest::Approx(1.0));
  CHECK(!head.contains("f_bone"));  // no bone in either: no F-measure
  CHECK(head.at("truth_legend").as_string() == "head");
  CHECK(parse_truth_legend("overlap") == TruthLegend::overlap);
  CHECK_THROWS_WITH(parse_truth_legend("x"), doctest::Contains("head or overlap"));
}

TEST_CASE("cohort status: a failed run keeps its last error line; a killed one says by which signal") {
  const fs::path d = fresh_dir("status_failed");
  write_text(d / "stderr.txt", "some warning\nvseg run: /in/b.nii.gz: not a gzip file\n\n");
  const Json s = cohort_case_status(d.string(), 2, "/in/b.nii.gz", "");
  CHECK(s.at("status").as_string() == "failed");
  CHECK(s.at("exit_code").as_number() == 2);
  CHECK(s.at("error").as_string() == "vseg run: /in/b.nii.gz: not a gzip file");
  CHECK(!s.contains("soft_mm3"));
  fs::remove(d / "stderr.txt");
  CHECK(cohort_case_status(d.string(), 137, "x", "").at("error").as_string() == "killed by signal 9");
  CHECK(cohort_case_status(d.string(), 1, "x", "").at("error").as_string().find("status 1") != std::string::npos);
}

TEST_CASE("cohort summary: one row per case (done, failed, missing), CSV quoting, the plot linked") {
  const fs::path d = fresh_dir("summary");
  fs::create_directories(d / "a");
  fs::create_directories(d / "b");
  fs::create_directories(d / "c");
  write_text(d / "a" / "status.json",
             R"({"case": "a", "status": "done", "error": "", "soft_mm3": 1234.5, "bone_mm3": 10, "vertices": 8, "tets": 17,
                 "steps": [{"step": "input", "seconds": 0.5}, {"step": "adapted mesh", "seconds": 2.25}], "seconds_total": 2.75})");
  write_text(d / "b" / "status.json", R"({"case": "b", "status": "failed", "error": "vseg run: b: bad, very \"bad\""})");
  const CohortSummary s = cohort_summary({(d / "a").string(), (d / "b").string(), (d / "c").string()}, "t.svg");
  CHECK(s.done == 1);
  CHECK(s.failed == 1);
  CHECK(s.missing == 1);
  CHECK(s.csv.rfind("case,status,error,soft_mm3,bone_mm3,vertices,tets,f_soft,f_bone,seconds_total,seconds input,seconds adapted mesh\n", 0) == 0);
  CHECK(s.csv.find("\na,done,,1234.5,10.0,8,17,,,2.750,0.500,2.250\n") != std::string::npos);
  CHECK(s.csv.find("\nb,failed,\"vseg run: b: bad, very \"\"bad\"\"\",,,,,,,,,\n") != std::string::npos);
  CHECK(s.csv.find("\nc,missing,") != std::string::npos);
  CHECK(s.html.find("t.svg") != std::string::npos);
  CHECK(s.html.find("1 done, 1 failed") != std::string::npos);
  CHECK(s.svg.find("<svg") != std::string::npos);
  CHECK(s.svg.find(">a<") != std::string::npos);  // the finished case is a category; b is not
  CHECK(s.svg.find(">b<") == std::string::npos);
}

TEST_CASE("vseg cohort: writes the workflow; run options are checked against vseg run before anything is written") {
  using vseg::testing::run_vseg;
  using vseg::testing::shell_quote;
  const fs::path d = fresh_dir("cli");
  fs::create_directories(d / "in");
  write_volume((d / "in" / "a.nii.gz").string(), small_volume(4, 4, 4));
  const fs::path out = d / "study";
  auto r = run_vseg("cohort " + shell_quote((d / "in").string()) + " -o " + shell_quote(out.string()) + " --threads 1 -- --K 0.5 --size=48");
  REQUIRE_MESSAGE(r.code == 0, r.out);
  CHECK(r.out.find("1 cases") != std::string::npos);
  const std::string y = read_text(out / "config.yaml");
  CHECK(y.find("run_options: [\"--K\", \"0.5\", \"--size=48\"]") != std::string::npos);
  CHECK(y.find("threads: 1\n") != std::string::npos);
  CHECK(y.find("truth_legend: \"head\"\n") != std::string::npos);
  CHECK(read_text(out / "Snakefile") == cohort_snakefile());

  const fs::path out2 = d / "study2";
  r = run_vseg("cohort " + shell_quote((d / "in").string()) + " -o " + shell_quote(out2.string()) + " -- --bogus 1");
  CHECK(r.code == 2);
  CHECK(r.out.find("vseg cohort: vseg run options:") != std::string::npos);
  CHECK(r.out.find("--bogus") != std::string::npos);
  r = run_vseg("cohort " + shell_quote((d / "in").string()) + " -o " + shell_quote(out2.string()) + " -- --truth x.nii");
  CHECK(r.code == 2);
  CHECK(r.out.find("the cohort sets it") != std::string::npos);
  r = run_vseg("cohort " + shell_quote((d / "nothing").string()) + " -o " + shell_quote(out2.string()));
  CHECK(r.code == 2);
  CHECK(r.out.find("neither a directory nor a readable list file") != std::string::npos);
  CHECK(!fs::exists(out2));  // no half-written output
  r = run_vseg("cohort " + shell_quote((d / "in").string()) + " -o " + shell_quote(out2.string()) + " --slurm");
  CHECK(r.code == 2);
  CHECK(!fs::exists(out2));
}

TEST_CASE("vseg cohort: the Snakefile parses (snakemake -n) and runs a study whose cases fail, recording them" *
          doctest::skip(vseg::testing::skip_unless(have_snakemake(), "snakemake (apt-get install snakemake)"))) {
  using vseg::testing::run_vseg;
  using vseg::testing::shell_quote;
  const fs::path d = fresh_dir("snake");
  fs::create_directories(d / "in");
  write_text(d / "in" / "broken.nii.gz", "not a gzip file");
  write_text(d / "in" / "empty.nii", "");
  const fs::path out = d / "study";
  auto r = run_vseg("cohort " + shell_quote((d / "in").string()) + " -o " + shell_quote(out.string()) + " --threads 1");
  REQUIRE_MESSAGE(r.code == 0, r.out);
  const std::string sm = "cd " + shell_quote(out.string()) + " && snakemake --cores 1 --keep-going";
  auto dry = [&]() {
    const std::string log = (d / "dry.txt").string();
    const int code = std::system((sm + " -n >" + shell_quote(log) + " 2>&1").c_str());
    return std::make_pair(code, read_text(log));
  };
  auto [code, text] = dry();
  REQUIRE_MESSAGE(code == 0, text);
  CAPTURE(text);
  CHECK(text.find("case") != std::string::npos);
  CHECK(text.find("summary") != std::string::npos);
  CHECK(count(text, "rule case:") == 2);
  CHECK(count(text, "rule summary:") == 1);

  REQUIRE(std::system((sm + " --quiet >/dev/null 2>&1").c_str()) == 0);  // the failed cases do not fail the workflow
  const std::string csv = read_text(out / "summary.csv");
  CAPTURE(csv);
  CHECK(csv.find("\nbroken,failed,") != std::string::npos);
  CHECK(csv.find("\nempty,failed,") != std::string::npos);
  CHECK(csv.find("broken.nii.gz") != std::string::npos);  // the error line names the file
  CHECK(fs::exists(out / "summary.html"));
  CHECK(fs::exists(out / "summary_timings.svg"));
  const Json st = Json::parse(read_text(out / "cases" / "broken" / "status.json"));
  CHECK(st.at("exit_code").as_number() == 2);

  std::tie(code, text) = dry();
  CHECK(code == 0);
  CHECK(text.find("Nothing to be done") != std::string::npos);  // the rerun does nothing
  fs::remove_all(out / "cases" / "empty");
  std::tie(code, text) = dry();
  CHECK(count(text, "rule case:") == 1);  // that case only, then the summary
  CHECK(count(text, "rule summary:") == 1);
  CHECK(text.find("cases/empty/status.json") != std::string::npos);
}
