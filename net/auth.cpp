#include "net/auth.hpp"

#include <openssl/core_names.h>
#include <openssl/crypto.h>
#include <openssl/err.h>
#include <openssl/evp.h>
#include <openssl/params.h>
#include <openssl/rand.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <initializer_list>
#include <sstream>

#include <nlohmann/json.hpp>

namespace piconet::net {

// Named, not anonymous: FrameMac::Impl holds one.
namespace auth_detail {
struct CtxFree {
  void operator()(EVP_MAC_CTX* c) const { EVP_MAC_CTX_free(c); }
};
}  // namespace auth_detail
using CtxPtr = std::unique_ptr<EVP_MAC_CTX, auth_detail::CtxFree>;

namespace {

constexpr std::string_view kFollowerHelloPrefix = "piconet-auth 1 follower ";
constexpr std::string_view kLeaderHelloPrefix = "piconet-auth 1 leader ";
constexpr std::string_view kSessionLabel = "piconet-auth 1 session";

std::string openssl_error(const char* what) {
  char buffer[256] = "unknown error";
  const unsigned long code = ERR_get_error();
  if (code != 0) ERR_error_string_n(code, buffer, sizeof buffer);
  return std::string(what) + ": " + buffer;
}

/// The HMAC algorithm, fetched once for the process.
EVP_MAC* hmac_algorithm() {
  static EVP_MAC* const mac = EVP_MAC_fetch(nullptr, "HMAC", nullptr);
  if (!mac) throw AuthError(openssl_error("EVP_MAC_fetch(HMAC)"));
  return mac;
}

CtxPtr keyed_context(const unsigned char* key, std::size_t size) {
  CtxPtr ctx(EVP_MAC_CTX_new(hmac_algorithm()));
  if (!ctx) throw AuthError(openssl_error("EVP_MAC_CTX_new"));
  char digest[] = "SHA256";
  const OSSL_PARAM params[] = {OSSL_PARAM_construct_utf8_string(OSSL_MAC_PARAM_DIGEST, digest, 0),
                               OSSL_PARAM_END};
  if (EVP_MAC_init(ctx.get(), key, size, params) != 1) {
    throw AuthError(openssl_error("EVP_MAC_init"));
  }
  return ctx;
}

void update(EVP_MAC_CTX* ctx, const void* data, std::size_t size) {
  if (EVP_MAC_update(ctx, static_cast<const unsigned char*>(data), size) != 1) {
    throw AuthError(openssl_error("EVP_MAC_update"));
  }
}

Tag finish(EVP_MAC_CTX* ctx) {
  Tag out{};
  std::size_t n = 0;
  if (EVP_MAC_final(ctx, out.data(), &n, out.size()) != 1 || n != out.size()) {
    throw AuthError(openssl_error("EVP_MAC_final"));
  }
  return out;
}

std::array<unsigned char, kSequenceBytes> big_endian(std::uint64_t v) {
  std::array<unsigned char, kSequenceBytes> b{};
  for (std::size_t i = 0; i < b.size(); ++i) {
    b[b.size() - 1 - i] = static_cast<unsigned char>(v >> (8 * i));
  }
  return b;
}

std::uint64_t read_big_endian(const char* p) {
  std::uint64_t v = 0;
  for (std::size_t i = 0; i < kSequenceBytes; ++i) v = (v << 8) | static_cast<unsigned char>(p[i]);
  return v;
}

int hex_value(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

/// The bytes of `hex`, or an error naming the first bad character's offset.
std::optional<Key> key_from_hex(std::string_view hex, std::string& error) {
  if (hex.size() % 2 != 0) {
    error = "a key is an even number of hex digits, got " + std::to_string(hex.size());
    return std::nullopt;
  }
  Key key;
  key.reserve(hex.size() / 2);
  for (std::size_t i = 0; i < hex.size(); i += 2) {
    const int hi = hex_value(hex[i]);
    const int lo = hex_value(hex[i + 1]);
    if (hi < 0 || lo < 0) {
      error = "character " + std::to_string(i + (hi < 0 ? 0 : 1) + 1) +
              " of the key is not a hex digit";
      return std::nullopt;
    }
    key.push_back(static_cast<unsigned char>(hi * 16 + lo));
  }
  if (key.size() < kMinKeyBytes || key.size() > kMaxKeyBytes) {
    error = "the key is " + std::to_string(key.size()) + " bytes: must be " +
            std::to_string(kMinKeyBytes) + " to " + std::to_string(kMaxKeyBytes) + " bytes (" +
            std::to_string(2 * kMinKeyBytes) + " to " + std::to_string(2 * kMaxKeyBytes) +
            " hex digits; make one with: openssl rand -hex 32)";
    return std::nullopt;
  }
  return key;
}

bool printable_name(std::string_view name) {
  if (name.empty() || name.size() > kMaxHelloNameBytes) return false;
  for (const char c : name) {
    if (c <= ' ' || c > '~') return false;
  }
  return true;
}

}  // namespace

const Key* KeyRing::find(const std::string& robot) const {
  const auto it = robots.find(robot);
  if (it != robots.end()) return &it->second;
  return piconet ? &*piconet : nullptr;
}

KeyRing parse_key_file(std::string_view text, const std::string& origin) {
  KeyRing ring;
  std::size_t line_no = 0;
  while (!text.empty()) {
    ++line_no;
    const std::size_t eol = text.find('\n');
    std::string_view line = text.substr(0, eol);
    text = eol == std::string_view::npos ? std::string_view{} : text.substr(eol + 1);
    while (!line.empty() && (line.back() == '\r' || line.back() == ' ' || line.back() == '\t'))
      line.remove_suffix(1);
    while (!line.empty() && (line.front() == ' ' || line.front() == '\t')) line.remove_prefix(1);
    if (line.empty() || line.front() == '#') continue;
    const std::string where = origin + ":" + std::to_string(line_no) + ": ";
    std::string name = "piconet";
    std::string_view hex = line;
    if (const std::size_t space = line.find_first_of(" \t"); space != std::string_view::npos) {
      name = std::string(line.substr(0, space));
      hex = line.substr(line.find_first_not_of(" \t", space));
      if (hex.find_first_of(" \t") != std::string_view::npos) {
        throw AuthError(where + "expected NAME HEX or HEX, got more than two fields");
      }
      if (!printable_name(name)) {
        throw AuthError(where + "name '" + name + "': 1 to " + std::to_string(kMaxHelloNameBytes) +
                        " printable characters");
      }
    }
    std::string error;
    auto key = key_from_hex(hex, error);
    if (!key) throw AuthError(where + error);
    if (name == "piconet") {
      if (ring.piconet) throw AuthError(where + "a second piconet key");
      ring.piconet = std::move(*key);
    } else if (!ring.robots.emplace(name, std::move(*key)).second) {
      throw AuthError(where + "a second key for '" + name + "'");
    }
  }
  if (ring.empty()) throw AuthError(origin + ": no key in the file");
  return ring;
}

KeyRing load_key_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw AuthError(path + ": cannot be read: " + std::strerror(errno));
  std::ostringstream text;
  text << in.rdbuf();
  if (text.str().size() > 1 << 20) throw AuthError(path + ": over 1 MiB: not a key file");
  return parse_key_file(text.str(), path);
}

Nonce random_nonce() {
  Nonce n{};
  if (RAND_bytes(n.data(), static_cast<int>(n.size())) != 1) {
    throw AuthError(openssl_error("RAND_bytes"));
  }
  return n;
}

std::string sha256_hex(std::string_view data) {
  unsigned char digest[EVP_MAX_MD_SIZE];
  unsigned int size = 0;
  if (EVP_Digest(data.data(), data.size(), digest, &size, EVP_sha256(), nullptr) != 1 ||
      size != 32) {
    throw AuthError(openssl_error("EVP_Digest(SHA-256)"));
  }
  return to_hex(digest, size);
}

std::string scenario_digest(const nlohmann::json& scenario) { return sha256_hex(scenario.dump()); }

std::string to_hex(const unsigned char* data, std::size_t size) {
  static constexpr char kDigits[] = "0123456789abcdef";
  std::string out(2 * size, '0');
  for (std::size_t i = 0; i < size; ++i) {
    out[2 * i] = kDigits[data[i] >> 4];
    out[2 * i + 1] = kDigits[data[i] & 0xf];
  }
  return out;
}

std::optional<Nonce> nonce_from_hex(std::string_view hex) {
  if (hex.size() != 2 * kNonceBytes) return std::nullopt;
  Nonce n{};
  for (std::size_t i = 0; i < n.size(); ++i) {
    const int hi = hex_value(hex[2 * i]);
    const int lo = hex_value(hex[2 * i + 1]);
    if (hi < 0 || lo < 0) return std::nullopt;
    n[i] = static_cast<unsigned char>(hi * 16 + lo);
  }
  return n;
}

std::string follower_hello(std::string_view robot, const Nonce& nonce) {
  return std::string(kFollowerHelloPrefix) + std::string(robot) + " " +
         to_hex(nonce.data(), nonce.size());
}

std::string leader_hello(const Nonce& nonce) {
  return std::string(kLeaderHelloPrefix) + to_hex(nonce.data(), nonce.size());
}

FollowerHello parse_follower_hello(std::string_view body) {
  if (body.substr(0, kFollowerHelloPrefix.size()) != kFollowerHelloPrefix) {
    throw AuthError("expected the follower's hello \"" + std::string(kFollowerHelloPrefix) +
                    "ROBOT NONCE\" at byte 0 (is the follower started without --key?)");
  }
  const std::string_view rest = body.substr(kFollowerHelloPrefix.size());
  const std::size_t space = rest.find(' ');
  if (space == std::string_view::npos) {
    throw AuthError("follower hello: no nonce after the robot name at byte " +
                    std::to_string(body.size()));
  }
  FollowerHello hello;
  if (!printable_name(rest.substr(0, space))) {
    throw AuthError("follower hello: robot name at byte " +
                    std::to_string(kFollowerHelloPrefix.size()) + ": 1 to " +
                    std::to_string(kMaxHelloNameBytes) + " printable characters");
  }
  hello.robot = std::string(rest.substr(0, space));
  const auto nonce = nonce_from_hex(rest.substr(space + 1));
  if (!nonce) {
    throw AuthError("follower hello: nonce at byte " +
                    std::to_string(kFollowerHelloPrefix.size() + space + 1) + ": must be " +
                    std::to_string(2 * kNonceBytes) + " hex digits and end the frame");
  }
  hello.nonce = *nonce;
  return hello;
}

Nonce parse_leader_hello(std::string_view body) {
  if (body.substr(0, kLeaderHelloPrefix.size()) != kLeaderHelloPrefix) {
    throw AuthError("expected the leader's hello \"" + std::string(kLeaderHelloPrefix) +
                    "NONCE\" at byte 0 (is the leader started without a key?)");
  }
  const auto nonce = nonce_from_hex(body.substr(kLeaderHelloPrefix.size()));
  if (!nonce) {
    throw AuthError("leader hello: nonce at byte " + std::to_string(kLeaderHelloPrefix.size()) +
                    ": must be " + std::to_string(2 * kNonceBytes) +
                    " hex digits and end the frame");
  }
  return *nonce;
}

Tag session_key(const Key& key, const Nonce& leader, const Nonce& follower,
                std::string_view robot) {
  const CtxPtr ctx = keyed_context(key.data(), key.size());
  update(ctx.get(), kSessionLabel.data(), kSessionLabel.size());
  const unsigned char zero = 0;
  update(ctx.get(), &zero, 1);
  update(ctx.get(), leader.data(), leader.size());
  update(ctx.get(), follower.data(), follower.size());
  update(ctx.get(), robot.data(), robot.size());
  return finish(ctx.get());
}

struct FrameMac::Impl {
  CtxPtr keyed;  ///< initialised with K_s; duplicated for each frame
};

FrameMac::FrameMac(const Tag& key, Direction sending)
    : impl_(std::make_unique<Impl>()), sending_(sending) {
  impl_->keyed = keyed_context(key.data(), key.size());
}

FrameMac::~FrameMac() = default;

namespace {

Tag frame_tag(EVP_MAC_CTX* keyed, Direction direction, std::uint64_t seq,
              std::string_view message) {
  const CtxPtr ctx(EVP_MAC_CTX_dup(keyed));
  if (!ctx) throw AuthError(openssl_error("EVP_MAC_CTX_dup"));
  const auto d = static_cast<unsigned char>(direction);
  update(ctx.get(), &d, 1);
  const auto s = big_endian(seq);
  update(ctx.get(), s.data(), s.size());
  update(ctx.get(), message.data(), message.size());
  return finish(ctx.get());
}

}  // namespace

Tag FrameMac::tag(const Tag& key, Direction direction, std::uint64_t seq,
                  std::string_view message) {
  const CtxPtr ctx = keyed_context(key.data(), key.size());
  return frame_tag(ctx.get(), direction, seq, message);
}

void FrameMac::seal(std::string& body) {
  const Tag t = frame_tag(impl_->keyed.get(), sending_, send_seq_, body);
  const auto s = big_endian(send_seq_);
  body.append(reinterpret_cast<const char*>(s.data()), s.size());
  body.append(reinterpret_cast<const char*>(t.data()), t.size());
  ++send_seq_;
}

std::string FrameMac::open(std::string& body) {
  if (body.size() < kAuthTrailerBytes) {
    return "no MAC: the frame body is " + std::to_string(body.size()) +
           " bytes, shorter than the " + std::to_string(kAuthTrailerBytes) +
           "-byte trailer (sequence number and MAC)";
  }
  const std::size_t at = body.size() - kAuthTrailerBytes;
  const Direction receiving =
      sending_ == Direction::kToLeader ? Direction::kToFollower : Direction::kToLeader;
  const std::uint64_t seq = read_big_endian(body.data() + at);
  const std::string_view message(body.data(), at);
  const Tag expected = frame_tag(impl_->keyed.get(), receiving, seq, message);
  if (CRYPTO_memcmp(expected.data(), body.data() + at + kSequenceBytes, kTagBytes) != 0) {
    std::string what = "wrong MAC at bytes " + std::to_string(at + kSequenceBytes) + ".." +
                       std::to_string(body.size() - 1) + " of a " + std::to_string(body.size()) +
                       "-byte frame body: not sealed with this session's key";
    if (!body.empty() && body.back() == ')') {
      what += " (the frame ends in ')', as a message sent without a MAC would)";
    }
    return what;
  }
  if (seq != receive_seq_) {
    return "out of sequence: the frame is numbered " + std::to_string(seq) + ", expected " +
           std::to_string(receive_seq_) +
           (seq < receive_seq_ ? " (a replay)" : " (frames missing)");
  }
  ++receive_seq_;
  body.resize(at);
  return {};
}

}  // namespace piconet::net
