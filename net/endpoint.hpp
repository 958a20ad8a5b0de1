#pragma once
// Endpoint URIs of the two transports (DESIGN.md section 5) and their socket
// addresses for asio::generic::stream_protocol.
//
//   tcp://HOST:PORT           HOST: IPv4 literal, [IPv6 literal] or hostname;
//                             PORT 0..65535 (0 when listening: the OS chooses)
//   rfcomm://BDADDR/CHANNEL   BDADDR XX:XX:XX:XX:XX:XX (hex, any case);
//                             CHANNEL 1..30
//   rfcomm://hciN/CHANNEL     listen (or connect from) the local adapter hciN
//   rfcomm://any/CHANNEL      listen on every local adapter (BDADDR_ANY)

#include <array>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include <boost/asio/generic/stream_protocol.hpp>

namespace piconet::net {

using Protocol = boost::asio::generic::stream_protocol;

/// A URI that does not parse. The message starts with the URI and names the
/// part that is wrong and the rule it breaks.
class EndpointError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

/// A run-time network failure (socket, bind, connect, adapter look-up). The
/// message names the endpoint and the cause.
class NetError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct TcpEndpoint {
  std::string host;  ///< IPv4 literal, IPv6 literal (without brackets) or hostname
  std::uint16_t port = 0;
  bool operator==(const TcpEndpoint&) const = default;
};

/// A Bluetooth device address in the order it is written (b[0] is the first
/// byte printed). BlueZ's bdaddr_t stores the bytes reversed.
struct BdAddr {
  std::array<std::uint8_t, 6> b{};
  bool operator==(const BdAddr&) const = default;
};

struct RfcommEndpoint {
  enum class Kind {
    kAddress,  ///< a device address (the peer when connecting)
    kAdapter,  ///< the local adapter hciN, resolved to its address at run time
    kAny,      ///< every local adapter (BDADDR_ANY)
  };
  Kind kind = Kind::kAddress;
  BdAddr address{};  ///< kAddress only
  int adapter = 0;   ///< kAdapter only: N of hciN
  std::uint8_t channel = 1;
  bool operator==(const RfcommEndpoint&) const = default;
};

inline constexpr int kMinRfcommChannel = 1;
inline constexpr int kMaxRfcommChannel = 30;

class Endpoint {
 public:
  /// Throws EndpointError naming the wrong part.
  static Endpoint parse(std::string_view uri);

  explicit Endpoint(TcpEndpoint tcp) : value_(std::move(tcp)) {}
  explicit Endpoint(RfcommEndpoint rfcomm) : value_(rfcomm) {}

  bool is_tcp() const { return std::holds_alternative<TcpEndpoint>(value_); }
  bool is_rfcomm() const { return std::holds_alternative<RfcommEndpoint>(value_); }
  const TcpEndpoint& tcp() const { return std::get<TcpEndpoint>(value_); }
  const RfcommEndpoint& rfcomm() const { return std::get<RfcommEndpoint>(value_); }

  /// Canonical form: parse(to_string()) == *this.
  std::string to_string() const;

  bool operator==(const Endpoint&) const = default;

 private:
  std::variant<TcpEndpoint, RfcommEndpoint> value_;
};

std::string to_string(const BdAddr& address);
/// Throws EndpointError("'text': Bluetooth address must be ...").
BdAddr parse_bdaddr(std::string_view text);

/// Socket addresses to try, in order. A TCP hostname is resolved (blocking
/// getaddrinfo); a literal is converted directly. `rfcomm://hciN/..` is
/// resolved to the adapter's address through the kernel (HCIGETDEVINFO).
/// Throws NetError naming the URI and the cause.
std::vector<Protocol::endpoint> to_socket_endpoints(const Endpoint& endpoint);

/// The URI of a socket address (a bound or peer address). Throws NetError for
/// an address family other than IPv4, IPv6 and Bluetooth.
Endpoint from_socket_endpoint(const Protocol::endpoint& address);

/// The address of local adapter hciN (Kind::kAddress). Throws NetError: no
/// Bluetooth sockets in this kernel, or no such adapter.
RfcommEndpoint resolve_adapter(int adapter, std::uint8_t channel);

/// The message for a socket that could not be opened: for AF_BLUETOOTH
/// without kernel support it says so plainly; otherwise "<uri>: <what>: <ec>".
std::string describe_socket_error(const Endpoint& endpoint, std::string_view what,
                                  const boost::system::error_code& ec);

}  // namespace piconet::net
