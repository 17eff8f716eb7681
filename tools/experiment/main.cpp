// vseg_experiment: the program behind tools/run_experiment (issue 15).
//
//   vseg_experiment [all|surface|quality|segmented|ct] [--quick] [-o DIR] [--vseg PATH]
//                   [--jobs J] [--threads N] [--seed S]
//
// Reruns chapter 6 of the thesis on this machine and writes DIR/report.md, DIR/report.html,
// one CSV per table and the figures beside them (default DIR paper/results). `surface` and
// `quality` are one part (6.2 measures the meshes of 6.1's runs). --quick: 64^3 volumes,
// three face budgets, three L_min, one phantom variant. Every random choice is seeded
// (--seed, default 1): a rerun gives the same numbers, timings aside.
// The parts run side by side, each in a thread of its own that hands its independent cases
// (an input's chain of budgets, an L_min, a phantom variant's run) to one pool of J workers
// (--jobs, default 2): J vseg runs at a time, each on N OpenMP threads (--threads, default 1).
// Most of a run is serial (the mesher's adaptation), so two one-thread runs side by side use
// two cores where one two-thread run leaves one idle much of the time. Every vseg output and
// every measure is the same for any J and N; tables are merged in the cases' order.
#include <sys/resource.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <exception>
#include <filesystem>
#include <map>
#include <set>
#include <thread>

#include "core/error.hpp"
#include "experiment.hpp"

using namespace vseg;
using namespace vseg::experiment;

namespace {

int usage(int code) {
  std::fprintf(code ? stderr : stdout,
               "usage: run_experiment [all|surface|quality|segmented|ct] [--quick] [-o DIR] [--vseg PATH]\n"
               "                      [--jobs J] [--threads N] [--seed S]\n"
               "  the thesis's chapter 6 rerun: DIR/report.md, report.html, CSVs and figures (default DIR paper/results)\n"
               "  all        every part (default)\n"
               "  surface    6.1 surface accuracy and 6.2 mesh quality (one set of runs; 'quality' is the same part)\n"
               "  segmented  6.3 meshing segmented data (F against L_min)\n"
               "  ct         6.3 CT segmentation (head phantom variants, Cranium against an HU threshold)\n"
               "  --quick    64^3 volumes, three budgets, three L_min, one noise level (a first look; <= 5 min)\n"
               "  --vseg P   the vseg binary (default: the one beside this program)\n"
               "  --jobs J   vseg runs at a time, across the parts (default 2)\n"
               "  --threads  OpenMP threads of every run (default 1)\n"
               "  --seed S   seed of the phantoms' noise, the clustering and the surface samples (default 1)\n"
               "  --source D the source tree: data/ and the commit of the report (default: the tree it was built from)\n");
  return code;
}

std::string now_utc() {
  std::time_t t = std::time(nullptr);
  char b[64];
  std::strftime(b, sizeof b, "%Y-%m-%d %H:%M UTC", std::gmtime(&t));
  return b;
}

std::string cpu_model() {
  const std::string m = shell_output("grep -m1 'model name' /proc/cpuinfo | cut -d: -f2");
  return m.empty() ? "unknown CPU" : m.substr(m.find_first_not_of(' '));
}

std::string load_average() {
  const std::string l = shell_output("cat /proc/loadavg");
  return l.empty() ? "-" : l.substr(0, l.find(' ', l.find(' ', l.find(' ') + 1) + 1));
}

}  // namespace

int main(int argc, char** argv) {
  try {
    Context c;
    std::string part = "all";
    c.out = "";
    for (int i = 1; i < argc; ++i) {
      const std::string a = argv[i];
      auto value = [&]() -> std::string {
        if (i + 1 >= argc) throw Error(a + ": needs a value");
        return argv[++i];
      };
      if (a == "-h" || a == "--help") return usage(0);
      if (a == "--quick") c.quick = true;
      else if (a == "-o" || a == "--output") c.out = value();
      else if (a == "--vseg") c.vseg = value();
      else if (a == "--threads") c.threads = std::stoi(value());
      else if (a == "--jobs") c.jobs = std::stoi(value());
      else if (a == "--seed") c.seed = std::stoull(value());
      else if (a == "--source") c.source = value();
      else if (a == "all" || a == "surface" || a == "quality" || a == "segmented" || a == "ct") part = a == "quality" ? "surface" : a;
      else {
        std::fprintf(stderr, "run_experiment: unknown argument '%s'\n", a.c_str());
        return usage(2);
      }
    }
    if (c.threads < 1 || c.threads > 256) throw Error("--threads: must be in 1..256");
    if (c.jobs < 1 || c.jobs > 64) throw Error("--jobs: must be in 1..64");
    if (c.source.empty()) c.source = VSEG_SOURCE_DIR;
    if (c.out.empty()) c.out = c.source + "/paper/results";
    if (c.vseg.empty()) {
      const std::filesystem::path self = std::filesystem::canonical("/proc/self/exe");
      c.vseg = (self.parent_path() / "vseg").string();
    }
    if (access(c.vseg.c_str(), X_OK) != 0) throw Error(c.vseg + ": not an executable vseg binary (--vseg PATH)");
    make_dirs(c.out);
    c.out = std::filesystem::canonical(c.out).string();

    const auto t0 = std::chrono::steady_clock::now();
    const std::string load0 = load_average();
    // every part in a thread of its own, its cases on the shared pool; each part has its own
    // copy of the context (claims, runs, notes), merged below in the parts' order
    using PartFn = Section (*)(Context&);
    std::vector<std::pair<std::string, PartFn>> parts;
    if (part == "all" || part == "surface") parts.push_back({"surface", &run_surface_part});
    if (part == "all" || part == "segmented") parts.push_back({"segmented", &run_segmented_part});
    if (part == "all" || part == "ct") parts.push_back({"ct", &run_ct_part});
    std::vector<std::pair<std::string, Section>> sections(parts.size());
    {
      JobPool pool(c.jobs);
      std::vector<Context> pc(parts.size(), c);
      std::vector<std::exception_ptr> errors(parts.size());
      std::vector<std::thread> drivers;
      for (std::size_t i = 0; i < parts.size(); ++i) {
        pc[i].pool = &pool;
        drivers.emplace_back([&, i] {
          try {
            sections[i] = {parts[i].first, parts[i].second(pc[i])};
          } catch (...) {
            errors[i] = std::current_exception();
          }
        });
      }
      for (std::thread& t : drivers) t.join();
      for (const std::exception_ptr& e : errors)
        if (e) std::rethrow_exception(e);
      for (const Context& p : pc) {
        c.claims.insert(c.claims.end(), p.claims.begin(), p.claims.end());
        c.runs.insert(c.runs.end(), p.runs.begin(), p.runs.end());
        c.notes.insert(c.notes.end(), p.notes.begin(), p.notes.end());
      }
    }
    const double total = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const std::string load1 = load_average();
    // CPU of this program and of every vseg run it waited for
    double cpu_total = 0;
    for (int who : {RUSAGE_SELF, RUSAGE_CHILDREN}) {
      struct rusage ru {};
      if (getrusage(who, &ru) == 0)
        cpu_total += double(ru.ru_utime.tv_sec + ru.ru_stime.tv_sec) + 1e-6 * double(ru.ru_utime.tv_usec + ru.ru_stime.tv_usec);
    }

    // ---- the report ---------------------------------------------------------------------------
    report::Document d;
    const std::string sha = shell_output("git -C '" + c.source + "' rev-parse --short HEAD");
    const std::string dirty = shell_output("git -C '" + c.source + "' status --porcelain --untracked-files=no | wc -l");
    d.heading(1, "Chapter 6 of the thesis, rerun");
    d.paragraph("Generated by `tools/run_experiment " + part + (c.quick ? " --quick" : "") + "` at commit `" +
                (sha.empty() ? std::string("unknown") : sha) + "`" +
                (dirty.empty() || dirty == "0" ? std::string("") : " (with " + dirty + " modified tracked file(s) in the tree)") +
                ", " + now_utc() + ". Machine: " + cpu_model() + ", " + std::to_string(sysconf(_SC_NPROCESSORS_ONLN)) +
                " cores; " + std::to_string(c.jobs) + " vseg run(s) at a time, each on " + std::to_string(c.threads) +
                " OpenMP thread(s); seed " + std::to_string(c.seed) +
                "; load average " + load0 + " at the start, " + load1 + " at the end (the machine is shared: times are "
                "noisy, CPU seconds are given beside wall seconds). Mode: " +
                (c.quick ? "**--quick** (64^3 volumes, three face budgets, three L_min, one phantom variant): a first look, "
                           "not the full experiment"
                         : "full") +
                ". The whole run took " + num(total / 60, 1) + " min wall, " + num(cpu_total / 60, 1) +
                " min CPU (this program and its vseg runs).");
    d.paragraph("Everything here is computed by the project's own code: the `vseg` binary for the method's runs, the "
                "project's distance, quality and label tools for the measures, and its own SVG plot writer and software "
                "renderer for the figures. Each figure's numbers are in the CSV beside it.");
    for (const std::string& n : c.notes) d.paragraph("Note: " + n);

    d.heading(2, "Claims of chapter 6 against this run");
    report::Table claims{{"claim", "thesis", "ours", "verdict"}, {}};
    for (const Claim& cl : c.claims) claims.rows.push_back({cl.claim, cl.thesis, cl.ours, "**" + cl.verdict + "**"});
    if (part == "all") {
      double cr = -1, cr_cpu = -1;
      for (const RunRecord& r : c.runs)
        if (r.name == "ct/run_cranium") cr = r.wall_s, cr_cpu = r.cpu_s;
      claims.rows.push_back({"runtime of the whole method on a CT (§6.4)", "25-50 minutes per CT on a Core2Duo 2.54 GHz",
                             cr >= 0 ? "Cranium (256 x 256 x 108): " + num(cr, 1) + " s wall, " + num(cr_cpu, 1) + " s CPU on " +
                                           std::to_string(c.threads) + " thread(s), beside " + std::to_string(c.jobs - 1) +
                                           " other run(s), on the shared machine"
                                     : "not measured",
                             cr >= 0 ? "**beaten**" : "**not measured**"});
    }
    write_table(c, "claims", claims);
    d.table(claims, "Verdicts are computed from the measured figures by the rules in tools/experiment (a claim the run "
                    "did not measure says so). ", "claims.csv");
    for (auto& [name, s] : sections) d.append(s.doc);

    // runtime
    d.heading(2, "Runtime");
    report::Table rt{{"part", "run", "wall s", "CPU s", "stages (s)"}, {}};
    std::map<std::string, double> stage_total;
    std::vector<std::string> stage_order;
    for (const RunRecord& r : c.runs) {
      std::string st;
      if (r.stage_seconds.is_object())
        for (const auto& [k, v] : r.stage_seconds.members()) {
          if (!v.is_number()) continue;
          if (v.as_number() >= 0.05) st += (st.empty() ? "" : ", ") + k + " " + num(v.as_number(), 2);
          if (!stage_total.count(k)) stage_order.push_back(k);
          stage_total[k] += v.as_number();
        }
      rt.rows.push_back({r.part, r.name, num(r.wall_s, 2), num(r.cpu_s, 2), st});
    }
    write_table(c, "runtime", rt);
    report::Table tot{{"stage", "seconds, summed over all runs"}, {}};
    for (const std::string& k : stage_order) tot.rows.push_back({k, num(stage_total[k], 2)});
    write_table(c, "runtime_stages", tot);
    d.paragraph("Every `vseg` run of this report, with its wall and CPU seconds and its per-stage times from its "
                "report.json (stages of 0.05 s or more): [runtime.csv](runtime.csv). The stages summed over all runs:");
    d.table(tot, "", "runtime_stages.csv");
    d.paragraph("The thesis: 25-50 minutes per CT for preprocessing, initialisation, adaptation and segmentation on a "
                "Core2Duo 2.54 GHz (§6.4).");
    write_text(c.path("report.md"), d.markdown());
    write_text(c.path("report.html"), d.html("vseg: chapter 6 rerun"));
    std::fprintf(stderr, "run_experiment: %s/report.md and report.html (%.1f min wall, %.1f min CPU)\n", c.out.c_str(),
                 total / 60, cpu_total / 60);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "run_experiment: %s\n", e.what());
    return 2;
  }
}
