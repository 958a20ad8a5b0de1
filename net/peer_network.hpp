#pragma once
// The narrow interface between the leader's process units (roster, clock
// policies; leader/) and the network: what they may do to a peer. net::Hub
// implements it over real sessions; a unit test implements it with a fake
// that records what was sent, so the units run without sockets.
//
// Events flow the other way through plain calls the owner wires up (the hub's
// Handlers: on_connect, on_frame, on_disconnect).

#include <cstdint>
#include <string>
#include <string_view>

namespace piconet::net {

using PeerId = std::uint64_t;

/// A connected peer as the application sees it.
struct Peer {
  PeerId id = 0;
  std::string name;     ///< empty until join()
  std::string address;  ///< the peer's URI, for logs
  /// With authentication (net/auth.hpp): the robot whose key this peer's
  /// frames are sealed with (the name in its hello). Empty without a key.
  std::string authenticated_as;
};

enum class JoinResult {
  kJoined,
  kFull,           ///< the limit of joined followers is reached
  kDuplicateName,  ///< another session holds this name
  kAlreadyJoined,  ///< this session joined before (under any name)
  kUnknownPeer,    ///< no such session (it ended)
};
std::string_view to_string(JoinResult result);

class PeerNetwork {
 public:
  virtual ~PeerNetwork() = default;

  /// Files the peer under a robot name, within the limit of joined followers.
  virtual JoinResult join(PeerId peer, const std::string& name) = 0;
  virtual bool full() const = 0;
  /// Joined followers at most.
  virtual std::size_t limit() const = 0;
  /// Peers with a session (joined or not).
  virtual std::size_t connected() const = 0;

  /// Queues one frame body; false when the peer is gone (or closing).
  virtual bool send(PeerId peer, std::string_view body) = 0;
  /// Sends (e.g. a FIPA refuse), then closes once it is written; the peer's
  /// disconnect follows.
  virtual void send_and_close(PeerId peer, std::string_view body) = 0;
  /// Closes at once; no disconnect event follows for it.
  virtual void close(PeerId peer) = 0;
};

}  // namespace piconet::net
