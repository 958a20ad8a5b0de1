#pragma once
// The follower's side: one connection to the leader, used in a blocking way
// by a simple process (send a frame, wait for the next one with a timeout).
// Built on the same Session, driven by its own single-threaded io_context.
//
//   FollowerLink link;
//   link.connect(Endpoint::parse("tcp://127.0.0.1:5555"), std::chrono::seconds(5));
//   link.send(subscribe_text);
//   while (auto body = link.receive(std::chrono::milliseconds(200))) { ... }
//   // nullopt: nothing within the timeout; NetError: the leader went away.

#include <chrono>
#include <deque>
#include <memory>
#include <optional>
#include <string>
#include <string_view>

#include <boost/asio/io_context.hpp>

#include "net/endpoint.hpp"
#include "net/session.hpp"
#include "net/socket.hpp"

namespace piconet::net {

class FollowerLink {
 public:
  explicit FollowerLink(SessionOptions options = {});
  ~FollowerLink();
  FollowerLink(const FollowerLink&) = delete;
  FollowerLink& operator=(const FollowerLink&) = delete;

  /// Throws NetError ("<uri>: connect failed: Connection refused", timed out,
  /// no Bluetooth sockets, ...). `local` picks the local end (e.g. an adapter).
  void connect(const Endpoint& leader, std::chrono::milliseconds timeout,
               std::optional<Endpoint> local = std::nullopt);

  /// Queues one frame and returns once it is written (or the link failed:
  /// then throws NetError with the reason).
  void send(std::string_view body);

  /// The next frame body; nullopt when none arrived within `timeout` (zero:
  /// only what is already there). Throws NetError once the link has ended and
  /// every frame received before the end has been taken.
  std::optional<std::string> receive(std::chrono::milliseconds timeout);

  bool is_open() const { return session_ && session_->is_open(); }
  /// Why the link ended (empty while open).
  const std::string& end_reason() const { return end_reason_; }
  void close();

  boost::asio::io_context& context() { return io_; }

 private:
  [[noreturn]] void throw_ended() const;

  boost::asio::io_context io_;
  SessionOptions options_;
  std::shared_ptr<Session> session_;
  std::deque<std::string> inbox_;
  std::string end_reason_;
  bool ended_ = false;
};

}  // namespace piconet::net
