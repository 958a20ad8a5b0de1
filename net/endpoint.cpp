#include "net/endpoint.hpp"

#include <sys/ioctl.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <cstring>

#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/address.hpp>
#include <boost/asio/ip/tcp.hpp>

// BlueZ headers only (libbluetooth-dev): sockaddr_rc, bdaddr_t, hci_dev_info.
// We do not link libbluetooth: parsing and printing addresses is done here
// (the errors must name the wrong part) and the adapter look-up is one ioctl.
#include <bluetooth/bluetooth.h>
#include <bluetooth/hci.h>
#include <bluetooth/rfcomm.h>

namespace piconet::net {
namespace {

constexpr std::string_view kTcpScheme = "tcp://";
constexpr std::string_view kRfcommScheme = "rfcomm://";

[[noreturn]] void bad(std::string_view uri, const std::string& what) {
  throw EndpointError(std::string(uri) + ": " + what);
}

std::string in_quotes(std::string_view s) { return "'" + std::string(s) + "'"; }

bool parse_uint(std::string_view text, unsigned long max, unsigned long& out) {
  if (text.empty() || text.size() > 10) return false;
  for (char c : text)
    if (c < '0' || c > '9') return false;
  auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), out);
  return ec == std::errc() && ptr == text.data() + text.size() && out <= max;
}

int hex_digit(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

bool valid_hostname(std::string_view host) {
  // RFC 1123: labels of 1..63 letters, digits and '-', not starting or ending
  // with '-'; at most 253 characters.
  if (host.empty() || host.size() > 253) return false;
  std::size_t label = 0;
  char prev = '.';
  for (char c : host) {
    if (c == '.') {
      if (label == 0 || prev == '-') return false;
      label = 0;
    } else {
      const bool ok =
          (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '-';
      if (!ok || (label == 0 && c == '-') || ++label > 63) return false;
    }
    prev = c;
  }
  return prev != '-';
}

bool looks_like_ipv4(std::string_view host) {
  for (char c : host)
    if (!((c >= '0' && c <= '9') || c == '.')) return false;
  return true;
}

Endpoint parse_tcp(std::string_view uri, std::string_view rest) {
  std::string host;
  std::string_view port_text;
  if (!rest.empty() && rest.front() == '[') {
    const auto close = rest.find(']');
    if (close == std::string_view::npos) bad(uri, "'[' of an IPv6 address without closing ']'");
    host = std::string(rest.substr(1, close - 1));
    boost::system::error_code ec;
    boost::asio::ip::make_address_v6(host, ec);
    if (host.empty() || ec) bad(uri, "IPv6 address " + in_quotes(host) + " is not valid");
    const auto after = rest.substr(close + 1);
    if (after.empty() || after.front() != ':') bad(uri, "missing ':PORT' after ']'");
    port_text = after.substr(1);
  } else {
    const auto colon = rest.rfind(':');
    if (colon == std::string_view::npos) bad(uri, "missing ':PORT'");
    host = std::string(rest.substr(0, colon));
    port_text = rest.substr(colon + 1);
    if (host.empty()) bad(uri, "missing host before ':PORT'");
    if (host.find(':') != std::string::npos)
      bad(uri, "IPv6 address " + in_quotes(host) + " must be in brackets, as in tcp://[::1]:5555");
    if (looks_like_ipv4(host)) {
      boost::system::error_code ec;
      boost::asio::ip::make_address_v4(host, ec);
      if (ec) bad(uri, "IPv4 address " + in_quotes(host) + " is not valid");
    } else if (!valid_hostname(host)) {
      bad(uri,
          "host " + in_quotes(host) +
              " is not a valid hostname (labels of letters, digits and '-', separated by '.')");
    }
  }
  unsigned long port = 0;
  if (!parse_uint(port_text, 65535, port))
    bad(uri, "port " + in_quotes(port_text) + " must be a number 0..65535");
  return Endpoint(TcpEndpoint{std::move(host), static_cast<std::uint16_t>(port)});
}

Endpoint parse_rfcomm(std::string_view uri, std::string_view rest) {
  const auto slash = rest.find('/');
  if (slash == std::string_view::npos) bad(uri, "missing '/CHANNEL'");
  const auto device = rest.substr(0, slash);
  const auto channel_text = rest.substr(slash + 1);
  RfcommEndpoint ep;
  if (device.empty()) {
    bad(uri, "missing Bluetooth address (XX:XX:XX:XX:XX:XX, hciN or any) before '/CHANNEL'");
  } else if (device == "any") {
    ep.kind = RfcommEndpoint::Kind::kAny;
  } else if (device.substr(0, 3) == "hci") {
    unsigned long n = 0;
    if (!parse_uint(device.substr(3), 65535, n))
      bad(uri, "adapter " + in_quotes(device) + " must be hciN with N a number");
    ep.kind = RfcommEndpoint::Kind::kAdapter;
    ep.adapter = static_cast<int>(n);
  } else {
    try {
      ep.address = parse_bdaddr(device);
    } catch (const EndpointError& e) {
      bad(uri, e.what());
    }
  }
  unsigned long channel = 0;
  if (!parse_uint(channel_text, kMaxRfcommChannel, channel) || channel < kMinRfcommChannel)
    bad(uri, "channel " + in_quotes(channel_text) + " must be a number 1..30");
  ep.channel = static_cast<std::uint8_t>(channel);
  return Endpoint(ep);
}

bool is_v6_literal(const std::string& host) {
  boost::system::error_code ec;
  boost::asio::ip::make_address_v6(host, ec);
  return !ec;
}

Protocol::endpoint rfcomm_socket_endpoint(const BdAddr& address, std::uint8_t channel) {
  sockaddr_rc rc{};
  rc.rc_family = AF_BLUETOOTH;
  for (std::size_t i = 0; i < 6; ++i) rc.rc_bdaddr.b[i] = address.b[5 - i];  // bdaddr_t is reversed
  rc.rc_channel = channel;
  return Protocol::endpoint(&rc, sizeof rc, BTPROTO_RFCOMM);
}

}  // namespace

BdAddr parse_bdaddr(std::string_view text) {
  BdAddr out;
  const auto fail = [&]() -> BdAddr {
    throw EndpointError("Bluetooth address " + in_quotes(text) +
                        " must be six hex bytes XX:XX:XX:XX:XX:XX");
  };
  if (text.size() != 17) return fail();
  for (std::size_t i = 0; i < 6; ++i) {
    const int hi = hex_digit(text[3 * i]);
    const int lo = hex_digit(text[3 * i + 1]);
    if (hi < 0 || lo < 0 || (i < 5 && text[3 * i + 2] != ':')) return fail();
    out.b[i] = static_cast<std::uint8_t>(hi * 16 + lo);
  }
  return out;
}

std::string to_string(const BdAddr& address) {
  static constexpr char kHex[] = "0123456789ABCDEF";
  std::string s;
  for (std::size_t i = 0; i < 6; ++i) {
    if (i) s.push_back(':');
    s.push_back(kHex[address.b[i] >> 4]);
    s.push_back(kHex[address.b[i] & 0xf]);
  }
  return s;
}

Endpoint Endpoint::parse(std::string_view uri) {
  if (uri.substr(0, kTcpScheme.size()) == kTcpScheme)
    return parse_tcp(uri, uri.substr(kTcpScheme.size()));
  if (uri.substr(0, kRfcommScheme.size()) == kRfcommScheme)
    return parse_rfcomm(uri, uri.substr(kRfcommScheme.size()));
  const auto sep = uri.find("://");
  if (sep == std::string_view::npos)
    bad(uri, "not an endpoint URI; expected tcp://HOST:PORT or rfcomm://BDADDR/CHANNEL");
  bad(uri, "unknown scheme " + in_quotes(uri.substr(0, sep)) + " (expected tcp or rfcomm)");
}

std::string Endpoint::to_string() const {
  if (is_tcp()) {
    const auto& t = tcp();
    const bool v6 = t.host.find(':') != std::string::npos;
    return std::string(kTcpScheme) + (v6 ? "[" + t.host + "]" : t.host) + ":" +
           std::to_string(t.port);
  }
  const auto& r = rfcomm();
  std::string device;
  switch (r.kind) {
    case RfcommEndpoint::Kind::kAddress:
      device = net::to_string(r.address);
      break;
    case RfcommEndpoint::Kind::kAdapter:
      device = "hci" + std::to_string(r.adapter);
      break;
    case RfcommEndpoint::Kind::kAny:
      device = "any";
      break;
  }
  return std::string(kRfcommScheme) + device + "/" + std::to_string(r.channel);
}

std::string describe_socket_error(const Endpoint& endpoint, std::string_view what,
                                  const boost::system::error_code& ec) {
  if (endpoint.is_rfcomm() && ec == boost::system::errc::address_family_not_supported) {
    return endpoint.to_string() +
           ": Bluetooth sockets are not supported by this kernel (AF_BLUETOOTH: " + ec.message() +
           "); RFCOMM needs a kernel with the bluetooth and rfcomm modules";
  }
  return endpoint.to_string() + ": " + std::string(what) + ": " + ec.message();
}

RfcommEndpoint resolve_adapter(int adapter, std::uint8_t channel) {
  const Endpoint uri(RfcommEndpoint{RfcommEndpoint::Kind::kAdapter, {}, adapter, channel});
  const int fd = ::socket(AF_BLUETOOTH, SOCK_RAW | SOCK_CLOEXEC, BTPROTO_HCI);
  if (fd < 0) {
    const boost::system::error_code ec(errno, boost::system::system_category());
    throw NetError(describe_socket_error(uri, "HCI socket", ec));
  }
  hci_dev_info info{};
  info.dev_id = static_cast<std::uint16_t>(adapter);
  const int rc = ::ioctl(fd, HCIGETDEVINFO, &info);
  const int err = errno;
  ::close(fd);
  if (rc < 0) {
    throw NetError(uri.to_string() + ": no Bluetooth adapter hci" + std::to_string(adapter) + " (" +
                   std::strerror(err) + ")");
  }
  RfcommEndpoint out;
  out.kind = RfcommEndpoint::Kind::kAddress;
  for (std::size_t i = 0; i < 6; ++i) out.address.b[i] = info.bdaddr.b[5 - i];
  out.channel = channel;
  return out;
}

std::vector<Protocol::endpoint> to_socket_endpoints(const Endpoint& endpoint) {
  namespace ip = boost::asio::ip;
  if (endpoint.is_rfcomm()) {
    const auto& r = endpoint.rfcomm();
    switch (r.kind) {
      case RfcommEndpoint::Kind::kAddress:
        return {rfcomm_socket_endpoint(r.address, r.channel)};
      case RfcommEndpoint::Kind::kAny:
        return {rfcomm_socket_endpoint(BdAddr{}, r.channel)};
      case RfcommEndpoint::Kind::kAdapter:
        return {rfcomm_socket_endpoint(resolve_adapter(r.adapter, r.channel).address, r.channel)};
    }
  }
  const auto& t = endpoint.tcp();
  boost::system::error_code ec;
  if (looks_like_ipv4(t.host) || is_v6_literal(t.host)) {
    const auto address = ip::make_address(t.host, ec);
    if (ec) throw NetError(endpoint.to_string() + ": " + ec.message());
    return {Protocol::endpoint(ip::tcp::endpoint(address, t.port))};
  }
  boost::asio::io_context io;
  ip::tcp::resolver resolver(io);
  const auto results =
      resolver.resolve(t.host, std::to_string(t.port), ip::tcp::resolver::numeric_service, ec);
  if (ec || results.empty())
    throw NetError(endpoint.to_string() + ": cannot resolve host '" + t.host +
                   "': " + (ec ? ec.message() : std::string("no address")));
  std::vector<Protocol::endpoint> out;
  for (const auto& entry : results) out.emplace_back(entry.endpoint());
  return out;
}

Endpoint from_socket_endpoint(const Protocol::endpoint& address) {
  namespace ip = boost::asio::ip;
  const int family = address.protocol().family();
  if (family == AF_INET || family == AF_INET6) {
    ip::tcp::endpoint tcp;
    if (address.size() > tcp.capacity())
      throw NetError("socket address of " + std::to_string(address.size()) + " bytes is too long");
    std::memcpy(tcp.data(), address.data(), address.size());
    tcp.resize(address.size());
    return Endpoint(TcpEndpoint{tcp.address().to_string(), tcp.port()});
  }
  if (family == AF_BLUETOOTH) {
    sockaddr_rc rc{};
    std::memcpy(&rc, address.data(), std::min<std::size_t>(address.size(), sizeof rc));
    RfcommEndpoint r;
    for (std::size_t i = 0; i < 6; ++i) r.address.b[i] = rc.rc_bdaddr.b[5 - i];
    r.channel = rc.rc_channel;
    if (r.address == BdAddr{}) r.kind = RfcommEndpoint::Kind::kAny;
    return Endpoint(r);
  }
  throw NetError("socket address family " + std::to_string(family) +
                 " is neither IP nor Bluetooth");
}

}  // namespace piconet::net
