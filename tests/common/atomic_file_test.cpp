// Guards write_file_atomically: a file is replaced whole, readable by others, and a write that
// fails leaves the old file as it was and no temporary file beside it.
#include "common/atomic_file.hpp"

#include <gtest/gtest.h>
#include <sys/stat.h>

#include <chrono>
#include <filesystem>
#include <fstream>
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

// Without the fsyncs, the same whole-file replacement.
TEST_F(AtomicFileTest, RenamedOnlyStillReplacesWholeFiles) {
  const std::string path = (dir_ / "server.prom").string();
  std::string error;
  ASSERT_TRUE(write_file_atomically(path, std::string(10000, 'a'), &error, Durability::renamed)) << error;
  ASSERT_TRUE(write_file_atomically(path, "short", &error, Durability::renamed)) << error;
  EXPECT_EQ(slurp(path), "short");
  EXPECT_EQ(names(), std::vector<std::string>{"server.prom"});
  EXPECT_FALSE(write_file_atomically((dir_ / "no" / "x.prom").string(), "x", &error, Durability::renamed));
  EXPECT_EQ(names(), std::vector<std::string>{"server.prom"});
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

// What the tools check before long work whose result goes to `path` (meshcast-prep -o,
// meshcast-sim --out): the two failures above, named before anything is written.
TEST_F(AtomicFileTest, SaysBeforehandWhyAPathCannotBeWritten) {
  EXPECT_EQ(unwritable_file((dir_ / "out.mcs").string()), "");
  EXPECT_EQ(unwritable_file("out.mcs"), "");  // the working folder
  EXPECT_EQ(unwritable_file((dir_ / "no" / "out.mcs").string()), "no such folder: " + (dir_ / "no").string());
  fs::create_directories(dir_ / "taken");
  EXPECT_EQ(unwritable_file((dir_ / "taken").string()), "a folder, not a file");
  std::ofstream(dir_ / "plain") << "x";
  EXPECT_EQ(unwritable_file((dir_ / "plain" / "out.mcs").string()), "no such folder: " + (dir_ / "plain").string());
  // A folder where no file can be made, though access() lets root write there; and the trial
  // file that finds out leaves nothing behind.
  EXPECT_NE(unwritable_file("/proc/out.prom"), "");
  EXPECT_EQ(std::distance(fs::directory_iterator(dir_), fs::directory_iterator()), 2);  // taken, plain
  // The rename would put a plain file in a device's or a FIFO's place (-o /dev/null once
  // replaced /dev/null); a link to a plain file is a plain file.
  ASSERT_EQ(::mkfifo((dir_ / "fifo").c_str(), 0644), 0);
  for (const std::string& special : {std::string("/dev/null"), (dir_ / "fifo").string()})
    EXPECT_EQ(unwritable_file(special),
              special + " is not a regular file (a device, a FIFO or a socket: the write would replace it)");
  fs::create_symlink(dir_ / "plain", dir_ / "link");
  EXPECT_EQ(unwritable_file((dir_ / "link").string()), "");
}

// A writer killed between mkostemp and rename leaves its temporary: old ones of the same
// path go, a fresh one (a live writer's) and other files stay.
TEST_F(AtomicFileTest, RemovesOnlyStaleTemporariesOfThePath) {
  const std::string path = (dir_ / "status.json").string();
  auto make = [&](const std::string& name, std::chrono::hours age) {
    std::ofstream(dir_ / name) << "x";
    fs::last_write_time(dir_ / name, fs::file_time_type::clock::now() - age);
  };
  make(".status.json.tmp-a1B2c3", std::chrono::hours(2));   // stale: removed
  make(".status.json.tmp-d4E5f6", std::chrono::hours(0));   // a live writer's: kept
  make(".status.json.tmp-long-name", std::chrono::hours(2));  // not mkostemp's: kept
  make(".metrics.prom.tmp-a1B2c3", std::chrono::hours(2));  // another path's: kept
  make("status.json", std::chrono::hours(2));
  EXPECT_EQ(remove_stale_temporaries(path), 1u);
  EXPECT_EQ(names(), (std::vector<std::string>{".metrics.prom.tmp-a1B2c3", ".status.json.tmp-d4E5f6",
                                               ".status.json.tmp-long-name", "status.json"}));
  EXPECT_EQ(remove_stale_temporaries((dir_ / "no" / "status.json").string()), 0u);  // no directory: nothing
}

}  // namespace
}  // namespace meshcast::common
