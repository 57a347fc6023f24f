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

  // Kill points by progress, not by wall time (so the test does not depend on
  // the machine's speed): when the run's checkpoint holds k evaluations, at
  // several fractions of the uninterrupted run's count.
  const int total = static_cast<int>(ReadCheckpoint(dir / "ref.json").evaluations.size());
  ASSERT_GT(total, 12);
  int landed = 0;
  for (int percent : {15, 50, 80}) {
    const std::string tag = std::to_string(percent);
    const fs::path cp = dir / ("run" + tag + ".json");
    const fs::path res = dir / ("run" + tag + ".txt");
    // Kill twice: the second kill hits a resumed run, further along.
    for (int round = 0; round < 2; ++round) {
      const int k = total * (percent + 8 * round) / 100;
      const pid_t pid = Start(cp, res, solver, kDelayUs);
      bool killed = false;
      for (int waited = 0; waited < 20000 && !killed; waited += 1) {
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
        int status = 0;
        if (waitpid(pid, &status, WNOHANG) == pid) break;  // finished before k
        if (fs::exists(cp) && static_cast<int>(ReadCheckpoint(cp).evaluations.size()) >= k) {
          kill(pid, SIGKILL);
          killed = Wait(pid) == -SIGKILL;
          // Reaped either way: a run that finished just before the kill must
          // not be polled on (waitpid no longer sees it: the loop would spin
          // for its 20 s limit, which made this test take minutes under load).
          break;
        }
      }
      if (killed) ++landed;
      if (fs::exists(cp)) {
        EXPECT_NO_THROW(ReadCheckpoint(cp)) << "torn checkpoint " << cp;
      }
      if (fs::exists(res)) {
        EXPECT_EQ(Read(res), expected) << "torn result " << res;
      }
    }
    ASSERT_EQ(Wait(Start(cp, res, solver, kDelayUs)), 0);
    EXPECT_EQ(Read(res), expected) << solver << " killed at " << percent << " % of the run";
  }
  EXPECT_GE(landed, 5) << "too few kills landed before the run finished";
  fs::remove_all(dir);
}

TEST(KillResume, IpoptKilledWithSigkillResumesToTheSameOptimum) { KillAndResume("ipopt"); }

TEST(KillResume, NloptKilledWithSigkillResumesToTheSameOptimum) { KillAndResume("nlopt"); }

}  // namespace
}  // namespace sprung::optim
