#pragma once
// The leader's side of the piconet: accepts followers, keeps their sessions,
// and hands frames (bytes) up with the peer identified. The hub knows no
// ontology: the application decodes a join request and decides; join() then
// files the peer under its robot name, within the active-follower limit (a
// piconet has at most 7 active slaves; over TCP the limit is configurable).
//
//   hub.start({.on_frame = [&](const Peer& p, std::string body) {
//     if (p.name.empty()) {               // not joined yet: expect a subscribe
//       if (hub.full()) hub.send_and_close(p.id, refuse("piconet full"));
//       else if (hub.join(p.id, name) == JoinResult::kJoined) hub.send(p.id, agree(...));
//     } else { ... p.name's answer for this step ... }
//   }, .on_disconnect = ...});

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <boost/asio/any_io_executor.hpp>

#include "net/endpoint.hpp"
#include "net/log_limit.hpp"
#include "net/peer_network.hpp"
#include "net/session.hpp"
#include "net/socket.hpp"

namespace piconet::net {

/// A piconet's active slaves (a 3-bit active member address, 0 = broadcast).
inline constexpr std::size_t kMaxRfcommFollowers = 7;
/// Connections that have not joined, at most: a connection over it is closed
/// as soon as it is accepted. Well below the leader's descriptor limit (it
/// raises its soft limit to the hard one, 1024 at least), so that idle
/// connections never keep the run from opening its traces or its followers
/// from joining.
inline constexpr std::size_t kDefaultMaxUnjoined = 64;

struct HubOptions {
  /// Joined followers at most. Over RFCOMM it may not exceed 7.
  std::size_t max_followers = kMaxRfcommFollowers;
  /// Per-session idle timeout (a peer that connects and says nothing); 0 = none.
  std::chrono::milliseconds read_timeout{0};
  std::size_t max_frame_bytes = acl::kDefaultMaxFrameBytes;
  /// The link layer of each new session (one per session, or one shared by
  /// all, as a piconet timing model would be); empty or null = the ideal link.
  std::function<std::shared_ptr<LinkLayer>(const Peer&)> make_link;
  /// Authenticate every follower (role kLeader, net/auth.hpp); null = none.
  std::shared_ptr<const SessionAuth> auth;
  /// Connections not joined (yet) at most; see kDefaultMaxUnjoined.
  std::size_t max_unjoined = kDefaultMaxUnjoined;
  /// Per-session send-queue bound (SessionOptions::max_queued_bytes).
  std::size_t max_queued_bytes = kDefaultMaxQueuedBytes;

  /// Throws NetError naming the field: max_followers = 0, or > 7 over RFCOMM.
  void validate(const Endpoint& listen) const;
};

class Hub final : public PeerNetwork {
 public:
  struct Handlers {
    std::function<void(const Peer&)> on_connect;
    std::function<void(const Peer&, std::string body)> on_frame;
    /// The session ended (peer closed, timeout, bad frame, write error, or
    /// send_and_close finished); `reason` says which. Not called after stop().
    std::function<void(const Peer&, const SessionEnd& reason)> on_disconnect;
  };

  /// Binds and listens at once (throws NetError); accepts after start().
  Hub(const boost::asio::any_io_executor& executor, const Endpoint& listen, HubOptions options);
  ~Hub();
  Hub(const Hub&) = delete;
  Hub& operator=(const Hub&) = delete;

  /// The bound address (port 0 replaced by the actual port).
  const Endpoint& local_endpoint() const { return listener_->local_endpoint(); }

  void start(Handlers handlers);
  /// Stops accepting and closes every session. No handler runs afterwards.
  void stop();

  JoinResult join(PeerId peer, const std::string& name) override;
  bool full() const override { return by_name_.size() >= options_.max_followers; }
  std::size_t joined() const { return by_name_.size(); }
  std::size_t connected() const override { return peers_.size(); }
  std::size_t limit() const override { return options_.max_followers; }

  bool send(PeerId peer, std::string_view body) override;
  /// The peer's on_disconnect follows with reason "closed after the last write".
  void send_and_close(PeerId peer, std::string_view body) override;
  /// on_disconnect is not called for it.
  void close(PeerId peer) override;

  std::optional<Peer> peer(PeerId id) const;
  /// Connections closed at once because max_unjoined were open.
  std::uint64_t refused_unjoined() const { return refused_unjoined_; }

 private:
  struct Entry {
    std::shared_ptr<Session> session;
    Peer peer;
  };
  void on_accept(Protocol::socket socket);
  void on_end(PeerId id, const SessionEnd& why);
  void forget(PeerId id);

  boost::asio::any_io_executor executor_;
  HubOptions options_;
  std::shared_ptr<Listener> listener_;
  Handlers handlers_;
  std::map<PeerId, Entry> peers_;
  std::map<std::string, PeerId> by_name_;
  PeerId next_id_ = 1;
  std::uint64_t refused_unjoined_ = 0;
  LogLimit over_cap_log_, accept_log_;
  bool stopped_ = false;
};

}  // namespace piconet::net
