// Nothing half-written after a signal (issue 16): SIGTERM or SIGINT at any moment of a
// `vseg run`, `vseg mesh` or `vseg phantom` leaves no temporary file behind, and every output
// file is either absent or complete (it reads back). Files are written through AtomicFile
// (a temporary renamed at the end), whose temporaries a signal handler removes before the
// signal ends the process.
#include <doctest/doctest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include "cli_runner.hpp"
#include "core/file_util.hpp"
#include "io/json.hpp"
#include "io/mesh_io.hpp"
#include "io/volume_io.hpp"
#include "scratch_dir.hpp"

using namespace vseg;
using vseg::testing::Scratch;
namespace fs = std::filesystem;

namespace {

// Starts vseg with `args` (stdout and stderr to /dev/null); returns its pid.
pid_t spawn_vseg(const std::vector<std::string>& args) {
  pid_t pid = ::fork();
  REQUIRE(pid >= 0);
  if (pid == 0) {
    std::vector<char*> argv{const_cast<char*>(VSEG_CLI)};
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    if (!std::freopen("/dev/null", "w", stdout) || !std::freopen("/dev/null", "w", stderr)) ::_exit(127);
    ::execv(VSEG_CLI, argv.data());
    ::_exit(127);
  }
  return pid;
}

// Kills pid with sig after `ms` milliseconds (if it is still running); returns how it ended:
// the signal number, or -(exit code) - 1 when it had already finished by itself.
int kill_after(pid_t pid, int sig, int ms) {
  std::this_thread::sleep_for(std::chrono::milliseconds(ms));
  ::kill(pid, sig);
  int status = 0;
  REQUIRE(::waitpid(pid, &status, 0) == pid);
  if (WIFSIGNALED(status)) return WTERMSIG(status);
  REQUIRE(WIFEXITED(status));
  return -WEXITSTATUS(status) - 1;
}

// Every file under dir: no temporary, and each one complete (it reads back).
void check_outputs(const fs::path& dir) {
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    if (!e.is_regular_file()) continue;
    const std::string p = e.path().string();
    CAPTURE(p);
    CHECK(p.find(".tmp.") == std::string::npos);
    const std::string ext = file_extension(p);
    if (is_volume_path(p) && ext != ".json" && ext != ".raw") {
      CHECK_NOTHROW((void)read_volume(p));
    } else if (ext == ".stl" || ext == ".ply" || ext == ".off" || ext == ".obj") {
      CHECK_NOTHROW((void)read_tri_mesh(p));
    } else if (ext == ".msh" || ext == ".mesh") {
      CHECK_NOTHROW((void)read_tet_mesh(p));
    } else if (ext == ".json") {
      CHECK_NOTHROW((void)Json::parse(read_file_text(p), p));
    }
  }
}

// Runs `args` (with OUT replaced by the output under a fresh folder) and kills it at each
// moment; at least one kill must land while it runs, and the last run may finish.
void kill_at_moments(const std::vector<std::string>& args_tpl, const std::string& out_name) {
  Scratch tmp("vseg_signals");
  int landed = 0, k = 0;
  for (int ms : {40, 150, 400, 900, 1800}) {
    for (int sig : {SIGTERM, SIGINT}) {
      const fs::path dir = tmp.dir / ("k" + std::to_string(k++));
      fs::create_directories(dir);
      std::vector<std::string> args = args_tpl;
      for (auto& a : args)
        if (a == "OUT") a = (dir / out_name).string();
      const pid_t pid = spawn_vseg(args);
      const int how = kill_after(pid, sig, ms);
      CAPTURE(ms);
      CAPTURE(sig);
      if (how > 0) {
        CHECK(how == sig);  // ended by the signal, as with the default action
        ++landed;
      } else {
        CHECK(how == -1);  // it finished before the kill: exit 0
      }
      check_outputs(dir);
    }
  }
  CHECK(landed >= 2);
}

}  // namespace

TEST_CASE("AtomicFile: a SIGTERM while a file is open removes its temporary, then ends the process") {
  Scratch tmp("vseg_signals");
  const std::string path = (tmp.dir / "x.bin").string();
  pid_t pid = ::fork();
  REQUIRE(pid >= 0);
  if (pid == 0) {
    ::signal(SIGTERM, SIG_DFL);  // the test runner's own handler would keep the handler out
    AtomicFile f(path);
    f.write("partial");
    ::raise(SIGTERM);
    ::_exit(3);  // not reached: SIGTERM ends the process
  }
  int status = 0;
  REQUIRE(::waitpid(pid, &status, 0) == pid);
  CHECK(WIFSIGNALED(status));
  CHECK(WTERMSIG(status) == SIGTERM);
  CHECK(fs::is_empty(tmp.dir));  // neither x.bin nor x.bin.tmp.<pid>
}

TEST_CASE("signals during vseg phantom, vseg mesh and vseg run: every output complete or absent, no temporary") {
  kill_at_moments({"phantom", "head", "--size", "96", "-o", "OUT", "-q"}, "head.nii.gz");
  kill_at_moments({"mesh", "phantom:head", "--size", "48", "-o", "OUT", "-q"}, "m.vtu");
  kill_at_moments({"run", "phantom:head", "--size", "48", "-o", "OUT", "-q"}, "run");
}
