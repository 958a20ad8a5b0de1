#include "net/socket.hpp"

#include <netinet/in.h>
#include <netinet/tcp.h>
#include <sys/socket.h>

#include <utility>
#include <vector>

#include <boost/asio/error.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/post.hpp>
#include <boost/asio/socket_base.hpp>

namespace piconet::net {

void open_socket(Protocol::socket& socket, const Protocol::endpoint& address, const Endpoint& uri) {
  boost::system::error_code ec;
  socket.open(address.protocol(), ec);
  if (ec) throw NetError(describe_socket_error(uri, "cannot open socket", ec));
}

void tune_socket(Protocol::socket& socket) {
  boost::system::error_code ec;
  const auto family = socket.local_endpoint(ec).protocol().family();
  if (!ec && (family == AF_INET || family == AF_INET6))
    socket.set_option(boost::asio::ip::tcp::no_delay(true), ec);  // best effort
}

// --- connect ------------------------------------------------------------------

namespace {

/// Gives a connected socket a fresh reactor registration. Asio adds EPOLLOUT
/// to a socket's epoll events for async_connect and never removes it, so
/// every ACK from the peer would wake the process for nothing (one extra
/// epoll_wait and context switch per lockstep step, seen with strace -c).
/// The descriptor is kept; on any error the socket is left as it was.
void reregister(Protocol::socket& socket) {
  boost::system::error_code ec;
  const auto protocol = socket.local_endpoint(ec).protocol();
  if (ec) return;
  Protocol::socket fresh(socket.get_executor());
  const auto fd = socket.release(ec);
  if (ec) return;
  fresh.assign(protocol, fd, ec);
  if (ec) {
    socket.assign(protocol, fd, ec);
    return;
  }
  socket = std::move(fresh);
}

struct Connector : std::enable_shared_from_this<Connector> {
  Connector(const boost::asio::any_io_executor& ex, Endpoint remote_, ConnectOptions options_,
            std::function<void(ConnectResult)> handler_)
      : socket(ex),
        timer(ex),
        remote(std::move(remote_)),
        options(std::move(options_)),
        handler(std::move(handler_)) {}

  void start() {
    if (remote.is_rfcomm() && remote.rfcomm().kind != RfcommEndpoint::Kind::kAddress) {
      return finish(boost::asio::error::invalid_argument,
                    remote.to_string() +
                        ": a connection needs the peer's Bluetooth address, not a local adapter");
    }
    try {
      addresses = to_socket_endpoints(remote);
    } catch (const NetError& e) {
      return finish(boost::asio::error::host_not_found, e.what());
    }
    timer.expires_after(options.timeout);
    timer.async_wait([self = shared_from_this()](const boost::system::error_code& ec) {
      if (ec == boost::asio::error::operation_aborted || self->done) return;
      self->timed_out = true;
      boost::system::error_code ignored;
      self->socket.close(ignored);  // the pending connect completes with operation_aborted
    });
    try_next();
  }

  void try_next() {
    if (next == addresses.size())
      return finish(last_error, remote.to_string() + ": connect failed: " + last_error.message());
    const auto& address = addresses[next++];
    boost::system::error_code ignored;
    socket.close(ignored);
    try {
      open_socket(socket, address, remote);
      if (options.local) {
        const auto locals = to_socket_endpoints(*options.local);
        boost::system::error_code ec;
        socket.bind(locals.front(), ec);
        if (ec) throw NetError(describe_socket_error(*options.local, "cannot bind local end", ec));
      }
    } catch (const NetError& e) {
      return finish(boost::asio::error::address_family_not_supported, e.what());
    }
    socket.async_connect(address, [self = shared_from_this()](const boost::system::error_code& ec) {
      self->on_connect(ec);
    });
  }

  void on_connect(const boost::system::error_code& ec) {
    if (done) return;
    if (timed_out) {
      return finish(boost::asio::error::timed_out,
                    remote.to_string() + ": connect timed out after " +
                        std::to_string(options.timeout.count()) + " ms");
    }
    if (!ec) {
      timer.cancel();
      reregister(socket);
      tune_socket(socket);
      return finish({}, {});
    }
    last_error = ec;
    try_next();
  }

  void finish(const boost::system::error_code& ec, std::string error) {
    if (done) return;
    done = true;
    timer.cancel();
    ConnectResult result{ec, std::move(error), std::move(socket)};
    if (ec) {
      boost::system::error_code ignored;
      result.socket.close(ignored);
    }
    auto h = std::move(handler);
    h(std::move(result));
  }

  Protocol::socket socket;
  boost::asio::steady_timer timer;
  Endpoint remote;
  ConnectOptions options;
  std::function<void(ConnectResult)> handler;
  std::vector<Protocol::endpoint> addresses;
  std::size_t next = 0;
  boost::system::error_code last_error = boost::asio::error::host_not_found;
  bool timed_out = false;
  bool done = false;
};

}  // namespace

void async_connect(const boost::asio::any_io_executor& executor, const Endpoint& remote,
                   ConnectOptions options, std::function<void(ConnectResult)> handler) {
  auto connector =
      std::make_shared<Connector>(executor, remote, std::move(options), std::move(handler));
  // Start from the executor so that the handler never runs inside this call.
  boost::asio::post(executor, [connector] { connector->start(); });
}

// --- listen -------------------------------------------------------------------

std::shared_ptr<Listener> Listener::open(const boost::asio::any_io_executor& executor,
                                         const Endpoint& where) {
  return std::shared_ptr<Listener>(new Listener(executor, where));
}

Listener::Listener(const boost::asio::any_io_executor& executor, const Endpoint& where)
    : acceptor_(executor), retry_timer_(executor), bound_(where) {
  const auto addresses = to_socket_endpoints(where);
  const auto& address = addresses.front();
  boost::system::error_code ec;
  acceptor_.open(address.protocol(), ec);
  if (ec) throw NetError(describe_socket_error(where, "cannot open socket", ec));
  if (where.is_tcp()) acceptor_.set_option(boost::asio::socket_base::reuse_address(true), ec);
  acceptor_.bind(address, ec);
  if (ec) throw NetError(describe_socket_error(where, "cannot bind", ec));
  acceptor_.listen(boost::asio::socket_base::max_listen_connections, ec);
  if (ec) throw NetError(describe_socket_error(where, "cannot listen", ec));
  const auto local = acceptor_.local_endpoint(ec);
  if (ec) throw NetError(describe_socket_error(where, "cannot read the bound address", ec));
  bound_ = from_socket_endpoint(local);
}

void Listener::start(AcceptHandler on_accept, ErrorHandler on_error) {
  on_accept_ = std::move(on_accept);
  on_error_ = std::move(on_error);
  do_accept();
}

void Listener::stop() {
  stopped_ = true;
  on_accept_ = nullptr;
  on_error_ = nullptr;
  boost::system::error_code ignored;
  retry_timer_.cancel();
  acceptor_.close(ignored);
}

void Listener::do_accept() {
  acceptor_.async_accept(
      [self = shared_from_this()](const boost::system::error_code& ec, Protocol::socket socket) {
        if (self->stopped_) return;
        if (ec) {
          if (self->on_error_)
            self->on_error_(self->bound_.to_string() + ": accept failed: " + ec.message() +
                            " (errno " + std::to_string(ec.value()) + ")");
          self->retry_timer_.expires_after(std::chrono::milliseconds(100));
          self->retry_timer_.async_wait([self](const boost::system::error_code& wait_ec) {
            if (!wait_ec && !self->stopped_) self->do_accept();
          });
          return;
        }
        tune_socket(socket);
        if (self->on_accept_) self->on_accept_(std::move(socket));
        if (!self->stopped_) self->do_accept();
      });
}

}  // namespace piconet::net
