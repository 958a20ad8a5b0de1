// Bounded resources (issue 12): the per-session send queue, the cap on
// unjoined connections, rate-limited log lines.
#include <optional>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <boost/asio/io_context.hpp>

#include "net/hub.hpp"
#include "net/log_limit.hpp"
#include "net/session.hpp"
#include "net/socket.hpp"

namespace piconet::net {
namespace {

using ::testing::HasSubstr;
using namespace std::chrono_literals;

template <class Predicate>
bool run_until(boost::asio::io_context& io, Predicate done,
               std::chrono::milliseconds limit = 5000ms) {
  const auto deadline = std::chrono::steady_clock::now() + limit;
  io.restart();
  while (!done() && std::chrono::steady_clock::now() < deadline) io.run_one_until(deadline);
  return done();
}

TEST(LogLimit, WritesTheFirstLineThenOneAnIntervalWithTheCount) {
  LogLimit limit(std::chrono::seconds(1));
  const auto t0 = LogLimit::Clock::time_point{} + std::chrono::hours(1);
  ASSERT_TRUE(limit.allow(t0));
  EXPECT_EQ(*limit.allow(t0 + 2s), 0u);  // a line after a quiet second: no count
  for (int i = 0; i < 999; ++i) EXPECT_FALSE(limit.allow(t0 + 2s + std::chrono::milliseconds(i)));
  const auto said = limit.allow(t0 + 3s);
  ASSERT_TRUE(said);
  EXPECT_EQ(*said, 999u);
  EXPECT_EQ(LogLimit::suffix(*said), " (999 more like it left out)");
  EXPECT_EQ(LogLimit::suffix(0), "");
}

TEST(SessionBounds, APeerThatDoesNotReadIsDroppedAtTheQueueBound) {
  boost::asio::io_context io;
  auto listener = Listener::open(io.get_executor(), Endpoint::parse("tcp://127.0.0.1:0"));
  std::optional<Protocol::socket> accepted;
  listener->start([&](Protocol::socket s) { accepted.emplace(std::move(s)); });
  std::optional<ConnectResult> connected;
  async_connect(io.get_executor(), listener->local_endpoint(), {},
                [&](ConnectResult r) { connected = std::move(r); });
  ASSERT_TRUE(run_until(io, [&] { return accepted && connected; }));
  SessionOptions options;
  options.max_queued_bytes = 256 * 1024;
  auto session = Session::create(std::move(*accepted), options);
  std::optional<SessionEnd> ended;
  session->start([](std::string) {}, [&](const SessionEnd& e) { ended = e; });
  // The client never reads: the kernel's buffers fill, then the queue.
  const std::string body(16 * 1024, 'x');
  std::size_t sent = 0;
  while (session->send(body) && sent < 100000) ++sent;
  EXPECT_FALSE(session->send(body));
  ASSERT_TRUE(run_until(io, [&] { return ended.has_value(); }));
  EXPECT_THAT(ended->what, HasSubstr("send queue over 262144 bytes: the peer does not read"));
  EXPECT_LT(sent, 100000u);
}

TEST(HubBounds, ConnectionsOverTheUnjoinedCapAreClosedAtOnce) {
  boost::asio::io_context io;
  HubOptions options;
  options.max_unjoined = 2;
  Hub hub(io.get_executor(), Endpoint::parse("tcp://127.0.0.1:0"), options);
  std::size_t connects = 0;
  hub.start({.on_connect = [&](const Peer&) { ++connects; }, .on_frame = {}, .on_disconnect = {}});
  std::vector<Protocol::socket> clients;
  for (int i = 0; i < 3; ++i) {
    std::optional<ConnectResult> r;
    async_connect(io.get_executor(), hub.local_endpoint(), {},
                  [&](ConnectResult c) { r = std::move(c); });
    ASSERT_TRUE(run_until(io, [&] { return r.has_value(); }));
    ASSERT_FALSE(r->ec) << r->error;
    clients.push_back(std::move(r->socket));
    run_until(io, [&] { return hub.connected() + hub.refused_unjoined() == clients.size(); });
  }
  EXPECT_EQ(hub.connected(), 2u);
  EXPECT_EQ(connects, 2u);
  EXPECT_EQ(hub.refused_unjoined(), 1u);
  // The third is closed: its read ends at once.
  char byte = 0;
  boost::system::error_code ec;
  clients[2].read_some(boost::asio::buffer(&byte, 1), ec);
  EXPECT_TRUE(ec == boost::asio::error::eof || ec == boost::asio::error::connection_reset)
      << ec.message();
}

}  // namespace
}  // namespace piconet::net
