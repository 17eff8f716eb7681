// Tests of the vseg command line as a user meets it: the option tables behind parsing and
// --help (tools/vseg/cli.hpp), every command's help, the option convention, errors printed
// once, `vseg info` on meshes, and `vseg delaunay` keeping the caller's point numbering.
#include <doctest/doctest.h>

#include "cli_runner.hpp"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <set>
#include <sstream>
#include <string>
#include <unistd.h>
#include <vector>

#include "delaunay/triangulation.hpp"
#include "io/mesh_io.hpp"
#include "io/volume_io.hpp"

// The parser itself, compiled into this test (the vseg binary is not a library).
#include "../tools/vseg/cli.cpp"

using namespace vseg;
namespace fs = std::filesystem;

namespace {

using vseg::testing::run_vseg;

fs::path tmpdir() {
  fs::path d = fs::temp_directory_path() / ("vseg_test_cli_" + std::to_string(::getpid()));
  fs::create_directories(d);
  return d;
}

std::vector<std::string> lines_of(const std::string& s) {
  std::vector<std::string> out;
  std::istringstream in(s);
  for (std::string l; std::getline(in, l);) out.push_back(l);
  return out;
}

std::size_t count_of(const std::string& s, const std::string& what) {
  std::size_t n = 0;
  for (std::size_t p = s.find(what); p != std::string::npos; p = s.find(what, p + 1)) ++n;
  return n;
}

bool is_thesis_symbol(const std::string& s) {
  return s == "--K" || s == "--T_avg" || s == "--L_min" || s == "--alpha" || s == "--alpha_min";
}

bool is_kebab(const std::string& s) {  // "--abc-def", at least two letters
  if (s.size() < 4 || s.compare(0, 2, "--") || !std::islower((unsigned char)s[2])) return false;
  for (std::size_t i = 2; i < s.size(); ++i)
    if (!(std::islower((unsigned char)s[i]) || std::isdigit((unsigned char)s[i]) || (s[i] == '-' && s[i - 1] != '-')))
      return false;
  return s.back() != '-';
}

// One option line of a command's help: "  -o, --output FILE   text (default X)".
struct HelpOption {
  std::vector<std::string> spellings;
  std::string arg, text, def;  // def: "required" or the text after "default "
};

// The "options:" section of `vseg CMD --help`; fails the test on a malformed line.
std::vector<HelpOption> parse_options(const std::string& help) {
  std::vector<HelpOption> out;
  const std::vector<std::string> ls = lines_of(help);
  auto it = std::find(ls.begin(), ls.end(), "options:");
  if (it == ls.end()) return out;
  for (++it; it != ls.end() && !it->empty(); ++it) {
    const std::string& l = *it;
    CAPTURE(l);
    REQUIRE(l.rfind("  -", 0) == 0);
    const std::size_t gap = l.find("  ", 2);
    REQUIRE(gap != std::string::npos);
    HelpOption o;
    std::istringstream head(l.substr(2, gap - 2));
    for (std::string w; head >> w;) {
      if (w.back() == ',') w.pop_back();
      if (w[0] == '-') o.spellings.push_back(w);
      else o.arg = w;
    }
    std::string tail = l.substr(gap);
    tail.erase(0, tail.find_first_not_of(' '));
    if (tail.size() > 11 && tail.compare(tail.size() - 11, 11, " (required)") == 0) {
      o.def = "required";
      o.text = tail.substr(0, tail.size() - 11);
    } else {
      const std::size_t d = tail.rfind(" (default ");
      REQUIRE_MESSAGE(d != std::string::npos, "no default");
      REQUIRE(tail.back() == ')');
      o.def = tail.substr(d + 10, tail.size() - d - 11);
      o.text = tail.substr(0, d);
    }
    out.push_back(o);
  }
  return out;
}

std::vector<std::string> help_commands() {
  const auto r = run_vseg("--help");
  REQUIRE(r.code == 0);
  std::vector<std::string> names;
  for (const std::string& l : lines_of(r.out))
    if (l.size() > 2 && l[0] == ' ' && l[1] == ' ' && l[2] != ' ') names.push_back(l.substr(2, l.find(' ', 2) - 2));
  return names;
}

}  // namespace

// ---- the parser ------------------------------------------------------------------------

TEST_CASE("cli::Args: the option table decides names, values, defaults and errors") {
  const cli::Command cmd{
      .name = "t",
      .options =
          {
              cli::required("-o, --output", "FILE", "output"),
              cli::option("--L_min", "MM", "1.5", "minimal edge length"),
              cli::option("--shift", "X", "0", "shift"),
              cli::described("--threads", "N", "all threads", "threads"),
              cli::described("--window", "LO:HI", "none", "window").repeated(),
              cli::flag("--check", "check"),
          },
  };
  auto args = [&](std::vector<std::string> v) { return cli::Args(cmd, std::move(v)); };

  cli::Args a = args({"in.nii", "--shift", "-5", "--output=out.nii", "--window", "-1:2", "--window", "3:4", "--check"});
  CHECK(a.positional("IN") == "in.nii");
  CHECK(a.take_double("--shift") == -5);           // a negative value, known to be a value
  CHECK(a.take_string("-o") == "out.nii");         // any spelling, "=value" form
  CHECK(a.take_double("--L_min") == 1.5);          // the table's default
  CHECK(a.take_int("--threads", 0) == 0);          // described: the command's fallback
  CHECK(*a.take("--window") == "-1:2");
  CHECK(*a.take("--window") == "3:4");
  CHECK(!a.take("--window"));
  CHECK(a.take_flag("--check"));
  CHECK_NOTHROW(a.finish());

  // Programming errors: names not in the table, getters of the wrong kind.
  cli::Args b = args({"-o", "x"});
  CHECK_THROWS_AS(b.take("--nope"), cli::TableError);
  CHECK_THROWS_AS(b.take_double("--L_min", 2.0), cli::TableError);  // a second default
  CHECK_THROWS_AS(b.take_double("--threads"), cli::TableError);     // no plain default
  CHECK_THROWS_AS(b.take_flag("--shift"), cli::TableError);
  CHECK_THROWS_AS(b.take("--check"), cli::TableError);

  // User errors, each naming the option; none repeats the command as a "t:" prefix.
  auto error_of = [&](std::vector<std::string> v, bool take_all) {
    try {
      cli::Args c = args(std::move(v));
      if (take_all) {
        c.take_string("--output");
        c.take_double("--shift");
      }
      c.finish();
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  CHECK(error_of({"-o", "x", "--foo"}, false) == "unknown option --foo (see vseg t --help)");
  CHECK(error_of({"-o", "x", "--shift"}, true) == "option --shift needs a value X");
  CHECK(error_of({"-o", "x", "--shift", "abc"}, true) == "option --shift expects a number, got 'abc'");
  CHECK(error_of({"-o", "x", "-o", "y"}, false) == "option -o, --output given twice");
  CHECK(error_of({"--check=1"}, false) == "option --check takes no value");
  CHECK(error_of({}, true) == "missing -o/--output FILE (see vseg t --help)");
  CHECK(error_of({"-o", "x", "extra"}, true) == "unexpected argument 'extra' (see vseg t --help)");
  CHECK(error_of({"-o", "x", "--check"}, true) == "option --check does not apply here (see vseg t --help)");
}

TEST_CASE("cli::Registrar: option tables that break the convention are refused") {
  auto reg = [](cli::Option o) {
    cli::Registrar r{{.name = "bad", .options = {o}}};
  };
  CHECK_THROWS_AS(reg(cli::option("--t", "T", "1", "single-letter long option")), cli::TableError);
  CHECK_THROWS_AS(reg(cli::option("--maxIter", "N", "1", "camel case")), cli::TableError);
  CHECK_THROWS_AS(reg(cli::option("--max_iter", "N", "1", "snake case, not a thesis symbol")), cli::TableError);
  CHECK_THROWS_AS(reg(cli::option("--iterations", "N", "1", "")), cli::TableError);  // no description
  CHECK_THROWS_AS(reg(cli::option("--iterations", "N", "", "no default")), cli::TableError);
  CHECK_THROWS_AS(reg(cli::option("--quiet", "N", "1", "clashes with a global option")), cli::TableError);
  CHECK_NOTHROW(reg(cli::option("--T_avg", "MM", "50", "a thesis symbol")));
  CHECK_NOTHROW(reg(cli::option("--max-classes", "N", "8", "kebab-case")));
  CHECK(cli::num(0.1) == "0.1");
  CHECK(cli::num(-0.53) == "-0.53");
  CHECK(cli::num(1e-7) == "1e-07");
}

// ---- help and convention ---------------------------------------------------------------

TEST_CASE("vseg --help: commands grouped by pipeline stage, in the README's order") {
  const auto r = run_vseg("--help");
  REQUIRE(r.code == 0);
  std::vector<std::string> headers;
  for (const std::string& l : lines_of(r.out))
    if (!l.empty() && l[0] != ' ' && l.back() == ':') headers.push_back(l);
  CHECK(headers == std::vector<std::string>{"whole pipeline:", "data:", "image stages:", "Delaunay:", "baselines:",
                                            "evaluation:"});
  CHECK(help_commands() == std::vector<std::string>{"run", "mesh", "cohort", "cohort-status", "cohort-summary", "info", "convert", "phantom", "resample", "filter", "edges", "corners",
                                                    "distance", "sizing", "slice", "delaunay", "surface",
                                                    "decimate", "fcm", "gmm", "cut", "maxflow", "eval", "render"});
}

TEST_CASE("vseg CMD --help: every option on its own line with a description and a default, one convention") {
  // Options a command that writes a file must have, and names that are gone.
  const std::set<std::string> writers = {"run",    "mesh", "cohort", "cohort-summary", "convert", "phantom",  "resample", "filter", "edges", "corners", "distance",
                                         "sizing", "slice",   "delaunay", "surface", "decimate", "fcm", "cut", "render"};
  const std::set<std::string> gone = {"--k", "--kmax", "--max-iter", "--iters", "--m", "--t", "--g", "--decimate"};
  std::map<std::string, std::set<std::string>> all;
  const std::vector<std::string> names = help_commands();
  REQUIRE(names.size() == 24);
  for (const std::string& name : names) {
    CAPTURE(name);
    const auto r = run_vseg(name + " --help");
    REQUIRE(r.code == 0);
    CHECK(r.out.rfind("usage: vseg " + name, 0) == 0);
    CHECK(r.out.find("\nglobal options:\n  -q, --quiet") != std::string::npos);
    CHECK(r.out.find("\n  -h, --help") != std::string::npos);
    for (const HelpOption& o : parse_options(r.out)) {
      CAPTURE(o.text);
      REQUIRE(!o.spellings.empty());
      CHECK(o.text.find_first_not_of(' ') != std::string::npos);  // a description
      CHECK(!o.def.empty());
      for (const std::string& s : o.spellings) {
        CAPTURE(s);
        all[name].insert(s);
        if (s.rfind("--", 0) == 0) CHECK((is_kebab(s) || is_thesis_symbol(s)));  // no "--t", no "--maxIter"
        else CHECK(s.size() == 2);
        CHECK(gone.count(s) == 0);
      }
      if (o.def == "required") CHECK(r.out.find(o.spellings[0] + " " + o.arg) < r.out.find('\n'));  // in usage
    }
    if (writers.count(name)) {
      CHECK(all[name].count("-o"));
      CHECK(all[name].count("--output"));
    }
  }
  // One name per concept.
  for (const char* c : {"fcm", "gmm", "cut", "run"}) CHECK(all[c].count("--classes"));
  for (const char* c : {"fcm", "gmm", "filter", "surface"}) CHECK(all[c].count("--iterations"));
  for (const char* c : {"fcm", "gmm", "cut", "run", "phantom", "eval"}) CHECK(all[c].count("--seed"));
  CHECK(all["delaunay"].count("--threads"));
  CHECK(all["gmm"].count("--max-classes"));
  CHECK(all["corners"].count("--brightness-threshold"));
  CHECK(all["corners"].count("--geometric-threshold"));
  CHECK(all["fcm"].count("--fuzziness"));
  for (const char* s : {"--K", "--T_avg", "--L_min"}) {
    CHECK(all["sizing"].count(s));
    CHECK(all["run"].count(s));
  }
  // The help's default is the default: sizing's --L_min line shows the library's value.
  const auto sizing = run_vseg("sizing --help");
  CHECK(sizing.out.find("  --L_min MM") != std::string::npos);
  CHECK(sizing.out.find("minimal edge length, eq. 5.1 (default 1.5)") != std::string::npos);
}

// ---- errors ----------------------------------------------------------------------------

TEST_CASE("vseg errors: one stderr line, the command named once, exit 2, no output left") {
  const fs::path d = tmpdir();
  const std::string D = d.string() + "/";
  REQUIRE(run_vseg("phantom sphere -o " + D + "s.nii --size 16 --quiet").code == 0);
  struct Case {
    std::string cmd, args, output, expect;
  };
  const std::vector<Case> cases = {
      {"filter", "gauss " + D + "missing.nii -o " + D + "out.nii", "out.nii", "missing.nii: "},
      {"corners", D + "missing.nii -o " + D + "c.xyz", "c.xyz", "missing.nii: "},
      {"fcm", D + "s.nii -o " + D + "f.nii --classes 0", "f.nii", "--classes must be in 1..64"},
      {"gmm", D + "s.nii --k 3", "", "unknown option --k (see vseg gmm --help)"},
      {"corners", D + "s.nii -o " + D + "c.xyz --t 40", "c.xyz", "unknown option --t (see vseg corners --help)"},
      {"surface", "mc " + D + "s.nii -o " + D + "m.off", "m.off", "missing --iso V (see vseg surface --help)"},
      {"surface", "mc " + D + "s.nii --iso 0.5 -o " + D + "m.off --iters 3", "m.off", "unknown option --iters"},
      {"decimate", D + "missing.off --faces 10 -o " + D + "m.off", "m.off", "missing.off: "},
      {"phantom", "sphere -o " + D + "p.nii --size 0", "p.nii", "--size expects positive integers"},
      {"delaunay", D + "missing.xyz -o " + D + "t.node", "t.node", "missing.xyz: "},
      {"cut", D + "s.nii -o " + D + "l.nii", "l.nii", "missing --classes K"},
      {"run", "phantom:head", "", "missing -o/--output DIR (see vseg run --help)"},
      {"convert", D + "s.nii", "", "missing argument OUT"},
  };
  for (const Case& c : cases) {
    CAPTURE(c.cmd + " " + c.args);
    const auto r = vseg::testing::run_vseg_split(c.cmd + " " + c.args);
    CAPTURE(r.err);
    CHECK(r.code == 2);
    CHECK(count_of(r.err, "\n") == 1);
    CHECK(r.err.rfind("vseg " + c.cmd + ": ", 0) == 0);
    CHECK(count_of(r.err, c.cmd + ":") == 1);  // the prefix once, no "vseg filter: filter: ..."
    CHECK(r.err.find(c.expect) != std::string::npos);
    if (!c.output.empty()) CHECK_FALSE(fs::exists(D + c.output));
  }
  fs::remove_all(d);
}

// ---- vseg info on meshes ---------------------------------------------------------------

TEST_CASE("vseg info: meshes print their point, triangle and tet counts") {
  const fs::path d = tmpdir();
  TriMesh cube;  // unit cube, 8 corners, 12 outward triangles
  for (int k = 0; k < 8; ++k) cube.points.push_back({double(k & 1), double((k >> 1) & 1), double((k >> 2) & 1)});
  cube.tri = {0, 2, 1, 1, 2, 3, 4, 5, 6, 5, 7, 6, 0, 1, 4, 1, 5, 4, 2, 6, 3, 3, 6, 7, 0, 4, 2, 2, 4, 6, 1, 3, 5, 3, 7, 5};
  for (const char* ext : {".stl", ".off", ".ply", ".obj"}) {
    const std::string e = ext;
    CAPTURE(e);
    const std::string p = (d / (std::string("cube") + ext)).string();
    write_tri_mesh(p, cube);
    const auto r = run_vseg("info " + p);
    CAPTURE(r.out);
    REQUIRE(r.code == 0);
    CHECK(r.out.find("points:      8\n") != std::string::npos);
    CHECK(r.out.find("triangles:   12\n") != std::string::npos);
    CHECK(r.out.find("closed 2-manifold, 1 component(s), Euler 2") != std::string::npos);
    CHECK(r.out.find("volume:      1 mm^3\n") != std::string::npos);
  }
  TetMesh tets;  // two tets sharing a face, plus an unreferenced point
  for (Vec3 p : {Vec3{0, 0, 0}, Vec3{1, 0, 0}, Vec3{0, 1, 0}, Vec3{0, 0, 1}, Vec3{1, 1, 1}, Vec3{5, 5, 5}})
    tets.points.push_back(p);
  tets.tet = {0, 1, 2, 3, 1, 2, 3, 4};
  tets.region = {1, 2};
  for (const char* ext : {".mesh", ".msh"}) {
    const std::string e = ext;
    CAPTURE(e);
    const std::string p = (d / (std::string("tets") + ext)).string();
    write_tet_mesh(p, tets);
    const auto r = run_vseg("info " + p);
    CAPTURE(r.out);
    REQUIRE(r.code == 0);
    CHECK(r.out.find("points:      6\n") != std::string::npos);
    CHECK(r.out.find("tets:        2\n") != std::string::npos);
    CHECK(r.out.find("regions:     1:1 2:1") != std::string::npos);
  }
  fs::remove_all(d);
}

// ---- vseg delaunay keeps the caller's numbering -----------------------------------------

namespace {

// TetGen .node points and .ele tets (1-based in the files).
void read_tetgen(const std::string& base, Points& pts, std::vector<std::array<std::uint32_t, 4>>& tets) {
  std::ifstream n(base + ".node"), e(base + ".ele");
  REQUIRE(n);
  REQUIRE(e);
  std::size_t np = 0, dim = 0, a = 0, b = 0;
  n >> np >> dim >> a >> b;
  for (std::size_t i = 0; i < np; ++i) {
    std::size_t id;
    double x, y, z;
    n >> id >> x >> y >> z;
    REQUIRE(id == i + 1);
    pts.push_back({x, y, z});
  }
  std::size_t nt = 0, per = 0, attr = 0;
  e >> nt >> per >> attr;
  for (std::size_t t = 0; t < nt; ++t) {
    std::size_t id;
    std::array<std::uint32_t, 4> q;
    e >> id >> q[0] >> q[1] >> q[2] >> q[3];
    for (auto& v : q) --v;
    tets.push_back(q);
  }
}

using CoordTet = std::array<std::array<double, 3>, 4>;  // corners sorted
CoordTet coord_tet(const Points& p, const std::uint32_t* q) {
  CoordTet c;
  for (int k = 0; k < 4; ++k) c[std::size_t(k)] = {p.x[q[k]], p.y[q[k]], p.z[q[k]]};
  std::sort(c.begin(), c.end());
  return c;
}

}  // namespace

TEST_CASE("vseg delaunay: the written points are the input points in input order; the tets are unchanged") {
  const fs::path d = tmpdir();
  std::mt19937_64 rng(17);
  std::uniform_real_distribution<double> u(-10, 10);
  Points p;
  for (int i = 0; i < 400; ++i) p.push_back({u(rng), u(rng), u(rng)});
  // two duplicates of earlier points, shuffled in with the rest
  p.push_back(p[3]);
  p.push_back(p[100]);
  std::vector<std::size_t> perm(p.size());
  for (std::size_t i = 0; i < perm.size(); ++i) perm[i] = i;
  std::shuffle(perm.begin(), perm.end(), rng);
  Points shuffled;
  for (std::size_t i : perm) shuffled.push_back(p[i]);
  write_points_xyz((d / "pts.xyz").string(), shuffled);

  const auto r = run_vseg("delaunay " + (d / "pts.xyz").string() + " --output " + (d / "out.node").string());
  REQUIRE_MESSAGE(r.code == 0, r.out);
  CHECK(r.out.find("(2 duplicates)") != std::string::npos);
  Points got;
  std::vector<std::array<std::uint32_t, 4>> tets;
  read_tetgen((d / "out").string(), got, tets);
  // every input point, duplicates included, at its input index
  REQUIRE(got.size() == shuffled.size());
  CHECK(got.x == shuffled.x);
  CHECK(got.y == shuffled.y);
  CHECK(got.z == shuffled.z);
  // of each duplicated point the later copy (in input order) is used by no tet, all else is
  std::set<std::uint32_t> used;
  for (const auto& q : tets) used.insert(q.begin(), q.end());
  CHECK(used.size() == shuffled.size() - 2);
  for (std::size_t orig : {std::size_t(3), std::size_t(100)}) {
    std::vector<std::uint32_t> at;  // positions of the two copies in the shuffled input
    for (std::size_t i = 0; i < perm.size(); ++i)
      if (perm[i] == orig || perm[i] == (orig == 3 ? 400 : 401)) at.push_back(std::uint32_t(i));
    REQUIRE(at.size() == 2);
    CHECK(used.count(at[0]) == 1);
    CHECK(used.count(at[1]) == 0);
  }
  // the same tets as the library's triangulation of the unshuffled points, corner by corner
  const TetMesh ref = Triangulation(p).to_tet_mesh();
  std::set<CoordTet> want, have;
  for (std::size_t t = 0; t < ref.num_tets(); ++t) want.insert(coord_tet(ref.points, &ref.tet[4 * t]));
  for (const auto& q : tets) have.insert(coord_tet(got, q.data()));
  CHECK(tets.size() == ref.num_tets());
  CHECK(have == want);
  fs::remove_all(d);
}
