#include "net/follower_link.hpp"

#include <thread>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <boost/asio/executor_work_guard.hpp>
#include <boost/asio/io_context.hpp>
#include <boost/asio/post.hpp>

#include "net/hub.hpp"

namespace piconet::net {
namespace {

using ::testing::HasSubstr;
using namespace std::chrono_literals;

// A leader in its own thread (as in another process): echoes "echo X" as X,
// answers "quit" with "bye" and then closes, sends nothing for "silence".
class Leader {
 public:
  Leader() : hub_(io_.get_executor(), Endpoint::parse("tcp://127.0.0.1:0"), {}) {
    Hub::Handlers handlers;
    handlers.on_frame = [this](const Peer& peer, std::string frame) {
      const std::string_view body = frame;
      if (body.substr(0, 5) == "echo ") hub_.send(peer.id, body.substr(5));
      if (body == "quit") hub_.send_and_close(peer.id, "bye");
    };
    hub_.start(std::move(handlers));
    thread_ = std::thread([this] { io_.run(); });
  }
  ~Leader() {
    boost::asio::post(io_, [this] {
      hub_.stop();
      work_.reset();
    });
    thread_.join();
  }
  Endpoint endpoint() const { return uri_; }

 private:
  boost::asio::io_context io_;
  boost::asio::executor_work_guard<boost::asio::io_context::executor_type> work_{
      io_.get_executor()};
  Hub hub_;
  Endpoint uri_{hub_.local_endpoint()};
  std::thread thread_;
};

TEST(FollowerLink, SendAndReceive) {
  Leader leader;
  FollowerLink link;
  link.connect(leader.endpoint(), 2s);
  EXPECT_TRUE(link.is_open());
  link.send("echo hello");
  link.send("echo " + std::string(50000, 'w'));
  EXPECT_EQ(link.receive(2s), "hello");
  EXPECT_EQ(link.receive(2s), std::string(50000, 'w'));
}

TEST(FollowerLink, ReceiveTimesOutWithNothing) {
  Leader leader;
  FollowerLink link;
  link.connect(leader.endpoint(), 2s);
  const auto start = std::chrono::steady_clock::now();
  EXPECT_EQ(link.receive(50ms), std::nullopt);
  const auto took = std::chrono::steady_clock::now() - start;
  EXPECT_GE(took, 50ms);
  EXPECT_LT(took, 1s);
  EXPECT_EQ(link.receive(0ms), std::nullopt);  // a poll
}

TEST(FollowerLink, FramesBeforeTheEndAreKeptThenTheEndIsAnError) {
  Leader leader;
  FollowerLink link;
  link.connect(leader.endpoint(), 2s);
  link.send("quit");
  EXPECT_EQ(link.receive(2s), "bye");
  try {
    link.receive(2s);
    FAIL() << "no end";
  } catch (const NetError& e) {
    EXPECT_THAT(e.what(), HasSubstr("link to the leader ended: tcp://127.0.0.1:"));
    EXPECT_THAT(e.what(), HasSubstr(": peer closed the connection"));
  }
  EXPECT_FALSE(link.is_open());
  EXPECT_THROW(link.send("x"), NetError);
}

TEST(FollowerLink, RefusedConnectIsAClearError) {
  std::string uri;
  {
    Leader leader;
    uri = leader.endpoint().to_string();
  }
  FollowerLink link;
  try {
    link.connect(Endpoint::parse(uri), 1s);
    FAIL() << "connected";
  } catch (const NetError& e) {
    EXPECT_EQ(std::string(e.what()), uri + ": connect failed: Connection refused");
  }
  EXPECT_THROW(link.receive(0ms), NetError);
}

}  // namespace
}  // namespace piconet::net
