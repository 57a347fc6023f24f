// The bad-input catalogue (tests/data/bad_inputs/catalogue.csv): case files,
// data tables, factor sheets, test-bench files and meshes that a user could
// feed sprung. Each must be refused with exit code 2 and ONE line on stderr
// that names the offending file and the expected text -- never a crash, an
// internal error or a hang.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <sys/wait.h>
#include <vector>

namespace {

namespace fs = std::filesystem;

struct Entry {
  std::string command, file, names, expected;
};

std::vector<Entry> Catalogue() {
  std::ifstream in(std::string(SPRUNG_TEST_DATA_DIR) + "/bad_inputs/catalogue.csv");
  std::vector<Entry> out;
  std::string line;
  std::getline(in, line);  // header
  while (std::getline(in, line)) {
    std::stringstream ss(line);
    Entry e;
    std::getline(ss, e.command, ',');
    std::getline(ss, e.file, ',');
    std::getline(ss, e.names, ',');
    std::getline(ss, e.expected);
    if (!e.command.empty()) out.push_back(e);
  }
  return out;
}

class BadInput : public ::testing::TestWithParam<Entry> {};

TEST_P(BadInput, IsRefusedWithOneLineNamingTheFile) {
  const Entry& e = GetParam();
  const std::string dir = std::string(SPRUNG_TEST_DATA_DIR) + "/bad_inputs/";
  const std::string src = SPRUNG_SOURCE_DIR;
  const fs::path out = fs::temp_directory_path() / ("sprung_bad_" + std::to_string(::getpid()));
  std::string args;
  if (e.command == "simulate") args = "simulate " + dir + e.file + " -q -o " + out.string();
  else if (e.command == "sweep")
    args = "sweep " + src + "/cases/compact-3spring --factors " + dir + e.file + " -n 4 -q -o " + out.string();
  else if (e.command == "compare")
    args = "compare " + src + "/cases/compact-3spring --measured " + dir + e.file + " -q -o " + out.string();
  else if (e.command == "gap") args = "gap " + dir + e.file + " -q -o " + out.string();
  else if (e.command == "optimize")
    args = "optimize " + src + "/cases/household-r600a-optim --variables " + dir + e.file +
           " --no-report -q -o " + out.string();
  else if (e.command == "calibrate")
    args = "calibrate " + src + "/cases/compact-3spring --measured " + dir + e.file +
           " --keys spring_law.axial.k -q -o " + out.string();
  else if (e.command == "diagnose")
    args = "diagnose " + src + "/cases/compact-3spring --measured " + dir + e.file + " -q -o " + out.string();
  ASSERT_FALSE(args.empty()) << e.command;
  const fs::path err = out.string() + ".err";
  const std::string cmd =
      "timeout 120 " + std::string(SPRUNG_CLI) + " " + args + " > /dev/null 2> " + err.string();
  const int status = std::system(cmd.c_str());
  const int code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  std::ifstream in(err);
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string msg = ss.str();
  EXPECT_EQ(code, 2) << e.file << ": " << msg;  // 124 = hang, 4 = internal error, -1 = crash
  EXPECT_THAT(msg, ::testing::HasSubstr(e.names)) << e.file;
  EXPECT_THAT(msg, ::testing::HasSubstr(e.expected)) << e.file;
  EXPECT_EQ(std::count(msg.begin(), msg.end(), '\n'), 1) << e.file << ": " << msg;
  fs::remove(err);
  fs::remove_all(out);
}

INSTANTIATE_TEST_SUITE_P(Catalogue, BadInput, ::testing::ValuesIn(Catalogue()),
                         [](const ::testing::TestParamInfo<Entry>& info) {
                           std::string n = info.param.command + "_" + info.param.file;
                           for (char& c : n)
                             if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
                           return n;
                         });

}  // namespace
