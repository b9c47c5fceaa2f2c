// Guards reading .mcs files from disk: told by their extension in any case, decoded in one
// step, and a missing or broken file gives one line that says which.
#include "common/stream_file_io.hpp"

#include <gtest/gtest.h>

#include "proto/stream_file.hpp"
#include "tests/proto/test_streams.hpp"
#include "tests/temp_dir.hpp"

namespace meshcast::common {
namespace {

using StreamFileIo = meshcast::testing::TempDirTest;

TEST(StreamFileName, IsTheMcsExtensionInAnyCase) {
  EXPECT_TRUE(is_stream_file("a/b/model.mcs"));
  EXPECT_TRUE(is_stream_file("MODEL.MCS"));
  EXPECT_TRUE(is_stream_file("x.McS"));
  EXPECT_FALSE(is_stream_file("model.off"));
  EXPECT_FALSE(is_stream_file("model.mcs.off"));
  EXPECT_FALSE(is_stream_file("mcs"));
  EXPECT_FALSE(is_stream_file("model.mcsx"));
}

TEST_F(StreamFileIo, ReadsWhatWasWritten) {
  const auto stream = proto::testing::make_stream(50);
  const auto bytes = proto::encode_stream_file(stream);
  const auto path = write("m.mcs", std::string(bytes.begin(), bytes.end()));
  const auto load = read_stream_file(path);
  ASSERT_TRUE(load.ok()) << load.error;
  EXPECT_EQ(load.stream, stream);
  EXPECT_EQ(load.file_bytes, bytes.size());
}

TEST_F(StreamFileIo, AMissingOrBrokenFileSaysWhich) {
  EXPECT_EQ(read_stream_file((dir_ / "none.mcs").string()).error, "no such file");
  std::filesystem::create_directories(dir_ / "folder.mcs");
  EXPECT_EQ(read_stream_file((dir_ / "folder.mcs").string()).error, "a folder, not a file");
  const auto bytes = proto::encode_stream_file(proto::testing::make_stream(50));
  const auto path = write("cut.mcs", std::string(bytes.begin(), bytes.begin() + 40));
  const auto load = read_stream_file(path);
  EXPECT_FALSE(load.ok());
  EXPECT_EQ(load.error.rfind("not a valid stream file (", 0), 0u) << load.error;
}

}  // namespace
}  // namespace meshcast::common
