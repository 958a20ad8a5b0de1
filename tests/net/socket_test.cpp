#include "net/socket.hpp"

#include <sys/socket.h>
#include <unistd.h>

#include <optional>
#include <string>

#include <bluetooth/bluetooth.h>
#include <bluetooth/rfcomm.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>

#include "bluetooth_probe.hpp"

namespace piconet::net {
namespace {

using ::testing::HasSubstr;
using namespace std::chrono_literals;

using test::kernel_has_bluetooth;

const char* const kNoBluetooth =
    ": Bluetooth sockets are not supported by this kernel (AF_BLUETOOTH: Address family not "
    "supported by protocol); RFCOMM needs a kernel with the bluetooth and rfcomm modules";

ConnectResult connect_now(boost::asio::io_context& io, const std::string& uri,
                          std::chrono::milliseconds timeout = 2000ms) {
  std::optional<ConnectResult> result;
  async_connect(io.get_executor(), Endpoint::parse(uri), ConnectOptions{timeout, std::nullopt},
                [&](ConnectResult r) { result = std::move(r); });
  io.restart();
  while (!result && io.run_one_for(5s) > 0) {
  }
  EXPECT_TRUE(result.has_value());
  return result ? std::move(*result) : ConnectResult{{}, "no result", Protocol::socket(io)};
}

TEST(Listener, PortZeroReportsTheChosenPort) {
  boost::asio::io_context io;
  const auto listener = Listener::open(io.get_executor(), Endpoint::parse("tcp://127.0.0.1:0"));
  const auto& bound = listener->local_endpoint();
  ASSERT_TRUE(bound.is_tcp());
  EXPECT_EQ(bound.tcp().host, "127.0.0.1");
  EXPECT_NE(bound.tcp().port, 0);

  // The reported address is the one that accepts.
  std::optional<Protocol::socket> accepted;
  listener->start([&](Protocol::socket s) { accepted.emplace(std::move(s)); });
  const auto result = connect_now(io, bound.to_string());
  EXPECT_FALSE(result.ec) << result.error;
  while (!accepted && io.run_one_for(2s) > 0) {
  }
  ASSERT_TRUE(accepted);
  // Both ends send small frames at once (no Nagle delay).
  boost::asio::ip::tcp::no_delay accepted_nodelay, connected_nodelay;
  accepted->get_option(accepted_nodelay);
  result.socket.get_option(connected_nodelay);
  EXPECT_TRUE(accepted_nodelay.value());
  EXPECT_TRUE(connected_nodelay.value());
  listener->stop();
}

TEST(Listener, AddressInUseIsNamed) {
  boost::asio::io_context io;
  const auto first = Listener::open(io.get_executor(), Endpoint::parse("tcp://127.0.0.1:0"));
  const auto uri = first->local_endpoint().to_string();
  try {
    Listener::open(io.get_executor(), Endpoint::parse(uri));
    FAIL() << "bound twice";
  } catch (const NetError& e) {
    EXPECT_EQ(std::string(e.what()), uri + ": cannot bind: Address already in use");
  }
}

TEST(Connect, RefusedIsNamed) {
  boost::asio::io_context io;
  std::string uri;
  {
    const auto listener = Listener::open(io.get_executor(), Endpoint::parse("tcp://127.0.0.1:0"));
    uri = listener->local_endpoint().to_string();
    listener->stop();
  }
  const auto result = connect_now(io, uri);
  EXPECT_EQ(result.ec, boost::asio::error::connection_refused);
  EXPECT_EQ(result.error, uri + ": connect failed: Connection refused");
  EXPECT_FALSE(result.socket.is_open());
}

TEST(Connect, TimesOutWhenTheBacklogIsFull) {
  namespace ip = boost::asio::ip;
  boost::asio::io_context io;
  // A listener with backlog 0 that never accepts: Linux completes one
  // handshake, then drops further SYNs, so the next connect hangs.
  ip::tcp::acceptor acceptor(io, ip::tcp::endpoint(ip::make_address("127.0.0.1"), 0), true);
  acceptor.listen(0);
  const auto port = acceptor.local_endpoint().port();
  ip::tcp::socket filler(io);
  filler.connect(acceptor.local_endpoint());
  const std::string uri = "tcp://127.0.0.1:" + std::to_string(port);
  const auto start = std::chrono::steady_clock::now();
  const auto result = connect_now(io, uri, 150ms);
  const auto took = std::chrono::steady_clock::now() - start;
  if (!result.ec) GTEST_SKIP() << "the kernel accepted past the backlog";
  EXPECT_EQ(result.ec, boost::asio::error::timed_out);
  EXPECT_EQ(result.error, uri + ": connect timed out after 150 ms");
  EXPECT_GE(took, 150ms);
  EXPECT_LT(took, 2s);
}

TEST(Connect, UnresolvableHostIsNamed) {
  boost::asio::io_context io;
  const auto result = connect_now(io, "tcp://no-such-host.invalid:1");
  EXPECT_TRUE(result.ec);
  EXPECT_THAT(result.error, HasSubstr("tcp://no-such-host.invalid:1: cannot resolve host"));
}

TEST(Connect, RfcommNeedsAPeerAddress) {
  boost::asio::io_context io;
  const auto result = connect_now(io, "rfcomm://any/1");
  EXPECT_EQ(result.error,
            "rfcomm://any/1: a connection needs the peer's Bluetooth address, not a local adapter");
}

TEST(Rfcomm, ConnectWithoutKernelSupportSaysSo) {
  if (kernel_has_bluetooth()) GTEST_SKIP() << "this kernel has Bluetooth sockets";
  boost::asio::io_context io;
  const auto result = connect_now(io, "rfcomm://00:1A:7D:DA:71:13/1");
  EXPECT_EQ(result.ec, boost::asio::error::address_family_not_supported);
  EXPECT_EQ(result.error, std::string("rfcomm://00:1A:7D:DA:71:13/1") + kNoBluetooth);
}

TEST(Rfcomm, ListenWithoutKernelSupportSaysSo) {
  if (kernel_has_bluetooth()) GTEST_SKIP() << "this kernel has Bluetooth sockets";
  boost::asio::io_context io;
  try {
    Listener::open(io.get_executor(), Endpoint::parse("rfcomm://any/1"));
    FAIL() << "listened";
  } catch (const NetError& e) {
    EXPECT_EQ(std::string(e.what()), std::string("rfcomm://any/1") + kNoBluetooth);
  }
}

TEST(Rfcomm, OpenSocketWithoutKernelSupportSaysSo) {
  if (kernel_has_bluetooth()) GTEST_SKIP() << "this kernel has Bluetooth sockets";
  boost::asio::io_context io;
  const auto uri = Endpoint::parse("rfcomm://00:1A:7D:DA:71:13/2");
  Protocol::socket socket(io);
  try {
    open_socket(socket, to_socket_endpoints(uri).front(), uri);
    FAIL() << "opened";
  } catch (const NetError& e) {
    EXPECT_EQ(std::string(e.what()), std::string("rfcomm://00:1A:7D:DA:71:13/2") + kNoBluetooth);
  }
}

}  // namespace
}  // namespace piconet::net
