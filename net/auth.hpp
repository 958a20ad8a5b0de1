#pragma once
// Frame authentication (acl/PROTOCOL.md section "Authentication"): a
// pre-shared key per piconet, and optionally one per robot; a handshake in
// which each side sends a fresh random nonce; then every frame carries a
// per-direction sequence number and an HMAC-SHA256 tag under a session key
// that binds both nonces and the robot's name.
//
//   follower -> leader   hello   "piconet-auth 1 follower ROBOT NONCE_F"
//   leader -> follower   hello   "piconet-auth 1 leader NONCE_L"
//   then every frame     body = message || seq (8 bytes, big-endian) || tag (32 bytes)
//
//   session key K_s = HMAC-SHA256(K, "piconet-auth 1 session" || 0x00 || NONCE_L || NONCE_F ||
//   ROBOT) tag             = HMAC-SHA256(K_s, direction || seq || message) direction       = 'F'
//   (follower to leader) or 'L' (leader to follower)
//
// The sequence number of each direction starts at 0 and grows by one per
// frame; a receiver takes only the next one, so a frame replayed from this
// session or from a recorded one (other nonces, other K_s) is refused.
//
// The cryptography is OpenSSL's libcrypto: HMAC through EVP_MAC, the tag
// compared with CRYPTO_memcmp (constant time), nonces from RAND_bytes.

#include <array>
#include <cstddef>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json_fwd.hpp>

namespace piconet::net {

inline constexpr std::size_t kMinKeyBytes = 16;
inline constexpr std::size_t kMaxKeyBytes = 64;
inline constexpr std::size_t kNonceBytes = 16;
inline constexpr std::size_t kSequenceBytes = 8;
inline constexpr std::size_t kTagBytes = 32;
/// What authentication adds to every frame body after the handshake.
inline constexpr std::size_t kAuthTrailerBytes = kSequenceBytes + kTagBytes;
/// A robot name in a hello: 1 to this many bytes, printable ASCII, no space.
inline constexpr std::size_t kMaxHelloNameBytes = 128;

/// A bad key file, a bad hello, a failed random generator: the message names
/// the place (file and line, byte offset) and the rule.
class AuthError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

using Key = std::vector<unsigned char>;
using Nonce = std::array<unsigned char, kNonceBytes>;
using Tag = std::array<unsigned char, kTagBytes>;

/// The keys one process knows: the piconet's, and any robot's own.
struct KeyRing {
  std::optional<Key> piconet;
  std::map<std::string, Key> robots;

  /// The robot's own key, else the piconet's; null when neither exists.
  const Key* find(const std::string& robot) const;
  bool empty() const { return !piconet && robots.empty(); }
};

/// A key file's text: one key per line, in hex (32 to 128 hex digits, 16 to
/// 64 bytes), either alone or after a name: `piconet HEX` (or a bare HEX) is
/// the piconet's key, `ROBOT HEX` that robot's own. Blank lines and lines
/// starting with '#' are skipped. `origin` names the file in errors
/// ("keys.txt:3: ...").
KeyRing parse_key_file(std::string_view text, const std::string& origin);
/// Reads and parses a key file; throws AuthError naming the path and the
/// system error when it cannot be read.
KeyRing load_key_file(const std::string& path);

/// Fresh random bytes (RAND_bytes); throws AuthError when the generator fails.
Nonce random_nonce();

/// SHA-256 of `data` (libcrypto's EVP_Digest) in 64 lowercase hex digits;
/// throws AuthError when libcrypto fails.
std::string sha256_hex(std::string_view data);
/// The digest an agree's :succession carries (acl/PROTOCOL.md section 15):
/// sha256_hex(scenario.dump()), the scenario's JSON as nlohmann-json dumps it
/// (compact, the keys of every object sorted), so that two processes that
/// read the same scenario file get the same digest whatever its spacing and
/// key order.
std::string scenario_digest(const nlohmann::json& scenario);

/// Lowercase hex of bytes, and back (nullopt unless exactly 2*N hex digits).
std::string to_hex(const unsigned char* data, std::size_t size);
std::optional<Nonce> nonce_from_hex(std::string_view hex);

enum class Direction : unsigned char {
  kToLeader = 'F',    ///< follower to leader
  kToFollower = 'L',  ///< leader to follower
};

// The handshake's two frames (plain text, no trailer).
std::string follower_hello(std::string_view robot, const Nonce& nonce);
std::string leader_hello(const Nonce& nonce);
struct FollowerHello {
  std::string robot;
  Nonce nonce{};
};
/// Throws AuthError naming the byte offset and the rule.
FollowerHello parse_follower_hello(std::string_view body);
Nonce parse_leader_hello(std::string_view body);

/// K_s of one session (see the header comment).
Tag session_key(const Key& key, const Nonce& leader, const Nonce& follower, std::string_view robot);

/// One session's frame seal and check, after the handshake. Keeps the
/// sequence number of each direction.
class FrameMac {
 public:
  /// `sending`: the direction of the frames this side sends.
  FrameMac(const Tag& session_key, Direction sending);
  ~FrameMac();
  FrameMac(const FrameMac&) = delete;
  FrameMac& operator=(const FrameMac&) = delete;

  /// Appends the next sequence number and the tag to `body`.
  void seal(std::string& body);
  /// Checks the trailer of a received body and strips it. Returns an empty
  /// string, or what is wrong (which check, where): the body too short for a
  /// trailer, a wrong tag, a sequence number other than the next one.
  std::string open(std::string& body);

  std::uint64_t sent() const { return send_seq_; }
  std::uint64_t received() const { return receive_seq_; }

  /// The tag of one frame, for tests and the protocol's test vectors.
  static Tag tag(const Tag& session_key, Direction direction, std::uint64_t seq,
                 std::string_view message);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  Direction sending_;
  std::uint64_t send_seq_ = 0;
  std::uint64_t receive_seq_ = 0;
};

/// What a session needs to authenticate its peer (SessionOptions::auth).
struct SessionAuth {
  enum class Role { kLeader, kFollower };
  Role role = Role::kFollower;
  /// Leader: every key it accepts (a robot's own, else the piconet's).
  /// Follower: its keys; it uses keys.find(robot).
  KeyRing keys;
  std::string robot;  ///< follower: its name (in its hello)
};

}  // namespace piconet::net
