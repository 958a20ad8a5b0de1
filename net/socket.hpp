#pragma once
// Opening, connecting and accepting stream sockets for both transports, with
// errors that name the endpoint and the cause. Sessions take the sockets
// these produce (the server only accepts and hands sockets over).

#include <chrono>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include <boost/asio/any_io_executor.hpp>
#include <boost/asio/basic_socket_acceptor.hpp>
#include <boost/asio/steady_timer.hpp>

#include "net/endpoint.hpp"

namespace piconet::net {

/// Opens `socket` for `address`'s protocol. On a kernel without Bluetooth
/// sockets the NetError says so (see describe_socket_error).
void open_socket(Protocol::socket& socket, const Protocol::endpoint& address, const Endpoint& uri);

/// TCP_NODELAY for TCP (frames are small and latency matters); nothing for
/// RFCOMM.
void tune_socket(Protocol::socket& socket);

struct ConnectOptions {
  std::chrono::milliseconds timeout{5000};
  /// Bind to this local endpoint first (e.g. rfcomm://hci1/0 to choose the
  /// adapter). Empty = let the kernel choose.
  std::optional<Endpoint> local;
};

struct ConnectResult {
  boost::system::error_code ec;  ///< empty on success
  std::string error;             ///< "<uri>: connect failed: Connection refused", ...
  Protocol::socket socket;       ///< open and connected on success
};

/// Connects to `remote` (every resolved address in turn) within
/// options.timeout in total; the handler runs once on `executor`.
void async_connect(const boost::asio::any_io_executor& executor, const Endpoint& remote,
                   ConnectOptions options, std::function<void(ConnectResult)> handler);

/// Accepts connections on one endpoint and hands each socket over.
class Listener : public std::enable_shared_from_this<Listener> {
 public:
  using AcceptHandler = std::function<void(Protocol::socket)>;
  using ErrorHandler = std::function<void(const std::string&)>;

  /// Binds and listens; throws NetError (address in use, no Bluetooth, ...).
  static std::shared_ptr<Listener> open(const boost::asio::any_io_executor& executor,
                                        const Endpoint& where);

  /// The bound address: port 0 replaced by the port the OS chose.
  const Endpoint& local_endpoint() const { return bound_; }

  /// Accepts until stop(). A failed accept (e.g. out of descriptors) is
  /// reported to on_error and retried after a pause.
  void start(AcceptHandler on_accept, ErrorHandler on_error = {});
  void stop();

 private:
  Listener(const boost::asio::any_io_executor& executor, const Endpoint& where);
  void do_accept();

  boost::asio::basic_socket_acceptor<Protocol> acceptor_;
  boost::asio::steady_timer retry_timer_;
  Endpoint bound_;
  AcceptHandler on_accept_;
  ErrorHandler on_error_;
  bool stopped_ = false;
};

}  // namespace piconet::net
