#include "common/signing.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sodium.h>
#include <spdlog/spdlog.h>

#include "common/atomic_file.hpp"
#include "proto/datagram.hpp"

namespace meshcast::common {
namespace {

static_assert(kPublicKeySize == crypto_sign_PUBLICKEYBYTES);
static_assert(kSeedSize == crypto_sign_SEEDBYTES);
static_assert(kEd25519SignatureSize == crypto_sign_BYTES);
static_assert(kEd25519SignatureSize == proto::kSignatureSize);

constexpr const char* kSecretTag = "meshcast-ed25519-secret";
constexpr const char* kPublicTag = "meshcast-ed25519-public";

void init_sodium() {
  // Thread-safe and idempotent; fails only if the system has no entropy source.
  static const bool ok = sodium_init() >= 0;
  if (!ok) throw KeyFileError("libsodium could not be initialised");
}

std::string hex(std::span<const std::uint8_t> bytes) {
  static const char* digits = "0123456789abcdef";
  std::string out;
  for (std::uint8_t b : bytes) {
    out += digits[b >> 4];
    out += digits[b & 15];
  }
  return out;
}

int hex_digit(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

// The 32 key bytes of a key file tagged `tag`.
std::array<std::uint8_t, 32> read_key_file(const std::string& path, const char* tag, const char* what) {
  const auto cannot_read = [&](const std::string& why) {
    return KeyFileError("cannot read " + std::string(what) + " key file " + path + ": " + why);
  };
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) throw cannot_read("a folder, not a file");  // opens, reads nothing
  std::ifstream in(path, std::ios::binary);
  if (!in) throw cannot_read(std::strerror(errno));
  // A key file is one short line; anything much longer is not one (and is not read whole).
  std::string text(200, '\0');
  in.read(text.data(), static_cast<std::streamsize>(text.size()));
  text.resize(static_cast<std::size_t>(in.gcount()));
  while (!text.empty() && (text.back() == '\n' || text.back() == '\r')) text.pop_back();
  const std::string prefix = std::string(tag) + " ";
  auto bad = [&](const std::string& why) {
    return KeyFileError(std::string(what) + " key file " + path + " " + why + " (expected one line '" + tag +
                        " <64 hex digits>', as meshcast-keygen writes)");
  };
  if (text.rfind(prefix, 0) != 0) {
    const bool other = text.rfind(std::string(tag) == kSecretTag ? kPublicTag : kSecretTag, 0) == 0;
    throw bad(other ? "holds the other half of the key pair" : "is not a meshcast key file");
  }
  const std::string digits = text.substr(prefix.size());
  if (digits.size() != 64) {
    throw bad("has a key of " + std::to_string(digits.size() / 2) + " bytes, not 32");
  }
  std::array<std::uint8_t, 32> key{};
  for (std::size_t i = 0; i < key.size(); ++i) {
    const int hi = hex_digit(digits[2 * i]);
    const int lo = hex_digit(digits[2 * i + 1]);
    if (hi < 0 || lo < 0) throw bad("has a character that is not a hex digit");
    key[i] = static_cast<std::uint8_t>(hi << 4 | lo);
  }
  return key;
}

// A new file next to `path`, created with `mode` (O_EXCL: no one else's file, no moment
// with wider modes); returns its name. Throws with the file removed on failure.
std::string write_new_file(const std::string& path, const std::string& text, mode_t mode) {
  const std::string temp = path + ".tmp-" + std::to_string(::getpid());
  const int fd = ::open(temp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, mode);
  if (fd < 0) throw KeyFileError("cannot create " + temp + ": " + std::strerror(errno));
  // The umask may have narrowed the mode; the public file is meant to be world-readable.
  bool ok = ::fchmod(fd, mode) == 0;
  std::size_t done = 0;
  while (ok && done < text.size()) {
    const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    if (n < 0 && errno == EINTR) continue;
    ok = n > 0;
    if (ok) done += static_cast<std::size_t>(n);
  }
  ok = ok && ::fsync(fd) == 0;
  const int saved = errno;
  ok = (::close(fd) == 0) && ok;
  if (!ok) {
    ::unlink(temp.c_str());
    throw KeyFileError("cannot write " + temp + ": " + std::strerror(saved ? saved : errno));
  }
  return temp;
}

bool exists(const std::string& path) {
  struct stat st {};
  return ::lstat(path.c_str(), &st) == 0;
}

}  // namespace

SigningKey SigningKey::generate() {
  init_sodium();
  Seed seed;
  randombytes_buf(seed.data(), seed.size());
  SigningKey key = from_seed(seed);
  sodium_memzero(seed.data(), seed.size());
  return key;
}

SigningKey SigningKey::from_seed(const Seed& seed) {
  init_sodium();
  SigningKey key;
  key.seed_ = seed;
  crypto_sign_seed_keypair(key.public_.data(), key.secret_.data(), seed.data());
  return key;
}

SigningKey::~SigningKey() {
  sodium_memzero(seed_.data(), seed_.size());
  sodium_memzero(secret_.data(), secret_.size());
}

Signature SigningKey::sign(std::span<const std::uint8_t> message) const {
  Signature signature;
  crypto_sign_detached(signature.data(), nullptr, message.data(), message.size(), secret_.data());
  return signature;
}

void SigningKey::seal(std::span<std::uint8_t> datagram) const {
  if (datagram.size() < proto::kHeaderSize + proto::kTrailerSize + proto::kSignatureSize) {
    throw std::invalid_argument("seal: not a signed datagram");
  }
  const std::size_t covered = datagram.size() - proto::kSignatureSize;
  const Signature signature = sign(datagram.first(covered));
  std::memcpy(datagram.data() + covered, signature.data(), signature.size());
}

Verifier::Verifier(const PublicKey& key) : key_(key) { init_sodium(); }

bool Verifier::verify(std::span<const std::uint8_t> message, std::span<const std::uint8_t> signature) const {
  if (signature.size() != kEd25519SignatureSize) return false;
  return crypto_sign_verify_detached(signature.data(), message.data(), message.size(), key_.data()) == 0;
}

std::string fingerprint(const PublicKey& key) {
  init_sodium();
  std::array<std::uint8_t, crypto_generichash_BYTES_MIN> hash{};
  crypto_generichash(hash.data(), hash.size(), key.data(), key.size(), nullptr, 0);
  return hex(std::span(hash).first(8));
}

SigningKey load_signing_key(const std::string& path) {
  Seed seed = read_key_file(path, kSecretTag, "secret");
  // As ssh does for its keys, though a warning only: the file works, and whoever could read
  // it can sign as this server.
  struct stat st {};
  if (::stat(path.c_str(), &st) == 0 && (st.st_mode & 077) != 0)
    spdlog::warn("secret key file {} can be read by others (mode {:04o}): chmod 600 {}", path, st.st_mode & 07777,
                 path);
  SigningKey key = SigningKey::from_seed(seed);
  sodium_memzero(seed.data(), seed.size());
  return key;
}

PublicKey load_public_key(const std::string& path) {
  init_sodium();
  const PublicKey key = read_key_file(path, kPublicTag, "public");
  // libsodium would reject such a key at every verification; say so once, now.
  if (crypto_core_ed25519_is_valid_point(key.data()) == 0) {
    throw KeyFileError("public key file " + path + " does not hold a valid Ed25519 public key");
  }
  return key;
}

void save_key_pair(const SigningKey& key, const std::string& secret_path, const std::string& public_path,
                   bool force) {
  init_sodium();
  // Compared as files, not names: "k" and "./k" are one file.
  if (same_file(secret_path, public_path)) throw KeyFileError("the secret and the public key file must differ");
  if (!force) {
    for (const auto* path : {&secret_path, &public_path}) {
      if (exists(*path)) throw KeyFileError(*path + " exists (give --force to replace it)");
    }
  }
  std::string secret_text = std::string(kSecretTag) + " " + hex(key.seed()) + "\n";
  const std::string public_text = std::string(kPublicTag) + " " + hex(key.public_key()) + "\n";
  std::string secret_temp;
  try {
    secret_temp = write_new_file(secret_path, secret_text, 0600);
  } catch (...) {
    sodium_memzero(secret_text.data(), secret_text.size());
    throw;
  }
  sodium_memzero(secret_text.data(), secret_text.size());
  std::string public_temp;
  try {
    public_temp = write_new_file(public_path, public_text, 0644);
  } catch (...) {
    ::unlink(secret_temp.c_str());
    throw;
  }
  // Without --force, link() refuses an existing name atomically; with it, rename() replaces.
  auto publish = [&](const std::string& temp, const std::string& path) {
    const int r = force ? ::rename(temp.c_str(), path.c_str()) : ::link(temp.c_str(), path.c_str());
    const int saved = errno;
    if (!force) ::unlink(temp.c_str());
    if (r != 0) {
      if (force) ::unlink(temp.c_str());
      throw KeyFileError(
          "cannot write " + path + ": " +
          (saved == EEXIST ? std::string("it exists (give --force to replace it)") : std::strerror(saved)));
    }
  };
  try {
    publish(secret_temp, secret_path);
  } catch (...) {
    ::unlink(public_temp.c_str());
    throw;
  }
  try {
    publish(public_temp, public_path);
  } catch (...) {
    // Never leave half a pair behind (the new secret would have no public key to match).
    ::unlink(secret_path.c_str());
    throw;
  }
}

}  // namespace meshcast::common
