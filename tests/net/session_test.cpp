#include "net/session.hpp"

#include <sys/socket.h>

#include <optional>
#include <random>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <boost/asio/io_context.hpp>
#include <boost/asio/write.hpp>

#include "acl/frame.hpp"
#include "net/socket.hpp"

namespace piconet::net {
namespace {

using ::testing::HasSubstr;
using namespace std::chrono_literals;

// The frame format written out independently of acl's encoder: 4-byte
// big-endian length, then the body.
std::string frame_bytes(const std::string& body) {
  const auto n = static_cast<std::uint32_t>(body.size());
  std::string out{static_cast<char>(n >> 24), static_cast<char>((n >> 16) & 0xff),
                  static_cast<char>((n >> 8) & 0xff), static_cast<char>(n & 0xff)};
  return out + body;
}

class SessionTest : public ::testing::Test {
 protected:
  // A connected pair of sockets over loopback, port 0.
  void SetUp() override {
    listener_ = Listener::open(io_.get_executor(), Endpoint::parse("tcp://127.0.0.1:0"));
    std::optional<Protocol::socket> accepted;
    listener_->start([&](Protocol::socket s) { accepted.emplace(std::move(s)); });
    std::optional<ConnectResult> connected;
    async_connect(io_.get_executor(), listener_->local_endpoint(), {},
                  [&](ConnectResult r) { connected = std::move(r); });
    run_until([&] { return accepted && connected; });
    ASSERT_TRUE(accepted && connected);
    ASSERT_FALSE(connected->ec) << connected->error;
    listener_->stop();
    server_socket_.emplace(std::move(*accepted));
    client_socket_.emplace(std::move(connected->socket));
  }

  template <class Predicate>
  bool run_until(Predicate done, std::chrono::milliseconds limit = 3000ms) {
    const auto deadline = std::chrono::steady_clock::now() + limit;
    io_.restart();
    while (!done() && std::chrono::steady_clock::now() < deadline) {
      io_.run_one_until(deadline);
    }
    return done();
  }

  boost::asio::io_context io_;
  std::shared_ptr<Listener> listener_;
  std::optional<Protocol::socket> server_socket_;
  std::optional<Protocol::socket> client_socket_;
};

TEST_F(SessionTest, FramesBothWaysInOrderIncludingTheLargest) {
  auto server = Session::create(std::move(*server_socket_));
  auto client = Session::create(std::move(*client_socket_));
  std::vector<std::string> at_server, at_client;
  server->start([&](std::string b) { at_server.push_back(std::move(b)); }, {});
  client->start([&](std::string b) { at_client.push_back(std::move(b)); }, {});

  std::mt19937 rng(7);
  std::vector<std::string> sent;
  sent.push_back(std::string(acl::kDefaultMaxFrameBytes, 'x'));  // exactly the maximum
  sent.push_back("");                                            // an empty body is a frame
  for (int i = 0; i < 1000; ++i) {
    std::string body(1 + rng() % 40, ' ');
    for (auto& c : body) c = static_cast<char>(rng());  // any byte, NUL included
    sent.push_back(body);
  }
  for (const auto& b : sent) {
    ASSERT_TRUE(client->send(b));
    ASSERT_TRUE(server->send(b));
  }
  ASSERT_TRUE(run_until(
      [&] { return at_server.size() == sent.size() && at_client.size() == sent.size(); }));
  EXPECT_EQ(at_server, sent);
  EXPECT_EQ(at_client, sent);
  EXPECT_EQ(client->frames_sent(), sent.size());
  EXPECT_EQ(server->frames_received(), sent.size());
  client->stop();
  server->stop();
}

TEST_F(SessionTest, BytesOneAtATimeArriveAsWholeFrames) {
  auto server = Session::create(std::move(*server_socket_));
  std::vector<std::string> got;
  server->start([&](std::string b) { got.push_back(std::move(b)); }, {});
  const std::vector<std::string> bodies = {"(inform :k 1)", std::string(300, 'a'), "z"};
  std::string stream;
  for (const auto& b : bodies) stream += frame_bytes(b);
  auto& raw = *client_socket_;
  for (std::size_t i = 0; i < stream.size(); ++i) {
    boost::asio::write(raw, boost::asio::buffer(&stream[i], 1));
    // Let the session read this single byte before the next one is written.
    io_.restart();
    io_.poll();
    const std::size_t expected_frames = [&] {
      std::size_t n = 0, end = 0;
      for (const auto& b : bodies) {
        end += 4 + b.size();
        if (end <= i + 1) ++n;
      }
      return n;
    }();
    if (got.size() < expected_frames) run_until([&] { return got.size() >= expected_frames; });
    ASSERT_LE(got.size(), expected_frames) << "a frame was delivered before its last byte";
  }
  ASSERT_TRUE(run_until([&] { return got.size() == bodies.size(); }));
  EXPECT_EQ(got, bodies);
  server->stop();
}

TEST_F(SessionTest, ReadTimeoutEndsAnIdleSession) {
  SessionOptions options;
  options.read_timeout = 60ms;
  auto server = Session::create(std::move(*server_socket_), options);
  std::optional<SessionEnd> end;
  const auto start = std::chrono::steady_clock::now();
  server->start([](std::string) {}, [&](const SessionEnd& e) { end = e; });
  ASSERT_TRUE(run_until([&] { return end.has_value(); }));
  const auto took = std::chrono::steady_clock::now() - start;
  EXPECT_EQ(end->ec, boost::system::errc::timed_out);
  EXPECT_THAT(end->what, HasSubstr("tcp://127.0.0.1:"));
  EXPECT_THAT(end->what, HasSubstr(": nothing received for 60 ms"));
  EXPECT_GE(took, 60ms);
  EXPECT_FALSE(server->is_open());
}

TEST_F(SessionTest, TrafficKeepsTheReadTimeoutAway) {
  SessionOptions options;
  options.read_timeout = 80ms;
  auto server = Session::create(std::move(*server_socket_), options);
  auto client = Session::create(std::move(*client_socket_));
  std::optional<SessionEnd> end;
  int got = 0;
  server->start([&](std::string) { ++got; }, [&](const SessionEnd& e) { end = e; });
  client->start([](std::string) {}, {});
  // A frame every 20 ms for 240 ms: three timeouts' worth, never idle 80 ms.
  for (int i = 0; i < 12; ++i) {
    client->send("tick");
    run_until([] { return false; }, 20ms);
  }
  EXPECT_FALSE(end.has_value()) << end->what;
  EXPECT_EQ(got, 12);
  ASSERT_TRUE(run_until([&] { return end.has_value(); }));
  EXPECT_EQ(end->ec, boost::system::errc::timed_out);
  client->stop();
}

TEST_F(SessionTest, OversizedHeaderEndsTheSessionBeforeItsBody) {
  auto server = Session::create(std::move(*server_socket_));
  std::optional<SessionEnd> end;
  int got = 0;
  server->start([&](std::string) { ++got; }, [&](const SessionEnd& e) { end = e; });
  // 65537 bytes announced: one over the maximum; no body follows.
  const std::string header{'\x00', '\x01', '\x00', '\x01'};
  boost::asio::write(*client_socket_, boost::asio::buffer(frame_bytes("ok")));
  ASSERT_TRUE(run_until([&] { return got == 1; }));
  boost::asio::write(*client_socket_, boost::asio::buffer(header));
  ASSERT_TRUE(run_until([&] { return end.has_value(); }));
  EXPECT_EQ(got, 1);
  EXPECT_EQ(end->ec, boost::system::errc::bad_message);
  EXPECT_THAT(end->what, HasSubstr(": bad frame: "));
}

TEST_F(SessionTest, FramesBeforeAnOversizedHeaderInTheSameChunkAreDelivered) {
  auto server = Session::create(std::move(*server_socket_));
  std::optional<SessionEnd> end;
  std::vector<std::string> got;
  server->start([&](std::string b) { got.push_back(std::move(b)); },
                [&](const SessionEnd& e) { end = e; });
  const std::string header{'\xff', '\xff', '\xff', '\xff'};
  boost::asio::write(*client_socket_,
                     boost::asio::buffer(frame_bytes("a") + frame_bytes("b") + header));
  ASSERT_TRUE(run_until([&] { return end.has_value(); }));
  EXPECT_EQ(got, (std::vector<std::string>{"a", "b"}));
  EXPECT_EQ(end->ec, boost::system::errc::bad_message);
  // The decoder names the header's byte offset: after two 5-byte frames.
  EXPECT_THAT(end->what,
              HasSubstr("bad frame: frame header at byte 10 announces 4294967295 bytes"));
}

TEST_F(SessionTest, PeerClosingInsideAFrameIsNamed) {
  auto server = Session::create(std::move(*server_socket_));
  std::optional<SessionEnd> end;
  server->start([](std::string) {}, [&](const SessionEnd& e) { end = e; });
  boost::asio::write(*client_socket_, boost::asio::buffer(frame_bytes("hello").substr(0, 6)));
  client_socket_->close();
  ASSERT_TRUE(run_until([&] { return end.has_value(); }));
  EXPECT_EQ(end->ec, boost::asio::error::eof);
  EXPECT_THAT(end->what, HasSubstr(": peer closed the connection inside a frame: "));
}

TEST_F(SessionTest, PeerCloseIsReported) {
  auto server = Session::create(std::move(*server_socket_));
  std::optional<SessionEnd> end;
  server->start([](std::string) {}, [&](const SessionEnd& e) { end = e; });
  client_socket_->close();
  ASSERT_TRUE(run_until([&] { return end.has_value(); }));
  EXPECT_EQ(end->ec, boost::asio::error::eof);
  EXPECT_THAT(end->what, HasSubstr(": peer closed the connection"));
}

TEST_F(SessionTest, CloseAfterSendDeliversTheLastFrameThenCloses) {
  auto server = Session::create(std::move(*server_socket_));
  auto client = Session::create(std::move(*client_socket_));
  std::vector<std::string> at_client;
  std::optional<SessionEnd> server_end, client_end;
  server->start([](std::string) {}, [&](const SessionEnd& e) { server_end = e; });
  client->start([&](std::string b) { at_client.push_back(std::move(b)); },
                [&](const SessionEnd& e) { client_end = e; });
  client->send("(subscribe)");
  client->send("(more input the server never reads)");
  server->send("one");
  server->close_after_send("(refuse piconet-full)");
  EXPECT_FALSE(server->send("too late"));
  ASSERT_TRUE(run_until([&] { return server_end && client_end; }));
  EXPECT_EQ(at_client, (std::vector<std::string>{"one", "(refuse piconet-full)"}));
  EXPECT_FALSE(server_end->ec);
  EXPECT_EQ(server_end->what, "closed after the last write");
  EXPECT_EQ(client_end->ec, boost::asio::error::eof);
}

TEST_F(SessionTest, StopFromAHandlerDeliversNothingMore) {
  auto server = Session::create(std::move(*server_socket_));
  int got = 0;
  bool ended = false;
  server->start(
      [&](std::string) {
        ++got;
        server->stop();
      },
      [&](const SessionEnd&) { ended = true; });
  boost::asio::write(*client_socket_,
                     boost::asio::buffer(frame_bytes("a") + frame_bytes("b") + frame_bytes("c")));
  run_until([&] { return got > 0; });
  run_until([] { return false; }, 50ms);
  EXPECT_EQ(got, 1);
  EXPECT_FALSE(ended);  // stop() calls no handler
  EXPECT_FALSE(server->send("x"));
  // Everything the session scheduled completes: nothing left in the context.
  io_.restart();
  io_.run_for(1s);
  EXPECT_TRUE(io_.stopped());
}

TEST_F(SessionTest, StopWithWritesInFlightIsClean) {
  auto server = Session::create(std::move(*server_socket_));
  server->start([](std::string) {}, {});
  for (int i = 0; i < 100; ++i) server->send(std::string(60000, 'q'));  // beyond socket buffers
  run_until([] { return false; }, 20ms);
  server->stop();
  server.reset();
  io_.restart();
  io_.run_for(1s);
  EXPECT_TRUE(io_.stopped());  // no handler left holding the session (ASan checks the leak)
}

TEST_F(SessionTest, BodyOverTheMaximumIsALocalError) {
  auto client = Session::create(std::move(*client_socket_));
  client->start([](std::string) {}, {});
  EXPECT_THROW(client->send(std::string(acl::kDefaultMaxFrameBytes + 1, 'x')), acl::FrameError);
  client->stop();
}

// A link layer that drops every second outgoing body and marks every
// incoming one; it records the frame sizes it is told.
class DropEverySecond : public LinkLayer {
 public:
  void on_send(std::string body, std::size_t frame_bytes, const Forward& forward) override {
    sent_bytes.push_back(frame_bytes);
    if (sent_++ % 2 == 0) forward(std::move(body));
  }
  void on_receive(std::string body, std::size_t frame_bytes, const Forward& forward) override {
    received_bytes.push_back(frame_bytes);
    forward("seen:" + body);
  }
  std::vector<std::size_t> sent_bytes, received_bytes;

 private:
  int sent_ = 0;
};

TEST_F(SessionTest, LinkLayerSitsBetweenTheApplicationAndTheFraming) {
  SessionOptions lossy;
  auto server_link = std::make_shared<DropEverySecond>();
  auto client_link = std::make_shared<DropEverySecond>();
  lossy.link = server_link;
  auto server = Session::create(std::move(*server_socket_), lossy);
  lossy.link = client_link;
  auto client = Session::create(std::move(*client_socket_), lossy);
  std::vector<std::string> at_server;
  server->start([&](std::string b) { at_server.push_back(std::move(b)); }, {});
  client->start([](std::string) {}, {});
  for (const char* b : {"0", "1", "2", "3", "4"}) client->send(b);
  ASSERT_TRUE(run_until([&] { return at_server.size() == 3; }));
  run_until([] { return false; }, 30ms);
  EXPECT_EQ(at_server, (std::vector<std::string>{"seen:0", "seen:2", "seen:4"}));
  // Bodies of one byte: 5 bytes on the stream each (the 4-byte header).
  EXPECT_EQ(client_link->sent_bytes, (std::vector<std::size_t>(5, 5)));
  EXPECT_EQ(server_link->received_bytes, (std::vector<std::size_t>(3, 5)));
  client->stop();
  server->stop();
}

TEST_F(SessionTest, ABodyOverTheMaximumIsALocalErrorAlsoThroughALinkLayer) {
  SessionOptions lossy;
  lossy.link = std::make_shared<DropEverySecond>();
  auto client = Session::create(std::move(*client_socket_), lossy);
  client->start([](std::string) {}, {});
  EXPECT_THROW(client->send(std::string(acl::kDefaultMaxFrameBytes + 1, 'x')), acl::FrameError);
  client->stop();
}

// The session knows only generic::stream_protocol: a Unix stream socket pair
// carries it as TCP and RFCOMM do (the protocol value is the only difference).
TEST(SessionProtocol, AnyStreamSocketCarriesFrames) {
  boost::asio::io_context io;
  int fds[2];
  ASSERT_EQ(::socketpair(AF_UNIX, SOCK_STREAM, 0, fds), 0);
  const Protocol unix_stream(AF_UNIX, 0);
  auto a = Session::create(Protocol::socket(io, unix_stream, fds[0]));
  auto b = Session::create(Protocol::socket(io, unix_stream, fds[1]));
  EXPECT_EQ(a->peer(), "(unknown peer)");
  std::vector<std::string> at_b;
  a->start([](std::string) {}, {});
  b->start([&](std::string m) { at_b.push_back(std::move(m)); }, {});
  a->send("(inform :k 0)");
  a->send("(inform :k 1)");
  while (at_b.size() < 2 && io.run_one_for(std::chrono::seconds(2)) > 0) {
  }
  EXPECT_EQ(at_b, (std::vector<std::string>{"(inform :k 0)", "(inform :k 1)"}));
  a->stop();
  b->stop();
}

}  // namespace
}  // namespace piconet::net
