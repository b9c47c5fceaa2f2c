// Guards write_file_atomically: a file is replaced whole, readable by others, and a write that
// fails leaves the old file as it was and no temporary file beside it.
#include "common/atomic_file.hpp"

#include <gtest/gtest.h>
#include <sys/stat.h>

#include <filesystem>
#include <string>
#include <vector>

#include "../temp_dir.hpp"

namespace meshcast::common {
namespace {

namespace fs = std::filesystem;

class AtomicFileTest : public testing::TempDirTest {};

TEST_F(AtomicFileTest, ReplacesWholeFilesReadableByOthers) {
  const std::string path = (dir_ / "status.json").string();
  std::string error;
  ASSERT_TRUE(write_file_atomically(path, std::string(10000, 'a'), &error)) << error;
  ASSERT_TRUE(write_file_atomically(path, "short", &error)) << error;
  EXPECT_EQ(slurp(path), "short");
  EXPECT_EQ(names(), std::vector<std::string>{"status.json"});
  struct stat st {};
  ASSERT_EQ(::stat(path.c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0644u);
}

TEST_F(AtomicFileTest, AFailedWriteLeavesNothingBehind) {
  std::string error;
  // No such directory: nothing can be created.
  EXPECT_FALSE(write_file_atomically((dir_ / "no" / "out.mcs").string(), "x", &error));
  EXPECT_NE(error.find("out.mcs"), std::string::npos) << error;
  EXPECT_TRUE(names().empty());
  // The name is taken by a directory: the rename fails after the data was written.
  fs::create_directories(dir_ / "taken" / "inside");
  error.clear();
  EXPECT_FALSE(write_file_atomically((dir_ / "taken").string(), "x", &error));
  EXPECT_NE(error.find("taken"), std::string::npos) << error;
  EXPECT_EQ(names(), std::vector<std::string>{"taken"});
  EXPECT_TRUE(fs::is_directory(dir_ / "taken" / "inside"));
}

}  // namespace
}  // namespace meshcast::common
