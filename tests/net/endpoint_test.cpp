#include "net/endpoint.hpp"

#include <netdb.h>
#include <sys/socket.h>

#include <cstring>
#include <string>

#include <bluetooth/bluetooth.h>
#include <bluetooth/rfcomm.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "bluetooth_probe.hpp"

namespace piconet::net {
namespace {

using ::testing::HasSubstr;

std::string parse_error(const std::string& uri) {
  try {
    Endpoint::parse(uri);
  } catch (const EndpointError& e) {
    return e.what();
  }
  return "(parsed)";
}

TEST(EndpointParse, TcpIpv4) {
  const auto ep = Endpoint::parse("tcp://127.0.0.1:5555");
  ASSERT_TRUE(ep.is_tcp());
  EXPECT_EQ(ep.tcp().host, "127.0.0.1");
  EXPECT_EQ(ep.tcp().port, 5555);
}

TEST(EndpointParse, TcpPortBounds) {
  EXPECT_EQ(Endpoint::parse("tcp://0.0.0.0:0").tcp().port, 0);
  EXPECT_EQ(Endpoint::parse("tcp://0.0.0.0:65535").tcp().port, 65535);
}

TEST(EndpointParse, TcpIpv6InBrackets) {
  const auto ep = Endpoint::parse("tcp://[::1]:7");
  EXPECT_EQ(ep.tcp().host, "::1");
  EXPECT_EQ(ep.tcp().port, 7);
  EXPECT_EQ(ep.to_string(), "tcp://[::1]:7");
}

TEST(EndpointParse, TcpHostname) {
  const auto ep = Endpoint::parse("tcp://robot-2.lab.example:80");
  EXPECT_EQ(ep.tcp().host, "robot-2.lab.example");
  EXPECT_EQ(ep.tcp().port, 80);
}

TEST(EndpointParse, RfcommAddressAnyCase) {
  const auto ep = Endpoint::parse("rfcomm://00:1a:7D:dA:71:13/1");
  ASSERT_TRUE(ep.is_rfcomm());
  EXPECT_EQ(ep.rfcomm().kind, RfcommEndpoint::Kind::kAddress);
  const BdAddr expected{{0x00, 0x1A, 0x7D, 0xDA, 0x71, 0x13}};
  EXPECT_EQ(ep.rfcomm().address, expected);
  EXPECT_EQ(ep.rfcomm().channel, 1);
  EXPECT_EQ(ep.to_string(), "rfcomm://00:1A:7D:DA:71:13/1");
}

TEST(EndpointParse, RfcommListeningForms) {
  const auto hci = Endpoint::parse("rfcomm://hci3/30");
  EXPECT_EQ(hci.rfcomm().kind, RfcommEndpoint::Kind::kAdapter);
  EXPECT_EQ(hci.rfcomm().adapter, 3);
  EXPECT_EQ(hci.rfcomm().channel, 30);
  const auto any = Endpoint::parse("rfcomm://any/5");
  EXPECT_EQ(any.rfcomm().kind, RfcommEndpoint::Kind::kAny);
  EXPECT_EQ(any.rfcomm().channel, 5);
}

TEST(EndpointParse, ToStringRoundTrips) {
  for (const char* uri : {"tcp://127.0.0.1:0", "tcp://[fe80::1]:65535", "tcp://localhost:5555",
                          "rfcomm://00:1A:7D:DA:71:13/1", "rfcomm://hci0/7", "rfcomm://any/30"}) {
    const auto ep = Endpoint::parse(uri);
    EXPECT_EQ(ep.to_string(), uri);
    EXPECT_EQ(Endpoint::parse(ep.to_string()), ep) << uri;
  }
}

struct BadUri {
  const char* uri;
  const char* message;
};

class EndpointErrors : public ::testing::TestWithParam<BadUri> {};

TEST_P(EndpointErrors, NameTheWrongPart) {
  EXPECT_EQ(parse_error(GetParam().uri), GetParam().message);
}

INSTANTIATE_TEST_SUITE_P(
    All, EndpointErrors,
    ::testing::Values(
        BadUri{"", ": not an endpoint URI; expected tcp://HOST:PORT or rfcomm://BDADDR/CHANNEL"},
        BadUri{"127.0.0.1:5555",
               "127.0.0.1:5555: not an endpoint URI; expected tcp://HOST:PORT or "
               "rfcomm://BDADDR/CHANNEL"},
        BadUri{"udp://1.2.3.4:5", "udp://1.2.3.4:5: unknown scheme 'udp' (expected tcp or rfcomm)"},
        BadUri{"TCP://1.2.3.4:5", "TCP://1.2.3.4:5: unknown scheme 'TCP' (expected tcp or rfcomm)"},
        BadUri{"tcp://127.0.0.1", "tcp://127.0.0.1: missing ':PORT'"},
        BadUri{"tcp://:5555", "tcp://:5555: missing host before ':PORT'"},
        BadUri{"tcp://h:", "tcp://h:: port '' must be a number 0..65535"},
        BadUri{"tcp://h:65536", "tcp://h:65536: port '65536' must be a number 0..65535"},
        BadUri{"tcp://h:-1", "tcp://h:-1: port '-1' must be a number 0..65535"},
        BadUri{"tcp://h:80/x", "tcp://h:80/x: port '80/x' must be a number 0..65535"},
        BadUri{"tcp://h:99999999999",
               "tcp://h:99999999999: port '99999999999' must be a number 0..65535"},
        BadUri{"tcp://256.1.1.1:5", "tcp://256.1.1.1:5: IPv4 address '256.1.1.1' is not valid"},
        BadUri{"tcp://1.2.3:5", "tcp://1.2.3:5: IPv4 address '1.2.3' is not valid"},
        BadUri{"tcp://::1:5",
               "tcp://::1:5: IPv6 address '::1' must be in brackets, as in tcp://[::1]:5555"},
        BadUri{"tcp://[::1:5", "tcp://[::1:5: '[' of an IPv6 address without closing ']'"},
        BadUri{"tcp://[::g]:5", "tcp://[::g]:5: IPv6 address '::g' is not valid"},
        BadUri{"tcp://[]:5", "tcp://[]:5: IPv6 address '' is not valid"},
        BadUri{"tcp://[::1]5", "tcp://[::1]5: missing ':PORT' after ']'"},
        BadUri{"tcp://a_b:5",
               "tcp://a_b:5: host 'a_b' is not a valid hostname (labels of letters, digits and "
               "'-', separated by '.')"},
        BadUri{"tcp://-a:5",
               "tcp://-a:5: host '-a' is not a valid hostname (labels of letters, digits and "
               "'-', separated by '.')"},
        BadUri{"tcp://a..b:5",
               "tcp://a..b:5: host 'a..b' is not a valid hostname (labels of letters, digits and "
               "'-', separated by '.')"},
        BadUri{"rfcomm://00:1A:7D:DA:71:13", "rfcomm://00:1A:7D:DA:71:13: missing '/CHANNEL'"},
        BadUri{"rfcomm:///1",
               "rfcomm:///1: missing Bluetooth address (XX:XX:XX:XX:XX:XX, hciN or any) before "
               "'/CHANNEL'"},
        BadUri{"rfcomm://00:1A:7D:DA:71/1",
               "rfcomm://00:1A:7D:DA:71/1: Bluetooth address '00:1A:7D:DA:71' must be six hex "
               "bytes XX:XX:XX:XX:XX:XX"},
        BadUri{"rfcomm://00:1A:7D:DA:71:1G/1",
               "rfcomm://00:1A:7D:DA:71:1G/1: Bluetooth address '00:1A:7D:DA:71:1G' must be six "
               "hex bytes XX:XX:XX:XX:XX:XX"},
        BadUri{"rfcomm://00-1A-7D-DA-71-13/1",
               "rfcomm://00-1A-7D-DA-71-13/1: Bluetooth address '00-1A-7D-DA-71-13' must be six "
               "hex bytes XX:XX:XX:XX:XX:XX"},
        BadUri{"rfcomm://hci/1", "rfcomm://hci/1: adapter 'hci' must be hciN with N a number"},
        BadUri{"rfcomm://hcix/1", "rfcomm://hcix/1: adapter 'hcix' must be hciN with N a number"},
        BadUri{"rfcomm://any/0", "rfcomm://any/0: channel '0' must be a number 1..30"},
        BadUri{"rfcomm://any/31", "rfcomm://any/31: channel '31' must be a number 1..30"},
        BadUri{"rfcomm://any/", "rfcomm://any/: channel '' must be a number 1..30"},
        BadUri{"rfcomm://any/1/2", "rfcomm://any/1/2: channel '1/2' must be a number 1..30"}));

TEST(BdAddr, ParseAndPrint) {
  const auto a = parse_bdaddr("ff:00:10:a0:0B:c1");
  EXPECT_EQ(a.b[0], 0xFF);
  EXPECT_EQ(a.b[3], 0xA0);
  EXPECT_EQ(a.b[5], 0xC1);
  EXPECT_EQ(to_string(a), "FF:00:10:A0:0B:C1");
}

// sockaddr_rc is checked against BlueZ's own str2ba convention: bdaddr_t holds
// the bytes in reverse of the printed order (b[0] is the last printed byte).
TEST(SocketAddress, RfcommGivesSockaddrRc) {
  const auto addresses = to_socket_endpoints(Endpoint::parse("rfcomm://00:1A:7D:DA:71:13/12"));
  ASSERT_EQ(addresses.size(), 1u);
  const auto& a = addresses.front();
  EXPECT_EQ(a.protocol().family(), AF_BLUETOOTH);
  EXPECT_EQ(a.protocol().protocol(), BTPROTO_RFCOMM);
  ASSERT_EQ(a.size(), sizeof(sockaddr_rc));
  sockaddr_rc rc;
  std::memcpy(&rc, a.data(), sizeof rc);
  EXPECT_EQ(rc.rc_family, AF_BLUETOOTH);
  EXPECT_EQ(rc.rc_channel, 12);
  const std::uint8_t reversed[6] = {0x13, 0x71, 0xDA, 0x7D, 0x1A, 0x00};
  EXPECT_EQ(std::memcmp(rc.rc_bdaddr.b, reversed, 6), 0);
  EXPECT_EQ(from_socket_endpoint(a), Endpoint::parse("rfcomm://00:1A:7D:DA:71:13/12"));
}

TEST(SocketAddress, RfcommAnyIsBdaddrAny) {
  const auto a = to_socket_endpoints(Endpoint::parse("rfcomm://any/3")).front();
  sockaddr_rc rc;
  std::memcpy(&rc, a.data(), sizeof rc);
  const std::uint8_t zero[6] = {};
  EXPECT_EQ(std::memcmp(rc.rc_bdaddr.b, zero, 6), 0);
  EXPECT_EQ(rc.rc_channel, 3);
  EXPECT_EQ(from_socket_endpoint(a).to_string(), "rfcomm://any/3");
}

TEST(SocketAddress, TcpLiteralsRoundTrip) {
  for (const char* uri : {"tcp://127.0.0.1:5555", "tcp://[::1]:80"}) {
    const auto addresses = to_socket_endpoints(Endpoint::parse(uri));
    ASSERT_EQ(addresses.size(), 1u);
    EXPECT_EQ(from_socket_endpoint(addresses.front()).to_string(), uri);
  }
  EXPECT_EQ(to_socket_endpoints(Endpoint::parse("tcp://127.0.0.1:1")).front().protocol().family(),
            AF_INET);
  EXPECT_EQ(to_socket_endpoints(Endpoint::parse("tcp://[::1]:1")).front().protocol().family(),
            AF_INET6);
}

TEST(SocketAddress, LocalhostResolves) {
  addrinfo hints{};
  hints.ai_socktype = SOCK_STREAM;
  addrinfo* found = nullptr;
  if (getaddrinfo("localhost", "4000", &hints, &found) != 0) {
    GTEST_SKIP() << "this system does not resolve 'localhost' (no /etc/hosts entry)";
  }
  freeaddrinfo(found);
  const auto addresses = to_socket_endpoints(Endpoint::parse("tcp://localhost:4000"));
  ASSERT_FALSE(addresses.empty());
  for (const auto& a : addresses) EXPECT_EQ(from_socket_endpoint(a).tcp().port, 4000);
}

TEST(SocketAddress, UnresolvableHostSaysSo) {
  try {
    to_socket_endpoints(Endpoint::parse("tcp://no-such-host.invalid:1"));
    FAIL() << "resolved";
  } catch (const NetError& e) {
    EXPECT_THAT(e.what(), HasSubstr("tcp://no-such-host.invalid:1: cannot resolve host "
                                    "'no-such-host.invalid'"));
  }
}

using test::kernel_has_bluetooth;

TEST(SocketAddress, AdapterLookupWithoutBluetoothIsClear) {
  if (kernel_has_bluetooth()) GTEST_SKIP() << "this kernel has Bluetooth sockets";
  try {
    to_socket_endpoints(Endpoint::parse("rfcomm://hci0/1"));
    FAIL() << "resolved hci0";
  } catch (const NetError& e) {
    EXPECT_EQ(std::string(e.what()),
              "rfcomm://hci0/1: Bluetooth sockets are not supported by this kernel (AF_BLUETOOTH: "
              "Address family not supported by protocol); RFCOMM needs a kernel with the "
              "bluetooth and rfcomm modules");
  }
}

}  // namespace
}  // namespace piconet::net
