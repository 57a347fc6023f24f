// An optimisation killed with SIGKILL at several points, then restarted with
// the same command, ends with the same result (bit for bit) as an
// uninterrupted run; the checkpoint left behind by every kill is whole
// (parses) and the result file is absent or complete, never half-written.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>

#include "sprung/optim/checkpoint.h"

namespace sprung::optim {
namespace {

namespace fs = std::filesystem;

std::string Read(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

pid_t Start(const fs::path& checkpoint, const fs::path& result, const std::string& solver,
            int delay_us) {
  const pid_t pid = fork();
  if (pid == 0) {
    const std::string cp = checkpoint.string(), res = result.string(), d = std::to_string(delay_us);
    execl(SPRUNG_KILL_DRIVER, SPRUNG_KILL_DRIVER, cp.c_str(), res.c_str(), solver.c_str(), d.c_str(),
          static_cast<char*>(nullptr));
    _exit(127);
  }
  return pid;
}

int Wait(pid_t pid) {
  int status = 0;
  waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -WTERMSIG(status);
}

void KillAndResume(const std::string& solver) {
  constexpr int kDelayUs = 2000;  // per model evaluation: a run takes ~0.1-0.5 s
  const fs::path dir = fs::temp_directory_path() /
                       ("sprung_optim_kill_" + solver + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  ASSERT_EQ(Wait(Start(dir / "ref.json", dir / "ref.txt", solver, kDelayUs)), 0);
  const std::string expected = Read(dir / "ref.txt");
  ASSERT_NE(expected.find("status success"), std::string::npos) << expected;

  int landed = 0;
  for (int kill_after_ms : {40, 110, 230}) {
    const fs::path cp = dir / ("run" + std::to_string(kill_after_ms) + ".json");
    const fs::path res = dir / ("run" + std::to_string(kill_after_ms) + ".txt");
    // Kill twice in a row at the same delay: the second kill hits a resumed run.
    for (int round = 0; round < 2; ++round) {
      const pid_t pid = Start(cp, res, solver, kDelayUs);
      std::this_thread::sleep_for(std::chrono::milliseconds(kill_after_ms));
      kill(pid, SIGKILL);
      const int code = Wait(pid);
      if (code == -SIGKILL) ++landed;
      if (fs::exists(cp)) {
        EXPECT_NO_THROW(ReadCheckpoint(cp)) << "torn checkpoint " << cp;
      }
      if (fs::exists(res)) {
        EXPECT_EQ(Read(res), expected) << "torn result " << res;
      }
    }
    ASSERT_EQ(Wait(Start(cp, res, solver, kDelayUs)), 0);
    EXPECT_EQ(Read(res), expected) << solver << " killed after " << kill_after_ms << " ms";
  }
  EXPECT_GE(landed, 3) << "too few kills landed before the run finished";
  fs::remove_all(dir);
}

TEST(KillResume, IpoptKilledWithSigkillResumesToTheSameOptimum) { KillAndResume("ipopt"); }

TEST(KillResume, NloptKilledWithSigkillResumesToTheSameOptimum) { KillAndResume("nlopt"); }

}  // namespace
}  // namespace sprung::optim
