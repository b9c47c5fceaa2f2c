// Ed25519 datagram signatures (libsodium) and the key files of meshcast-keygen.
// proto/ knows only the signed flag and where the trailer sits; the crypto is here.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <stdexcept>
#include <string>

namespace meshcast::common {

constexpr std::size_t kPublicKeySize = 32;
constexpr std::size_t kSeedSize = 32;  // the secret key file holds the seed; the key pair derives from it
constexpr std::size_t kEd25519SignatureSize = 64;

using PublicKey = std::array<std::uint8_t, kPublicKeySize>;
using Seed = std::array<std::uint8_t, kSeedSize>;
using Signature = std::array<std::uint8_t, kEd25519SignatureSize>;

// A bad, unreadable or wrong-size key file, or a file that cannot be written: one line.
class KeyFileError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The secret half: signs messages and fills the trailer of signed datagrams.
// The secret bytes are wiped when it goes.
class SigningKey {
 public:
  static SigningKey generate();
  static SigningKey from_seed(const Seed& seed);
  SigningKey(const SigningKey& other) = default;
  SigningKey& operator=(const SigningKey& other) = default;
  ~SigningKey();

  const PublicKey& public_key() const { return public_; }
  const Seed& seed() const { return seed_; }
  Signature sign(std::span<const std::uint8_t> message) const;
  // A datagram framed with the signed flag: signs every byte before the trailer into it.
  void seal(std::span<std::uint8_t> datagram) const;

 private:
  SigningKey() = default;
  Seed seed_{};
  std::array<std::uint8_t, 64> secret_{};  // libsodium's expanded form: seed, then public key
  PublicKey public_{};
};

// The public half: checks signatures, without I/O (the client session holds one).
class Verifier {
 public:
  explicit Verifier(const PublicKey& key);
  const PublicKey& key() const { return key_; }
  bool verify(std::span<const std::uint8_t> message, std::span<const std::uint8_t> signature) const;

 private:
  PublicKey key_;
};

// 16 hex digits of a BLAKE2b hash of the public key: safe to log, enough to tell keys apart.
std::string fingerprint(const PublicKey& key);

// Key files are one line of text: "meshcast-ed25519-secret <64 hex digits of the seed>"
// or "meshcast-ed25519-public <64 hex digits>". Loading throws KeyFileError.
SigningKey load_signing_key(const std::string& path);
PublicKey load_public_key(const std::string& path);

// Writes the secret file created 0600 (O_EXCL, so never a moment with wider modes) and
// the public file 0644. Existing files are an error unless `force` (then replaced via
// a fresh 0600/0644 file renamed over them). Throws KeyFileError; nothing half-written.
void save_key_pair(const SigningKey& key, const std::string& secret_path, const std::string& public_path,
                   bool force);

}  // namespace meshcast::common
