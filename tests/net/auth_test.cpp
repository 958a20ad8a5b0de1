#include "net/auth.hpp"

#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <boost/asio/io_context.hpp>
#include <boost/asio/write.hpp>

#include "acl/frame.hpp"
#include "net/session.hpp"
#include "net/socket.hpp"

namespace piconet::net {
namespace {

using ::testing::HasSubstr;
using namespace std::chrono_literals;

Key key_of(const std::string& hex) { return *parse_key_file(hex, "test").piconet; }

Nonce nonce_of(const std::string& hex) { return *nonce_from_hex(hex); }

std::string hex(const Tag& t) { return to_hex(t.data(), t.size()); }

// The test vectors of acl/PROTOCOL.md, section "Authentication"
// (tests/integration/doc_follower.py reproduces them with Python's hmac).
const std::string kVectorKey = "000102030405060708090a0b0c0d0e0f101112131415161718191a1b1c1d1e1f";
const std::string kVectorFollowerNonce = "f0f1f2f3f4f5f6f7f8f9fafbfcfdfeff";
const std::string kVectorLeaderNonce = "a0a1a2a3a4a5a6a7a8a9aaabacadaeaf";
const std::string kVectorSubscribe =
    "(subscribe :sender (agent-identifier :name f2) :receiver (set (agent-identifier :name "
    "leader)) :content \"(join :robot f2 :version 1)\" :language fipa-sl :ontology "
    "piconet-formation :protocol fipa-subscribe :conversation-id formation-f2 :reply-with "
    "join-f2)";
const std::string kVectorCancel =
    "(cancel :sender (agent-identifier :name leader) :receiver (set (agent-identifier :name f2)) "
    ":content #47\"(end :reason run-complete :text \"run complete\") :language fipa-sl :ontology "
    "piconet-formation :protocol fipa-subscribe :conversation-id formation-f2)";

Tag vector_session_key() {
  return session_key(key_of(kVectorKey), nonce_of(kVectorLeaderNonce),
                     nonce_of(kVectorFollowerNonce), "f2");
}

TEST(AuthVectors, SessionKeyAndFrameTagsAreTheProtocolDocuments) {
  EXPECT_EQ(hex(vector_session_key()),
            "530d78c5ef05221f4521ecbd0480c7d7c23842bc511d08f8623f2a724602d9f4");
  ASSERT_EQ(kVectorSubscribe.size(), 255u);
  EXPECT_EQ(hex(FrameMac::tag(vector_session_key(), Direction::kToLeader, 0, kVectorSubscribe)),
            "afc80e1a1fa7578bdbcad0e5747981915eb0b8430df001485d129ec6bdfb99c1");
  ASSERT_EQ(kVectorCancel.size(), 254u);
  EXPECT_EQ(hex(FrameMac::tag(vector_session_key(), Direction::kToFollower, 3, kVectorCancel)),
            "e1ed4dac2eb58908f9f6936d3e175f69f5e323d6bbeb11a6f0d6f28641b22729");
  EXPECT_EQ(follower_hello("f2", nonce_of(kVectorFollowerNonce)),
            "piconet-auth 1 follower f2 f0f1f2f3f4f5f6f7f8f9fafbfcfdfeff");
  EXPECT_EQ(leader_hello(nonce_of(kVectorLeaderNonce)),
            "piconet-auth 1 leader a0a1a2a3a4a5a6a7a8a9aaabacadaeaf");
}

// The vector lines of acl/PROTOCOL.md section 13 ("session key      HEX").
std::map<std::string, std::string> document_vectors() {
  const auto doc = std::filesystem::path(PICONET_PROTOCOL_DOC);
  std::ifstream in(doc);
  EXPECT_TRUE(in) << "cannot open " << doc;
  std::stringstream buffer;
  buffer << in.rdbuf();
  const std::string text = buffer.str();
  const auto begin = text.find("\n## 13. Authentication");
  EXPECT_NE(begin, std::string::npos);
  std::map<std::string, std::string> out;
  if (begin == std::string::npos) return out;
  std::istringstream section(text.substr(begin));
  std::string line;
  for (const char* name : {"key", "robot", "follower nonce", "leader nonce", "session key",
                           "subscribe tag", "cancel tag"}) {
    section.clear();
    section.seekg(0);
    while (std::getline(section, line)) {
      const std::string prefix = std::string(name) + "  ";
      if (line.starts_with(prefix)) {
        out[name] = line.substr(line.find_first_not_of(' ', prefix.size()));
        break;
      }
    }
  }
  return out;
}

TEST(AuthVectors, TheProtocolDocumentStatesTheseVectors) {
  const auto v = document_vectors();
  EXPECT_EQ(v.size(), 7u);
  EXPECT_EQ(v.at("key"), kVectorKey);
  EXPECT_EQ(v.at("robot"), "f2");
  EXPECT_EQ(v.at("follower nonce"), kVectorFollowerNonce);
  EXPECT_EQ(v.at("leader nonce"), kVectorLeaderNonce);
  EXPECT_EQ(v.at("session key"), hex(vector_session_key()));
  EXPECT_EQ(v.at("subscribe tag"),
            hex(FrameMac::tag(vector_session_key(), Direction::kToLeader, 0, kVectorSubscribe)));
  EXPECT_EQ(v.at("cancel tag"),
            hex(FrameMac::tag(vector_session_key(), Direction::kToFollower, 3, kVectorCancel)));
}

TEST(AuthVectors, TheSealedSubscribeIsTheDocumentsFrame) {
  FrameMac follower(vector_session_key(), Direction::kToLeader);
  std::string body = kVectorSubscribe;
  follower.seal(body);
  ASSERT_EQ(body.size(), 255u + kAuthTrailerBytes);
  EXPECT_EQ(acl::make_frame(body).substr(0, 4), std::string("\x00\x00\x01\x27", 4));
  EXPECT_EQ(to_hex(reinterpret_cast<const unsigned char*>(body.data()) + 255, 8),
            "0000000000000000");
  EXPECT_EQ(to_hex(reinterpret_cast<const unsigned char*>(body.data()) + 263, 32),
            "afc80e1a1fa7578bdbcad0e5747981915eb0b8430df001485d129ec6bdfb99c1");
}

// Two ends of one session, as leader and follower derive them.
struct Pair {
  FrameMac leader{vector_session_key(), Direction::kToFollower};
  FrameMac follower{vector_session_key(), Direction::kToLeader};
};

TEST(FrameMac, SealedFramesOpenInOrderBothWays) {
  Pair p;
  for (int i = 0; i < 5; ++i) {
    std::string up = "(inform " + std::to_string(i) + ")";
    p.follower.seal(up);
    ASSERT_EQ(p.leader.open(up), "");
    EXPECT_EQ(up, "(inform " + std::to_string(i) + ")");
    std::string down = "step " + std::to_string(i);
    p.leader.seal(down);
    ASSERT_EQ(p.follower.open(down), "");
    EXPECT_EQ(down, "step " + std::to_string(i));
  }
  EXPECT_EQ(p.leader.received(), 5u);
  EXPECT_EQ(p.leader.sent(), 5u);
}

TEST(FrameMac, AReplayedFrameIsOutOfSequence) {
  Pair p;
  std::string first = "(inform a)";
  p.follower.seal(first);
  const std::string recorded = first;
  ASSERT_EQ(p.leader.open(first), "");
  std::string again = recorded;
  EXPECT_THAT(p.leader.open(again),
              HasSubstr("out of sequence: the frame is numbered 0, expected 1 (a replay)"));
}

TEST(FrameMac, AFrameAheadOfItsTurnIsOutOfSequence) {
  Pair p;
  std::string a = "a", b = "b";
  p.follower.seal(a);
  p.follower.seal(b);
  EXPECT_THAT(p.leader.open(b), HasSubstr("numbered 1, expected 0 (frames missing)"));
}

TEST(FrameMac, AWrongKeyIsAWrongMac) {
  FrameMac leader(vector_session_key(), Direction::kToFollower);
  const Tag other = session_key(key_of(std::string(64, '7')), nonce_of(kVectorLeaderNonce),
                                nonce_of(kVectorFollowerNonce), "f2");
  FrameMac stranger(other, Direction::kToLeader);
  std::string body = kVectorSubscribe;
  stranger.seal(body);
  EXPECT_THAT(leader.open(body), HasSubstr("wrong MAC at bytes 263..294 of a 295-byte frame body"));
}

TEST(FrameMac, ARecordedSessionFailsUnderNewNonces) {
  FrameMac old_follower(vector_session_key(), Direction::kToLeader);
  std::string recorded = kVectorSubscribe;
  old_follower.seal(recorded);
  const Tag fresh =
      session_key(key_of(kVectorKey), random_nonce(), nonce_of(kVectorFollowerNonce), "f2");
  FrameMac leader(fresh, Direction::kToFollower);
  EXPECT_THAT(leader.open(recorded), HasSubstr("wrong MAC"));
}

TEST(FrameMac, AFrameReflectedBackToItsSenderIsRefused) {
  Pair p;
  std::string body = "(inform x)";
  p.follower.seal(body);
  EXPECT_THAT(p.follower.open(body), HasSubstr("wrong MAC"));  // the direction is in the MAC
}

TEST(FrameMac, AMessageWithoutMacIsRefusedAndSaysSo) {
  Pair p;
  std::string bare = kVectorCancel;
  EXPECT_THAT(p.follower.open(bare),
              HasSubstr("(the frame ends in ')', as a message sent without a MAC would)"));
  std::string tiny = "(cancel)";
  EXPECT_THAT(p.follower.open(tiny),
              HasSubstr("no MAC: the frame body is 8 bytes, shorter than the 40-byte trailer"));
}

TEST(FrameMac, ATruncatedMacIsRefused) {
  Pair p;
  std::string body = kVectorCancel;
  p.leader.seal(body);
  body.resize(body.size() - 1);
  EXPECT_THAT(p.follower.open(body), HasSubstr("wrong MAC"));
  std::string flipped = kVectorCancel;
  p.leader.seal(flipped);
  flipped[10] ^= 1;  // one bit of the message
  FrameMac fresh_follower(vector_session_key(), Direction::kToLeader);
  EXPECT_THAT(fresh_follower.open(flipped), HasSubstr("wrong MAC"));
}

TEST(KeyFile, ReadsThePiconetKeyAndRobotKeys) {
  const KeyRing ring = parse_key_file(
      "# keys\n" + std::string(32, 'a') + "\n\nf1 " + std::string(64, 'B') + "\r\n", "k");
  ASSERT_TRUE(ring.piconet);
  EXPECT_EQ(ring.piconet->size(), 16u);
  ASSERT_NE(ring.find("f1"), nullptr);
  EXPECT_EQ(ring.find("f1")->size(), 32u);
  EXPECT_EQ((*ring.find("f1"))[0], 0xbb);
  EXPECT_EQ(ring.find("f2"), &*ring.piconet);
  const KeyRing only_f1 = parse_key_file("f1 " + std::string(32, '0'), "k");
  EXPECT_EQ(only_f1.find("f2"), nullptr);
}

TEST(KeyFile, RefusesShortBadAndDuplicateKeysNamingTheLine) {
  const auto message = [](const std::string& text) {
    try {
      parse_key_file(text, "keys.txt");
    } catch (const AuthError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_THAT(message(std::string(30, 'a')),
              HasSubstr("keys.txt:1: the key is 15 bytes: must be 16 to 64 bytes"));
  EXPECT_THAT(message("\nf1 " + std::string(31, 'a')),
              HasSubstr("keys.txt:2: a key is an even number of hex digits, got 31"));
  EXPECT_THAT(message(std::string(31, 'a') + "g"),
              HasSubstr("keys.txt:1: character 32 of the key is not a hex digit"));
  EXPECT_THAT(message(std::string(32, 'a') + "\npiconet " + std::string(32, 'b')),
              HasSubstr("keys.txt:2: a second piconet key"));
  EXPECT_THAT(message("f1 " + std::string(32, 'a') + "\nf1 " + std::string(32, 'b')),
              HasSubstr("keys.txt:2: a second key for 'f1'"));
  EXPECT_THAT(message("# nothing\n"), HasSubstr("keys.txt: no key in the file"));
  EXPECT_THAT(message("f1 aa bb"), HasSubstr("more than two fields"));
  EXPECT_THROW(load_key_file("/nonexistent/key"), AuthError);
}

TEST(Hello, ParsesOnlyTheExactForm) {
  const FollowerHello h =
      parse_follower_hello(follower_hello("f1", nonce_of(kVectorFollowerNonce)));
  EXPECT_EQ(h.robot, "f1");
  EXPECT_EQ(h.nonce, nonce_of(kVectorFollowerNonce));
  EXPECT_EQ(parse_leader_hello(leader_hello(nonce_of(kVectorLeaderNonce))),
            nonce_of(kVectorLeaderNonce));
  const auto message = [](auto parse, const std::string& body) {
    try {
      parse(body);
    } catch (const AuthError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_THAT(message(parse_follower_hello, kVectorSubscribe),
              HasSubstr("expected the follower's hello"));
  EXPECT_THAT(message(parse_follower_hello, "piconet-auth 1 follower f1 abc"),
              HasSubstr("nonce at byte 27: must be 32 hex digits"));
  EXPECT_THAT(message(parse_follower_hello, "piconet-auth 1 follower f1"),
              HasSubstr("no nonce after the robot name"));
  EXPECT_THAT(message(parse_leader_hello, "piconet-auth 1 leader " + kVectorLeaderNonce + "x"),
              HasSubstr("nonce at byte 22"));
  EXPECT_THAT(message(parse_leader_hello, kVectorCancel), HasSubstr("expected the leader's hello"));
}

TEST(Nonce, IsFreshEachTime) { EXPECT_NE(random_nonce(), random_nonce()); }

// --- sessions over loopback -------------------------------------------------

std::string framed(const std::string& body) { return acl::make_frame(body); }

class AuthSessionTest : public ::testing::Test {
 protected:
  void SetUp() override {
    listener_ = Listener::open(io_.get_executor(), Endpoint::parse("tcp://127.0.0.1:0"));
    std::optional<Protocol::socket> accepted;
    listener_->start([&](Protocol::socket s) { accepted.emplace(std::move(s)); });
    std::optional<ConnectResult> connected;
    async_connect(io_.get_executor(), listener_->local_endpoint(), {},
                  [&](ConnectResult r) { connected = std::move(r); });
    run_until([&] { return accepted && connected; });
    ASSERT_TRUE(accepted && connected);
    listener_->stop();
    server_socket_.emplace(std::move(*accepted));
    client_socket_.emplace(std::move(connected->socket));
  }

  template <class Predicate>
  bool run_until(Predicate done, std::chrono::milliseconds limit = 3000ms) {
    const auto deadline = std::chrono::steady_clock::now() + limit;
    io_.restart();
    while (!done() && std::chrono::steady_clock::now() < deadline) io_.run_one_until(deadline);
    return done();
  }

  static SessionOptions options(SessionAuth::Role role, const std::string& key_hex) {
    auto auth = std::make_shared<SessionAuth>();
    auth->role = role;
    auth->keys = parse_key_file(key_hex, "test");
    auth->robot = "f1";
    SessionOptions o;
    o.auth = std::move(auth);
    return o;
  }

  // Reads what the peer wrote on a raw socket until `n` frames are in.
  std::vector<std::string> read_frames(Protocol::socket& s, std::size_t n) {
    acl::FrameDecoder decoder(acl::kDefaultMaxFrameBytes);
    std::vector<std::string> out;
    std::vector<char> buffer(4096);
    const auto deadline = std::chrono::steady_clock::now() + 3s;
    while (out.size() < n && std::chrono::steady_clock::now() < deadline) {
      boost::system::error_code ec;
      s.non_blocking(true, ec);
      const std::size_t got = s.read_some(boost::asio::buffer(buffer), ec);
      if (ec == boost::asio::error::would_block) {
        io_.restart();
        io_.run_for(5ms);
        continue;
      }
      if (ec) break;
      decoder.feed(std::string_view(buffer.data(), got));
      while (auto b = decoder.next()) out.push_back(std::move(*b));
    }
    return out;
  }

  boost::asio::io_context io_;
  std::shared_ptr<Listener> listener_;
  std::optional<Protocol::socket> server_socket_;
  std::optional<Protocol::socket> client_socket_;
};

const std::string kKey = std::string(64, 'c');

TEST_F(AuthSessionTest, LeaderAndFollowerAuthenticateAndFramesSentEarlyWait) {
  auto leader =
      Session::create(std::move(*server_socket_), options(SessionAuth::Role::kLeader, kKey));
  auto follower =
      Session::create(std::move(*client_socket_), options(SessionAuth::Role::kFollower, kKey));
  std::vector<std::string> at_leader, at_follower;
  leader->start([&](std::string b) { at_leader.push_back(std::move(b)); }, {});
  follower->start([&](std::string b) { at_follower.push_back(std::move(b)); }, {});
  ASSERT_TRUE(follower->send("(subscribe one)"));  // before the handshake: held
  ASSERT_TRUE(follower->send("(subscribe two)"));
  ASSERT_TRUE(run_until([&] { return at_leader.size() == 2; }));
  EXPECT_EQ(at_leader, (std::vector<std::string>{"(subscribe one)", "(subscribe two)"}));
  EXPECT_EQ(leader->authenticated_as(), "f1");
  leader->send("(agree)");
  ASSERT_TRUE(run_until([&] { return at_follower.size() == 1; }));
  EXPECT_EQ(at_follower[0], "(agree)");
}

// A link layer that loses every second body it is given (both ways) and
// records the frame sizes it is told.
class LoseEverySecond : public LinkLayer {
 public:
  void on_send(std::string body, std::size_t frame_bytes, const Forward& forward) override {
    sizes.push_back(frame_bytes);
    if (n_++ % 2 == 0) forward(std::move(body));
  }
  void on_receive(std::string body, std::size_t frame_bytes, const Forward& forward) override {
    sizes.push_back(frame_bytes);
    if (n_++ % 2 == 0) forward(std::move(body));
  }
  std::vector<std::size_t> sizes;

 private:
  int n_ = 0;
};

// The link layer sits before the seal and after the check: bodies it loses
// take no sequence number, so the peer takes every one that is carried; the
// sizes it is told count the 40-byte trailer.
TEST_F(AuthSessionTest, ALinkLayerThatLosesFramesLeavesTheSequenceWhole) {
  auto leader_options = options(SessionAuth::Role::kLeader, kKey);
  auto leader_link = std::make_shared<LoseEverySecond>();
  leader_options.link = leader_link;
  auto leader = Session::create(std::move(*server_socket_), leader_options);
  auto follower =
      Session::create(std::move(*client_socket_), options(SessionAuth::Role::kFollower, kKey));
  std::vector<std::string> at_leader, at_follower;
  bool ended = false;
  leader->start([&](std::string b) { at_leader.push_back(std::move(b)); },
                [&](const SessionEnd&) { ended = true; });
  follower->start([&](std::string b) { at_follower.push_back(std::move(b)); },
                  [&](const SessionEnd&) { ended = true; });
  for (const char* b : {"up0", "up1", "up2", "up3"}) ASSERT_TRUE(follower->send(b));
  ASSERT_TRUE(run_until([&] { return leader_link->sizes.size() == 4; }));
  for (const char* b : {"down0", "down1", "down2", "down3", "down4"}) leader->send(b);
  ASSERT_TRUE(run_until([&] { return at_follower.size() == 3; }));
  run_until([] { return false; }, 50ms);
  EXPECT_FALSE(ended);
  // The layer loses its n-th body when n is odd: up0 (kept), up1, up2
  // (kept), up3, then down0 (kept), down1, down2 (kept), down3, down4 (kept).
  EXPECT_EQ(at_leader, (std::vector<std::string>{"up0", "up2"}));
  EXPECT_EQ(at_follower, (std::vector<std::string>{"down0", "down2", "down4"}));
  ASSERT_EQ(leader_link->sizes.size(), 9u);
  EXPECT_EQ(leader_link->sizes[0], 4 + 3 + kAuthTrailerBytes);
  EXPECT_EQ(leader_link->sizes[4], 4 + 5 + kAuthTrailerBytes);
  leader->stop();
  follower->stop();
}

TEST_F(AuthSessionTest, AFollowerWithAnotherKeyIsRefusedAtItsFirstFrame) {
  auto leader =
      Session::create(std::move(*server_socket_), options(SessionAuth::Role::kLeader, kKey));
  auto follower = Session::create(std::move(*client_socket_),
                                  options(SessionAuth::Role::kFollower, std::string(64, 'd')));
  std::vector<std::string> at_leader;
  std::optional<SessionEnd> ended;
  leader->start([&](std::string b) { at_leader.push_back(std::move(b)); },
                [&](const SessionEnd& e) { ended = e; });
  follower->start([](std::string) {}, {});
  follower->send("(subscribe)");
  ASSERT_TRUE(run_until([&] { return ended.has_value(); }));
  EXPECT_TRUE(at_leader.empty());
  EXPECT_THAT(ended->what, HasSubstr("not authenticated: frame 1 after the hello: wrong MAC"));
}

TEST_F(AuthSessionTest, ALeaderRefusesAPeerThatSendsAMessageInsteadOfAHello) {
  auto leader =
      Session::create(std::move(*server_socket_), options(SessionAuth::Role::kLeader, kKey));
  std::vector<std::string> at_leader;
  std::optional<SessionEnd> ended;
  leader->start([&](std::string b) { at_leader.push_back(std::move(b)); },
                [&](const SessionEnd& e) { ended = e; });
  boost::asio::write(*client_socket_, boost::asio::buffer(framed(kVectorSubscribe)));
  ASSERT_TRUE(run_until([&] { return ended.has_value(); }));
  EXPECT_TRUE(at_leader.empty());
  EXPECT_THAT(
      ended->what,
      HasSubstr("not authenticated: expected the follower's hello \"piconet-auth 1 "
                "follower ROBOT NONCE\" at byte 0 (is the follower started without --key?)"));
}

TEST_F(AuthSessionTest, AFollowerDoesNotActOnACancelWithoutMac) {
  auto follower =
      Session::create(std::move(*client_socket_), options(SessionAuth::Role::kFollower, kKey));
  std::vector<std::string> at_follower;
  std::optional<SessionEnd> ended;
  follower->start([&](std::string b) { at_follower.push_back(std::move(b)); },
                  [&](const SessionEnd& e) { ended = e; });
  // A fake leader without the key: reads the hello, answers one of its own
  // (it may choose its nonce), then sends a bare cancel.
  const auto hello = read_frames(*server_socket_, 1);
  ASSERT_EQ(hello.size(), 1u);
  EXPECT_THAT(hello[0], HasSubstr("piconet-auth 1 follower f1 "));
  boost::asio::write(*server_socket_, boost::asio::buffer(framed(leader_hello(random_nonce())) +
                                                          framed(kVectorCancel)));
  ASSERT_TRUE(run_until([&] { return ended.has_value(); }));
  EXPECT_TRUE(at_follower.empty());
  EXPECT_THAT(ended->what, HasSubstr("not authenticated: frame 1 after the hello: wrong MAC"));
  EXPECT_THAT(ended->what, HasSubstr("as a message sent without a MAC would"));
}

TEST_F(AuthSessionTest, AFollowerRefusesALeaderWithoutAHello) {
  auto follower =
      Session::create(std::move(*client_socket_), options(SessionAuth::Role::kFollower, kKey));
  std::vector<std::string> at_follower;
  std::optional<SessionEnd> ended;
  follower->start([&](std::string b) { at_follower.push_back(std::move(b)); },
                  [&](const SessionEnd& e) { ended = e; });
  boost::asio::write(*server_socket_, boost::asio::buffer(framed(kVectorCancel)));
  ASSERT_TRUE(run_until([&] { return ended.has_value(); }));
  EXPECT_TRUE(at_follower.empty());
  EXPECT_THAT(ended->what, HasSubstr("expected the leader's hello"));
}

// --- the scenario's digest (an agree's :succession, PROTOCOL.md section 15) ---

TEST(Sha256, TheFips180Vectors) {
  // FIPS 180-2, appendix B.1 ("abc") and the empty message.
  EXPECT_EQ(sha256_hex(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(sha256_hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  // B.2: the two-block message.
  EXPECT_EQ(sha256_hex("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq"),
            "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
  // Bytes, not a C string: a NUL inside counts.
  EXPECT_NE(sha256_hex(std::string_view("a\0b", 3)), sha256_hex("a"));
}

TEST(Sha256, TheScenarioDigestIsOfTheCompactSortedDump) {
  const auto a = nlohmann::json::parse(R"({"leader": {"name": "leader", "x": 0.1}, "dt": 0.01})");
  const auto b =
      nlohmann::json::parse("{\"dt\":0.01,\n  \"leader\":{\"x\":0.1,\"name\":\"leader\"}}");
  EXPECT_EQ(a.dump(), R"({"dt":0.01,"leader":{"name":"leader","x":0.1}})");
  EXPECT_EQ(scenario_digest(a), sha256_hex(R"({"dt":0.01,"leader":{"name":"leader","x":0.1}})"));
  // Spacing and key order do not change it; a value does.
  EXPECT_EQ(scenario_digest(a), scenario_digest(b));
  auto c = a;
  c["dt"] = 0.02;
  EXPECT_NE(scenario_digest(a), scenario_digest(c));
  const std::string d = scenario_digest(a);
  EXPECT_EQ(d.size(), 64u);
  EXPECT_EQ(d.find_first_not_of("0123456789abcdef"), std::string::npos);
}

TEST(Sha256, TheProtocolDocumentsDigestIsOfTheScenarioItNames) {
  // acl/PROTOCOL.md section 4, "agree (with succession)": its :digest is
  // scenario_digest() of scenarios/examples/handover_three_robots.json (when
  // that file changes, the example's digest and byte count change with it).
  const auto doc = std::filesystem::path(PICONET_PROTOCOL_DOC);
  std::ifstream in(doc);
  ASSERT_TRUE(in) << "cannot open " << doc;
  std::stringstream buffer;
  buffer << in.rdbuf();
  const std::string text = buffer.str();
  const std::string key = ":digest \"";
  const auto at = text.find(key);
  ASSERT_NE(at, std::string::npos);
  const std::string stated = text.substr(at + key.size(), 64);
  const auto file =
      doc.parent_path().parent_path() / "scenarios" / "examples" / "handover_three_robots.json";
  std::ifstream scenario(file);
  ASSERT_TRUE(scenario) << "cannot open " << file;
  EXPECT_EQ(stated, scenario_digest(nlohmann::json::parse(scenario)));
}

}  // namespace
}  // namespace piconet::net
