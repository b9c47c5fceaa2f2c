// Guards prepare_broadcast's refusals of a model: one line that names the file once.
#include "server/channel.hpp"

#include <gtest/gtest.h>

#include <string>

#include "../temp_dir.hpp"

namespace {

using meshcast::server::ConfigError;

class ChannelModel : public meshcast::testing::TempDirTest {
 protected:
  std::string error_of(const std::string& model) {
    meshcast::server::ChannelConfig config;
    config.model = model;
    try {
      meshcast::server::prepare_broadcast(config);
    } catch (const ConfigError& e) {
      return e.what();
    }
    return "";
  }
};

// A mesh's error came from read_mesh with the path in front already, and the path went in
// twice: "cannot read model garbage.off: garbage.off: not an OFF file".
TEST_F(ChannelModel, ABadModelIsNamedOnce) {
  const auto mesh = write("garbage.off", "hello world\n");
  EXPECT_EQ(error_of(mesh), "cannot read model " + mesh + ": not an OFF file (no OFF header)");
  const auto stream = write("garbage.mcs", "hello world\n");
  EXPECT_EQ(error_of(stream).rfind("cannot read model " + stream + ": not a valid stream file (", 0), 0u)
      << error_of(stream);
  const auto missing = (dir_ / "missing.off").string();
  EXPECT_EQ(error_of(missing), "cannot read model " + missing + ": no such file");
}

}  // namespace
