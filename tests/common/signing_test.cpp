// Guards datagram signing: the signed frame layout, Ed25519 seal/verify, and the key files (modes, refusals, bad
// files).
#include "common/signing.hpp"

#include <gtest/gtest.h>

#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "proto/crc32c.hpp"
#include "proto/datagram.hpp"
#include "tests/support/log_capture.hpp"
#include "tests/temp_dir.hpp"

namespace meshcast::common {
namespace {

namespace fs = std::filesystem;

std::vector<std::uint8_t> signed_datagram(const SigningKey& key, std::size_t payload_size = 100) {
  std::vector<std::uint8_t> payload(payload_size);
  for (std::size_t i = 0; i < payload.size(); ++i) payload[i] = static_cast<std::uint8_t>(i * 7);
  auto d = proto::frame({proto::PacketType::vertices, proto::flags::signed_packet, 0x1234, 5}, payload);
  key.seal(d);
  return d;
}

// Rewrites the CRC after an edit, as a forger on the group would.
void fix_crc(std::vector<std::uint8_t>& d, std::size_t signature) {
  const std::size_t at = d.size() - signature - proto::kTrailerSize;
  const std::uint32_t crc = proto::crc32c(std::span(d).first(at));
  for (int i = 0; i < 4; ++i) d[at + i] = static_cast<std::uint8_t>(crc >> (8 * i));
}

TEST(SignedFrameTest, TrailerFollowsTheCrcAndUnframeFindsBoth) {
  const auto key = SigningKey::generate();
  const auto d = signed_datagram(key);
  ASSERT_EQ(d.size(), proto::kHeaderSize + 100 + proto::kTrailerSize + proto::kSignatureSize);
  auto f = proto::unframe(d);
  ASSERT_TRUE(f) << proto::to_string(f.error());
  EXPECT_TRUE(f->is_signed());
  EXPECT_EQ(f->payload.size(), 100u);
  EXPECT_EQ(f->signed_bytes.size(), d.size() - proto::kSignatureSize);
  EXPECT_EQ(f->signature.data(), d.data() + d.size() - proto::kSignatureSize);
  EXPECT_TRUE(Verifier(key.public_key()).verify(f->signed_bytes, f->signature));
}

TEST(SignedFrameTest, LengthMustCountTheTrailer) {
  const auto key = SigningKey::generate();
  auto d = signed_datagram(key);
  d.pop_back();
  EXPECT_EQ(proto::unframe(d).error(), proto::Error::bad_length);
  // The flag cleared but the trailer left on: the length no longer adds up either.
  auto cleared = signed_datagram(key);
  cleared[6] = 0;
  EXPECT_EQ(proto::unframe(cleared).error(), proto::Error::bad_length);
  // An unsigned datagram is unchanged v1 and has no signature.
  auto plain = proto::frame({proto::PacketType::base, 0, 1, 0}, std::vector<std::uint8_t>(10, 1));
  auto f = proto::unframe(plain);
  ASSERT_TRUE(f);
  EXPECT_FALSE(f->is_signed());
  EXPECT_TRUE(f->signature.empty());
}

TEST(SignedFrameTest, ABadCrcIsCaughtBeforeTheSignature) {
  auto d = signed_datagram(SigningKey::generate());
  d[30] ^= 1;
  EXPECT_EQ(proto::unframe(d).error(), proto::Error::bad_crc);
}

TEST(SigningTest, AnyChangedByteOrAnotherKeyFailsVerification) {
  const auto key = SigningKey::generate();
  const auto other = SigningKey::generate();
  const Verifier verifier(key.public_key());
  const auto good = signed_datagram(key);
  const std::size_t covered = good.size() - proto::kSignatureSize;
  EXPECT_TRUE(verifier.verify(std::span(good).first(covered), std::span(good).subspan(covered)));
  for (std::size_t at : {std::size_t{0}, std::size_t{6}, std::size_t{8}, std::size_t{16}, std::size_t{24},
                         std::size_t{99}, covered - 1, covered, good.size() - 1}) {
    auto bad = good;
    bad[at] ^= 0x10;
    EXPECT_FALSE(verifier.verify(std::span(bad).first(covered), std::span(bad).subspan(covered))) << at;
  }
  const auto forged = signed_datagram(other);
  EXPECT_FALSE(verifier.verify(std::span(forged).first(covered), std::span(forged).subspan(covered)));
  EXPECT_FALSE(verifier.verify(std::span(good).first(covered), std::span(good).subspan(covered, 63)));
  // A forger who edits the payload and fixes the CRC passes unframe, never the signature.
  auto edited = good;
  edited[40] ^= 0xff;
  fix_crc(edited, proto::kSignatureSize);
  auto f = proto::unframe(edited);
  ASSERT_TRUE(f);
  EXPECT_FALSE(verifier.verify(f->signed_bytes, f->signature));
}

TEST(SigningTest, SignaturesAreDeterministicAndTheSeedGivesTheKeyPair) {
  const auto key = SigningKey::generate();
  const auto again = SigningKey::from_seed(key.seed());
  EXPECT_EQ(again.public_key(), key.public_key());
  EXPECT_EQ(signed_datagram(key), signed_datagram(again));
  EXPECT_EQ(fingerprint(key.public_key()), fingerprint(again.public_key()));
  EXPECT_EQ(fingerprint(key.public_key()).size(), 16u);
  EXPECT_NE(fingerprint(key.public_key()), fingerprint(SigningKey::generate().public_key()));
}

class KeyFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = meshcast::testing::test_temp_dir("meshcast-keys-");
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  void write(const std::string& name, const std::string& text) const { std::ofstream(path(name)) << text; }
  static unsigned mode_of(const std::string& p) {
    struct stat st {};
    EXPECT_EQ(::stat(p.c_str(), &st), 0) << p;
    return st.st_mode & 07777;
  }
  fs::path dir_;
};

TEST_F(KeyFileTest, SavedPairLoadsBackWithSafeModes) {
  const auto key = SigningKey::generate();
  save_key_pair(key, path("k"), path("k.pub"), false);
  EXPECT_EQ(mode_of(path("k")), 0600u);
  EXPECT_EQ(mode_of(path("k.pub")), 0644u);
  EXPECT_EQ(load_signing_key(path("k")).public_key(), key.public_key());
  EXPECT_EQ(load_public_key(path("k.pub")), key.public_key());
  // Nothing else is left in the directory (no temporary files).
  EXPECT_EQ(std::distance(fs::directory_iterator(dir_), fs::directory_iterator()), 2);
}

// A secret others can read still signs, with a warning that says how to mend it.
TEST_F(KeyFileTest, ASecretOthersCanReadIsAWarning) {
  const auto key = SigningKey::generate();
  save_key_pair(key, path("k"), path("k.pub"), false);
  meshcast::testing::LogCapture quiet;
  load_signing_key(path("k"));
  EXPECT_TRUE(quiet.lines().empty());
  ::chmod(path("k").c_str(), 0644);
  meshcast::testing::LogCapture log;
  EXPECT_EQ(load_signing_key(path("k")).public_key(), key.public_key());
  EXPECT_EQ(log.lines(), std::vector<std::string>{"warning: secret key file " + path("k") +
                                                   " can be read by others (mode 0644): chmod 600 " + path("k")});
}

TEST_F(KeyFileTest, ModesHoldUnderAPermissiveUmask) {
  const mode_t old = ::umask(0);
  save_key_pair(SigningKey::generate(), path("k"), path("k.pub"), false);
  ::umask(old);
  EXPECT_EQ(mode_of(path("k")), 0600u);
  EXPECT_EQ(mode_of(path("k.pub")), 0644u);
}

TEST_F(KeyFileTest, RefusesToOverwriteWithoutForce) {
  const auto first = SigningKey::generate();
  save_key_pair(first, path("k"), path("k.pub"), false);
  EXPECT_THROW(save_key_pair(SigningKey::generate(), path("k"), path("k.pub"), false), KeyFileError);
  EXPECT_THROW(save_key_pair(SigningKey::generate(), path("new"), path("k.pub"), false), KeyFileError);
  EXPECT_FALSE(fs::exists(path("new")));  // nothing half-written
  EXPECT_EQ(load_public_key(path("k.pub")), first.public_key());
  const auto second = SigningKey::generate();
  save_key_pair(second, path("k"), path("k.pub"), true);
  EXPECT_EQ(load_signing_key(path("k")).public_key(), second.public_key());
  EXPECT_EQ(mode_of(path("k")), 0600u);
  EXPECT_THROW(save_key_pair(second, path("same"), path("same"), false), KeyFileError);
  // One file by two names is refused as such (it used to fail on a clash of temporary names).
  try {
    save_key_pair(second, path("k"), (dir_ / "." / "k").string(), true);
    ADD_FAILURE() << "one file by two names was taken";
  } catch (const KeyFileError& e) {
    EXPECT_STREQ(e.what(), "the secret and the public key file must differ");
  }
  EXPECT_EQ(load_signing_key(path("k")).public_key(), second.public_key());
  EXPECT_THROW(save_key_pair(second, path("no/such/dir"), path("x.pub"), false), KeyFileError);
}

// A key file that cannot be put in place (here a folder of that name, replaced with --force)
// leaves nothing behind: neither the other file's temporary nor half a pair.
TEST_F(KeyFileTest, AFailedWriteLeavesNoFileBehind) {
  fs::create_directories(path("folder"));
  EXPECT_THROW(save_key_pair(SigningKey::generate(), path("folder"), path("k.pub"), true), KeyFileError);
  EXPECT_THROW(save_key_pair(SigningKey::generate(), path("k"), path("folder"), true), KeyFileError);
  std::vector<std::string> left;
  for (const auto& entry : fs::recursive_directory_iterator(dir_)) left.push_back(entry.path().filename().string());
  EXPECT_EQ(left, std::vector<std::string>{"folder"});
}

// meshcast-keygen takes no empty file name: --secret '' left ".pub.tmp-PID" in the folder it ran
// in ("cannot write : No such file or directory"), and --public '' quietly wrote k.pub.
TEST_F(KeyFileTest, KeygenRefusesAnEmptyFileName) {
  const std::string err = dir_.string() + ".err";
  const struct {
    std::string args, option;
  } cases[] = {{"--secret ''", "--secret"}, {"--secret k --public ''", "--public"}};
  for (const auto& c : cases) {
    const std::string command =
        "cd " + dir_.string() + " && " + MESHCAST_BIN_DIR + "/meshcast-keygen " + c.args + " 2>" + err;
    const int status = std::system(command.c_str());
    EXPECT_EQ(WIFEXITED(status) ? WEXITSTATUS(status) : -1, 2) << c.args;
    std::ifstream in(err);
    const std::string text{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
    EXPECT_EQ(text, "meshcast-keygen: " + c.option + ": an empty file name\n") << c.args;
    EXPECT_TRUE(fs::is_empty(dir_)) << c.args;
  }
  fs::remove(err);
}

TEST_F(KeyFileTest, BadFilesAreOneClearError) {
  const auto key = SigningKey::generate();
  save_key_pair(key, path("k"), path("k.pub"), false);
  const std::string hex64(64, 'a');
  write("short", "meshcast-ed25519-secret " + std::string(62, 'a') + "\n");
  write("long", "meshcast-ed25519-public " + std::string(128, 'a') + "\n");
  write("nothex", "meshcast-ed25519-public " + std::string(63, 'a') + "g\n");
  write("junk", "hello\n");
  write("empty", "");
  write("notpoint", "meshcast-ed25519-public " + std::string(64, 'f') + "\n");
  auto message = [](auto&& f) {
    try {
      f();
    } catch (const KeyFileError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message([&] { load_signing_key(path("missing")); }).find("cannot read"), std::string::npos);
  std::filesystem::create_directories(path("folder"));
  EXPECT_EQ(message([&] { load_public_key(path("folder")); }),
            "cannot read public key file " + path("folder") + ": a folder, not a file");
  EXPECT_NE(message([&] { load_signing_key(path("short")); }).find("31 bytes, not 32"), std::string::npos);
  EXPECT_NE(message([&] { load_public_key(path("long")); }).find("64 bytes, not 32"), std::string::npos);
  EXPECT_NE(message([&] { load_public_key(path("nothex")); }).find("hex digit"), std::string::npos);
  EXPECT_NE(message([&] { load_public_key(path("junk")); }).find("not a meshcast key file"), std::string::npos);
  EXPECT_NE(message([&] { load_public_key(path("empty")); }).find("not a meshcast key file"), std::string::npos);
  EXPECT_NE(message([&] { load_public_key(path("k")); }).find("other half"), std::string::npos);
  EXPECT_NE(message([&] { load_signing_key(path("k.pub")); }).find("other half"), std::string::npos);
  EXPECT_NE(message([&] { load_public_key(path("notpoint")); }).find("valid Ed25519"), std::string::npos);
  for (const auto* name : {"short", "long", "junk", "k.pub"}) {
    const auto text = message([&] { load_signing_key(path(name)); });
    EXPECT_EQ(text.find('\n'), std::string::npos) << text;
  }
}

}  // namespace
}  // namespace meshcast::common
