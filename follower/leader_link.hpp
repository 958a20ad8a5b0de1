#pragma once
// A follower's link to its leader (DESIGN.md section 8): the connection, the
// conversation's addressing, and the decoding of every frame. A frame that is
// no message, or whose content does not follow the ontology, is answered
// not-understood here and not passed on; what passes on is a decoded
// message. FollowerRun (follower/follower_run.hpp) works with the LeaderLink
// interface, so a unit test can stand in for the network; SessionLink is the
// real one over a net::Session (TCP or RFCOMM).

#include <chrono>
#include <functional>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>

#include <boost/asio/any_io_executor.hpp>

#include "acl/ontology.hpp"
#include "acl/representation.hpp"
#include "net/endpoint.hpp"
#include "net/session.hpp"
#include "net/socket.hpp"

namespace piconet::follower {

class LeaderLink {
 public:
  struct Events {
    /// Connected: the follower may ask to join.
    std::function<void()> connected;
    /// Could not connect (the reason).
    std::function<void(const std::string& why)> unreachable;
    /// A message from the leader, decoded.
    std::function<void(acl::ontology::Received received)> received;
    /// The connection ended other than by stop() (the reason); `refused`:
    /// on a frame that failed authentication (PROTOCOL.md section 13).
    std::function<void(const std::string& why, bool refused)> ended;
  };
  virtual ~LeaderLink() = default;

  virtual void start(Events events) = 0;
  /// Connects again after `ended` or `unreachable` (a realtime rejoin):
  /// the same events follow; the conversation starts over in the string
  /// form until the new agree.
  virtual void reconnect() = 0;
  /// The next connection goes to `connect` (a URI of PROTOCOL.md section 1):
  /// a handover's new master (PROTOCOL.md section 15). Throws
  /// net::EndpointError for a bad URI; a link that cannot be redirected
  /// throws std::logic_error.
  virtual void redirect(const std::string& connect) {
    throw std::logic_error("this link to the leader cannot go to " + connect);
  }
  /// One message in the conversation (:conversation-id formation-NAME) to
  /// the leader (the agree's sender once known).
  virtual void send(const acl::ontology::Content& content, const std::string& reply_with,
                    const std::string& in_reply_to) = 0;
  /// The last message (a cancel); the link closes once it is written.
  virtual void send_and_close(const acl::ontology::Content& content) = 0;
  /// The leader's agent identifier, from its agree.
  virtual void set_leader(const acl::AgentIdentifier& leader) = 0;
  /// Closes at once; no event follows.
  virtual void stop() = 0;
};

struct SessionLinkOptions {
  std::string name;     ///< the follower's robot name
  std::string connect;  ///< the leader's endpoint URI
  std::string adapter;  ///< rfcomm: local adapter "hciN"; empty: any
  std::chrono::milliseconds connect_timeout{10000};
  /// The session's link layer (net::SessionOptions::link); null = ideal.
  std::shared_ptr<net::LinkLayer> link;
  /// The representation to ask for at join (acl/PROTOCOL.md section 12.1):
  /// bit-efficient offers it (then the string form); string offers nothing.
  acl::Representation encoding = acl::Representation::kString;
  /// Authenticate the leader and every frame (net/auth.hpp); empty: none.
  net::KeyRing keys;
};

class SessionLink final : public LeaderLink {
 public:
  /// Throws net::EndpointError for a bad URI and std::invalid_argument for
  /// a bad adapter.
  SessionLink(const boost::asio::any_io_executor& executor, SessionLinkOptions options);
  ~SessionLink() override;

  void start(Events events) override;
  void reconnect() override;
  void redirect(const std::string& connect) override;
  void send(const acl::ontology::Content& content, const std::string& reply_with,
            const std::string& in_reply_to) override;
  void send_and_close(const acl::ontology::Content& content) override;
  void set_leader(const acl::AgentIdentifier& leader) override { leader_ = leader; }
  void stop() override;

 private:
  void connect();
  void on_frame(std::string body);
  acl::ontology::Envelope envelope(const std::string& reply_with,
                                   const std::string& in_reply_to) const;

  boost::asio::any_io_executor executor_;
  SessionLinkOptions options_;
  net::Endpoint remote_;
  net::ConnectOptions connect_options_;
  Events events_;
  std::shared_ptr<net::Session> session_;
  acl::AgentIdentifier self_, leader_;
  std::string conversation_;
  /// The frame body of a message in the conversation's representation;
  /// a join carries the offer.
  void write(const acl::ontology::Envelope& envelope, const acl::ontology::Content& content);

  std::string body_;  ///< the frame body being sent
  /// What this side sends in: the string form until an agree names another.
  acl::Representation representation_ = acl::Representation::kString;
  bool stopped_ = false;
  /// Counts the sessions: what an older one reports is dropped.
  unsigned generation_ = 0;
};

}  // namespace piconet::follower
