#include "net/hub.hpp"

#include <sys/socket.h>
#include <unistd.h>

#include <map>
#include <optional>
#include <string>
#include <vector>

#include <bluetooth/bluetooth.h>
#include <bluetooth/rfcomm.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <boost/asio/io_context.hpp>
#include <boost/asio/write.hpp>

namespace piconet::net {
namespace {

using ::testing::HasSubstr;
using namespace std::chrono_literals;

// A follower as the hub sees one: its own session in the same io_context.
struct Client {
  std::shared_ptr<Session> session;
  std::vector<std::string> inbox;
  std::optional<SessionEnd> end;
};

class HubTest : public ::testing::Test {
 protected:
  // The application on top of the hub, standing in for the leader: "join
  // NAME" is answered "agree NAME" or "refuse REASON" (then closed);
  // "ping" from a joined follower is answered "pong NAME".
  void start_hub(HubOptions options) {
    hub_.emplace(io_.get_executor(), Endpoint::parse("tcp://127.0.0.1:0"), std::move(options));
    hub_->start({
        .on_connect = [this](const Peer&) { ++connects_; },
        .on_frame =
            [this](const Peer& peer, std::string body) {
              if (peer.name.empty()) {
                if (body.rfind("join ", 0) != 0)
                  return hub_->send_and_close(peer.id, "refuse not-a-join");
                const auto name = body.substr(5);
                const auto result = hub_->join(peer.id, name);
                if (result == JoinResult::kJoined) {
                  hub_->send(peer.id, "agree " + name);
                } else {
                  hub_->send_and_close(peer.id, "refuse " + std::string(to_string(result)));
                }
              } else if (body == "ping") {
                hub_->send(peer.id, "pong " + peer.name);
              }
            },
        .on_disconnect =
            [this](const Peer& peer, const SessionEnd& why) {
              disconnects_.push_back({peer.name, why});
            },
    });
  }

  Client& connect(const std::string& key) {
    Client& c = clients_[key];
    std::optional<ConnectResult> result;
    async_connect(io_.get_executor(), hub_->local_endpoint(), {},
                  [&](ConnectResult r) { result = std::move(r); });
    run_until([&] { return result.has_value(); });
    EXPECT_TRUE(result && !result->ec) << (result ? result->error : "no result");
    c.session = Session::create(std::move(result->socket));
    c.session->start([&c](std::string b) { c.inbox.push_back(std::move(b)); },
                     [&c](const SessionEnd& e) { c.end = e; });
    return c;
  }

  // Joins and waits for the answer.
  std::string join(const std::string& key, const std::string& name) {
    Client& c = connect(key);
    c.session->send("join " + name);
    run_until([&] { return !c.inbox.empty(); });
    return c.inbox.empty() ? "(no answer)" : c.inbox.front();
  }

  std::string ping(Client& c) {
    const auto before = c.inbox.size();
    c.session->send("ping");
    run_until([&] { return c.inbox.size() > before || c.end; });
    return c.inbox.size() > before ? c.inbox.back() : "(no answer)";
  }

  template <class Predicate>
  bool run_until(Predicate done, std::chrono::milliseconds limit = 3000ms) {
    const auto deadline = std::chrono::steady_clock::now() + limit;
    io_.restart();
    while (!done() && std::chrono::steady_clock::now() < deadline) io_.run_one_until(deadline);
    return done();
  }

  void TearDown() override {
    for (auto& [key, c] : clients_)
      if (c.session) c.session->stop();
    if (hub_) hub_->stop();
    io_.restart();
    io_.run_for(1s);
    EXPECT_TRUE(io_.stopped()) << "work left after stop()";
  }

  struct Disconnect {
    std::string name;
    SessionEnd why;
  };
  boost::asio::io_context io_;
  std::optional<Hub> hub_;
  std::map<std::string, Client> clients_;
  std::vector<Disconnect> disconnects_;
  int connects_ = 0;
};

TEST_F(HubTest, ReportsTheBoundPort) {
  start_hub({});
  EXPECT_EQ(hub_->local_endpoint().tcp().host, "127.0.0.1");
  EXPECT_NE(hub_->local_endpoint().tcp().port, 0);
  EXPECT_EQ(hub_->limit(), 7u);
}

TEST_F(HubTest, TheFollowerOverTheLimitIsRefusedAndTheOthersCarryOn) {
  HubOptions options;
  options.max_followers = 3;
  start_hub(options);
  for (const char* name : {"f1", "f2", "f3"})
    EXPECT_EQ(join(name, name), std::string("agree ") + name);
  EXPECT_TRUE(hub_->full());
  EXPECT_EQ(join("f4", "f4"), "refuse piconet full");
  Client& refused = clients_["f4"];
  ASSERT_TRUE(run_until([&] { return refused.end.has_value(); }));
  EXPECT_EQ(refused.end->ec, boost::asio::error::eof);  // closed after the refuse was written
  EXPECT_EQ(refused.inbox, std::vector<std::string>{"refuse piconet full"});
  ASSERT_TRUE(run_until([&] { return disconnects_.size() == 1; }));
  EXPECT_EQ(disconnects_[0].why.what, "closed after the last write");

  EXPECT_EQ(hub_->joined(), 3u);
  for (const char* name : {"f1", "f2", "f3"})
    EXPECT_EQ(ping(clients_[name]), std::string("pong ") + name);
}

TEST_F(HubTest, ADuplicateNameIsRefused) {
  start_hub({});
  EXPECT_EQ(join("a", "robot"), "agree robot");
  EXPECT_EQ(join("b", "robot"), "refuse name already joined");
  EXPECT_EQ(ping(clients_["a"]), "pong robot");
}

TEST_F(HubTest, AnOversizedFrameClosesThatSessionOnly) {
  start_hub({});
  EXPECT_EQ(join("f1", "f1"), "agree f1");
  EXPECT_EQ(join("f2", "f2"), "agree f2");
  // A plain socket that sends a header announcing 4 GiB - 1.
  std::optional<ConnectResult> raw;
  async_connect(io_.get_executor(), hub_->local_endpoint(), {},
                [&](ConnectResult r) { raw = std::move(r); });
  ASSERT_TRUE(run_until([&] { return raw.has_value(); }));
  ASSERT_FALSE(raw->ec);
  boost::asio::write(raw->socket, boost::asio::buffer(std::string("\xff\xff\xff\xff", 4)));
  ASSERT_TRUE(run_until([&] {
    for (const auto& d : disconnects_)
      if (d.why.ec == boost::system::errc::bad_message) return true;
    return false;
  }));
  ASSERT_EQ(disconnects_.size(), 1u);
  EXPECT_EQ(disconnects_[0].name, "");
  EXPECT_THAT(disconnects_[0].why.what, HasSubstr(": bad frame: "));
  EXPECT_EQ(ping(clients_["f1"]), "pong f1");
  EXPECT_EQ(ping(clients_["f2"]), "pong f2");
  EXPECT_EQ(hub_->joined(), 2u);
}

TEST_F(HubTest, ADisconnectNamesTheFollowerAndFreesItsPlace) {
  HubOptions options;
  options.max_followers = 1;
  start_hub(options);
  EXPECT_EQ(join("first", "f1"), "agree f1");
  clients_["first"].session->stop();  // the follower goes away
  ASSERT_TRUE(run_until([&] { return !disconnects_.empty(); }));
  EXPECT_EQ(disconnects_[0].name, "f1");
  EXPECT_EQ(disconnects_[0].why.ec, boost::asio::error::eof);
  EXPECT_THAT(disconnects_[0].why.what, HasSubstr(": peer closed the connection"));
  EXPECT_EQ(hub_->joined(), 0u);
  EXPECT_EQ(join("second", "f1"), "agree f1");
}

TEST_F(HubTest, APeerThatSaysNothingTimesOut) {
  HubOptions options;
  options.read_timeout = 50ms;
  start_hub(options);
  connect("silent");
  ASSERT_TRUE(run_until([&] { return !disconnects_.empty(); }));
  EXPECT_EQ(disconnects_[0].name, "");
  EXPECT_EQ(disconnects_[0].why.ec, boost::system::errc::timed_out);
  EXPECT_EQ(hub_->connected(), 0u);
}

// Counts what passes through; one instance per session.
class CountingLink : public LinkLayer {
 public:
  explicit CountingLink(int& made) { ++made; }
  void on_send(std::string body, std::size_t, const Forward& forward) override {
    forward(std::move(body));
  }
  void on_receive(std::string body, std::size_t, const Forward& forward) override {
    forward(body + " via link");
  }
};

TEST_F(HubTest, EverySessionGetsItsLinkLayer) {
  int made = 0;
  std::vector<std::string> addresses;
  HubOptions options;
  options.make_link = [&](const Peer& peer) {
    addresses.push_back(peer.address);
    return std::make_shared<CountingLink>(made);
  };
  start_hub(options);
  // The hub's leader logic sees "join f1 via link", so the name carries it.
  EXPECT_EQ(join("f1", "f1"), "agree f1 via link");
  EXPECT_EQ(join("f2", "f2"), "agree f2 via link");
  EXPECT_EQ(made, 2);
  ASSERT_EQ(addresses.size(), 2u);
  EXPECT_THAT(addresses[0], HasSubstr("tcp://127.0.0.1:"));
}

TEST_F(HubTest, SendToAnUnknownPeerIsFalse) {
  start_hub({});
  EXPECT_FALSE(hub_->send(PeerId{42}, "x"));
  EXPECT_EQ(hub_->join(PeerId{42}, "x"), JoinResult::kUnknownPeer);
}

TEST(HubOptions, RfcommHoldsAtMostSevenActiveFollowers) {
  HubOptions options;
  options.max_followers = 8;
  try {
    options.validate(Endpoint::parse("rfcomm://any/1"));
    FAIL() << "accepted 8";
  } catch (const NetError& e) {
    EXPECT_EQ(std::string(e.what()),
              "max_followers = 8: an RFCOMM piconet holds at most 7 active followers");
  }
  EXPECT_NO_THROW(options.validate(Endpoint::parse("tcp://127.0.0.1:0")));
  options.max_followers = 0;
  try {
    options.validate(Endpoint::parse("tcp://127.0.0.1:0"));
    FAIL() << "accepted 0";
  } catch (const NetError& e) {
    EXPECT_EQ(std::string(e.what()), "max_followers = 0: must be at least 1");
  }
}

TEST(HubRfcomm, ListeningWithoutKernelSupportSaysSo) {
  const int fd = ::socket(AF_BLUETOOTH, SOCK_STREAM, BTPROTO_RFCOMM);
  if (fd >= 0) {
    ::close(fd);
    GTEST_SKIP() << "this kernel has Bluetooth sockets";
  }
  boost::asio::io_context io;
  try {
    Hub hub(io.get_executor(), Endpoint::parse("rfcomm://any/1"), {});
    FAIL() << "listened";
  } catch (const NetError& e) {
    EXPECT_THAT(e.what(), HasSubstr("rfcomm://any/1: Bluetooth sockets are not supported by this "
                                    "kernel"));
  }
}

}  // namespace
}  // namespace piconet::net
