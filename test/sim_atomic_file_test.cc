// Tests of tools/sim/atomic_file.cc: the file is written whole or not at all, and a failure
// names the path and leaves the previous file and no temporary behind. (That a killed run never
// leaves a torn output is test/sim_kill_test.py, ctest SimKill.)
#include "sim/atomic_file.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "testing/run_command.h"

namespace paplan::sim {
namespace {

namespace fs = std::filesystem;

int FilesIn(const fs::path& dir) {
  int n = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir)) ++n;
  return n;
}

TEST(WriteFileAtomic, WritesAndReplacesTheWholeFile) {
  testing::TempDir dir;
  const fs::path path = dir.path() / "metrics.json";
  ASSERT_TRUE(WriteFileAtomic(path.string(), "first\n").ok());
  EXPECT_EQ(testing::ReadFile(path), "first\n");
  ASSERT_TRUE(WriteFileAtomic(path.string(), "second, longer\n").ok());
  EXPECT_EQ(testing::ReadFile(path), "second, longer\n");
  ASSERT_TRUE(WriteFileAtomic(path.string(), "").ok());
  EXPECT_EQ(testing::ReadFile(path), "");
  EXPECT_EQ(FilesIn(dir.path()), 1);  // no temporary left
}

TEST(WriteFileAtomic, AFailureNamesThePathAndLeavesThePreviousFile) {
  testing::TempDir dir;
  const fs::path missing = dir.path() / "no_such_dir" / "frames.csv";
  const core::Status s = WriteFileAtomic(missing.string(), "x");
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("out: cannot write " + missing.string()), std::string::npos) << s.message();
  // A directory in the way of the rename: the write fails, and the directory stays.
  const fs::path blocked = dir.path() / "report.md";
  fs::create_directories(blocked / "inside");
  EXPECT_FALSE(WriteFileAtomic(blocked.string(), "x").ok());
  EXPECT_TRUE(fs::is_directory(blocked / "inside"));
  EXPECT_EQ(FilesIn(dir.path()), 1);  // the directory alone: the temporary was removed
}

}  // namespace
}  // namespace paplan::sim
