#include "core/fs.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include "core/error.h"

namespace rbpsim {
namespace {

fs::path TempRoot(const std::string& name) {
  fs::path root =
      fs::temp_directory_path() / ("rbpsim_fs_test_" + std::to_string(::getpid())) / name;
  fs::remove_all(root);
  fs::create_directories(root);
  return root;
}

TEST(Fs, WriteFileAtomicThenRead) {
  const fs::path root = TempRoot("write");
  WriteFileAtomic(root / "a.txt", "hello");
  EXPECT_EQ(ReadFile(root / "a.txt"), "hello");
  WriteFileAtomic(root / "a.txt", "bye");
  EXPECT_EQ(ReadFile(root / "a.txt"), "bye");
  // No temporary file is left behind.
  int count = 0;
  for (const auto& entry : fs::directory_iterator(root)) count += entry.is_regular_file();
  EXPECT_EQ(count, 1);
}

TEST(Fs, ReadMissingFileNamesIt) {
  try {
    ReadFile("/nonexistent/file.json");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "/nonexistent/file.json: no such file");
  }
}

TEST(Fs, StagingDirLeavesNothingWhenNotCommitted) {
  const fs::path root = TempRoot("staging");
  fs::path staging;
  {
    StagingDir dir(root / "out");
    staging = dir.staging();
    WriteFileAtomic(dir.staging() / "x", "1");
  }
  EXPECT_FALSE(fs::exists(root / "out"));
  EXPECT_FALSE(fs::exists(staging));
}

TEST(Fs, StagingDirCommitReplacesTheOldFolder) {
  const fs::path root = TempRoot("commit");
  fs::create_directories(root / "out");
  WriteFileAtomic(root / "out" / "old", "0");
  StagingDir dir(root / "out");
  WriteFileAtomic(dir.staging() / "new", "1");
  dir.Commit();
  EXPECT_TRUE(fs::exists(root / "out" / "new"));
  EXPECT_FALSE(fs::exists(root / "out" / "old"));
}

}  // namespace
}  // namespace rbpsim
