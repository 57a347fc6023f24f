// Tests for atomic file writing (sprung/atomic_file.h).
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "expect_error.h"
#include "sprung/atomic_file.h"

namespace sprung {
namespace {

namespace fs = std::filesystem;
using test::Contains;
using test::ErrorOf;

fs::path AtomicTempDir(const std::string& name) {
  const fs::path p =
      fs::path(::testing::TempDir()) / ("sprung_atomic_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

std::string ReadAll(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream os;
  os << in.rdbuf();
  return os.str();
}

TEST(AtomicFile, WritesReplacesAndCreatesFolders) {
  const fs::path dir = AtomicTempDir("write");
  const fs::path p = dir / "a" / "b" / "out.txt";
  WriteFileAtomic(p, "first\n");
  EXPECT_EQ(ReadAll(p), "first\n");
  WriteFileAtomic(p, [](std::ostream& os) { os << "second " << 2 << '\n'; });
  EXPECT_EQ(ReadAll(p), "second 2\n");
  std::size_t n = 0;
  for (const auto& e : fs::directory_iterator(p.parent_path())) n += e.is_regular_file();
  EXPECT_EQ(n, 1u);  // no temporary file left behind
}

TEST(AtomicFile, FolderThatCannotBeCreatedIsNamed) {
  const fs::path dir = AtomicTempDir("folder");
  WriteFileAtomic(dir / "plain", "x");  // a file where a folder is asked for
  const std::string e = ErrorOf([&] { WriteFileAtomic(dir / "plain" / "sub" / "out.txt", "y"); });
  EXPECT_TRUE(Contains(e, "cannot create folder")) << e;
  EXPECT_TRUE(Contains(e, (dir / "plain" / "sub").string())) << e;
  EXPECT_NO_THROW(CreateParentFolders("no_parent_here.txt"));
}

TEST(AtomicFile, CopyReplacesTheTargetAndNamesAMissingSource) {
  const fs::path dir = AtomicTempDir("copy");
  std::string big;
  for (int i = 0; i < 20000; ++i) big += "row " + std::to_string(i) + ",1.25e-3,ok\n";  // ~0.4 MB
  WriteFileAtomic(dir / "src.csv", big);
  WriteFileAtomic(dir / "out" / "dst.csv", "old content\n");
  CopyFileAtomic(dir / "src.csv", dir / "out" / "dst.csv");
  EXPECT_EQ(ReadAll(dir / "out" / "dst.csv"), big);
  EXPECT_EQ(ReadAll(dir / "src.csv"), big);  // the source is left as it was
  std::size_t n = 0;
  for (const auto& e : fs::directory_iterator(dir / "out")) n += e.is_regular_file();
  EXPECT_EQ(n, 1u);  // no temporary file left behind
  const std::string e = ErrorOf([&] { CopyFileAtomic(dir / "missing.csv", dir / "out" / "x.csv"); });
  EXPECT_TRUE(Contains(e, "cannot read file")) << e;
  EXPECT_TRUE(Contains(e, (dir / "missing.csv").string())) << e;
  EXPECT_FALSE(fs::exists(dir / "out" / "x.csv"));
}

}  // namespace
}  // namespace sprung
