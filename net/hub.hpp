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
#include "net/session.hpp"
#include "net/socket.hpp"

namespace piconet::net {

/// A piconet's active slaves (a 3-bit active member address, 0 = broadcast).
inline constexpr std::size_t kMaxRfcommFollowers = 7;

struct HubOptions {
  /// Joined followers at most. Over RFCOMM it may not exceed 7.
  std::size_t max_followers = kMaxRfcommFollowers;
  /// Per-session idle timeout (a peer that connects and says nothing); 0 = none.
  std::chrono::milliseconds read_timeout{0};
  std::size_t max_frame_bytes = acl::kDefaultMaxFrameBytes;
  /// Applied to every session; null = the ideal link.
  std::shared_ptr<LinkLayer> link;

  /// Throws NetError naming the field: max_followers = 0, or > 7 over RFCOMM.
  void validate(const Endpoint& listen) const;
};

using PeerId = std::uint64_t;

/// A connected peer as the application sees it.
struct Peer {
  PeerId id = 0;
  std::string name;     ///< empty until join()
  std::string address;  ///< the peer's URI, for logs
};

enum class JoinResult {
  kJoined,
  kFull,           ///< max_followers are joined already
  kDuplicateName,  ///< another session holds this name
  kAlreadyJoined,  ///< this session joined before (under any name)
  kUnknownPeer,    ///< no such session (it ended)
};
std::string_view to_string(JoinResult result);

class Hub {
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

  JoinResult join(PeerId peer, const std::string& name);
  bool full() const { return by_name_.size() >= options_.max_followers; }
  std::size_t joined() const { return by_name_.size(); }
  std::size_t connected() const { return peers_.size(); }
  std::size_t limit() const { return options_.max_followers; }

  /// Queue one frame; false when the peer is gone (or closing).
  bool send(PeerId peer, std::string_view body);
  bool send(const std::string& name, std::string_view body);
  /// To every joined follower; returns how many it was queued for.
  std::size_t broadcast(std::string_view body);
  /// Send (e.g. a FIPA refuse), then close once it is written. The peer's
  /// on_disconnect follows with reason "closed after the last write".
  void send_and_close(PeerId peer, std::string_view body);
  /// Close at once; on_disconnect is not called for it.
  void close(PeerId peer);

  std::optional<Peer> peer(PeerId id) const;
  std::optional<PeerId> find(const std::string& name) const;
  /// Joined names, sorted.
  std::vector<std::string> names() const;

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
  bool stopped_ = false;
};

}  // namespace piconet::net
