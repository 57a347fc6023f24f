// The `sprung` sub-commands. Each returns a process exit code (see README:
// 0 success, 2 bad input, 3 failed runs, 4 internal error).
#pragma once

#include <filesystem>
#include <string>

namespace sprung::app {

inline constexpr int kExitOk = 0;
inline constexpr int kExitBadInput = 2;
inline constexpr int kExitRunFailed = 3;
inline constexpr int kExitInternal = 4;

/// Program version for reports and metadata.
std::string Version();

struct GlobalOptions {
  bool verbose = false;
  bool quiet = false;  ///< no progress on stderr
};

struct SimulateArgs {
  std::filesystem::path case_path;
  std::filesystem::path out_dir;  ///< default results/<case>
  std::string method;             ///< override of the case's [solver] method
  double rtol = 0.0;              ///< override (0 = case/default)
  double output_rate_hz = 0.0;    ///< override
  bool no_report = false;
};
int RunSimulate(const SimulateArgs& args, const GlobalOptions& global);

/// Where a case's results go by default: results/<case name>.
std::filesystem::path DefaultOutDir(const std::string& case_name);

}  // namespace sprung::app
