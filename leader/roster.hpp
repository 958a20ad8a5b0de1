#pragma once
// The leader's roster (DESIGN.md section 8): who is connected and who has
// joined as which follower of the scenario. It owns the join handshake
// (subscribe -> agree with the follower's parameters, or refuse with the
// reason), answers what cannot be understood, notices disconnects and a
// follower's own cancel, and addresses every message to a follower. It reads
// and decodes every frame; a joined follower's state reply goes to the clock
// policy once it is known to come from that follower's conversation and every
// value in it is within the bounds of acl/bounds.hpp; a value out of bounds
// drops the follower (it is never relayed). Every frame of a joined follower
// is first charged to its reply budget (leader/reply_budget.hpp): one over it
// is refused unread and drops the follower.
//
// It talks to the network only through net::PeerNetwork (the hub, or a test's
// fake) and is fed the network's events by its owner: on_connect, on_frame,
// on_disconnect. Timers (the handshake timeout, a lost robot's place) run on
// the given executor.
//
// Rejoining (realtime, acl/PROTOCOL.md section 5 "Rejoining"): with
// RosterOptions::rejoin_within > 0, a follower whose connection ends after
// the run started (or that the clock finds silent) is `away`: its place is
// kept that long for a new connection that joins with its name (and, with a
// key, authenticates as it); that one gets a new agree whose initial pose is
// the robot's current pose (Events::rejoin). A second live connection with
// the name is still refused. Not back in time, it is lost.

#include <boost/asio/any_io_executor.hpp>
#include <boost/asio/steady_timer.hpp>
#include <cstddef>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "acl/ontology.hpp"
#include "acl/representation.hpp"
#include "common/scenario.hpp"
#include "leader/formation_plan.hpp"
#include "leader/reply_budget.hpp"
#include "net/log_limit.hpp"
#include "net/peer_network.hpp"
#include "net/session.hpp"

namespace piconet::leader {

struct RosterOptions {
  /// Close a connection that has not joined within this long [s].
  double handshake_timeout = 5.0;
  /// Realtime: keep a lost connection's place this long for a rejoin [s];
  /// 0: a follower whose connection ends is lost at once.
  double rejoin_within = 0.0;
  /// A run whose leadership moves (acl/PROTOCOL.md section 15): every agree
  /// carries it, and a join's :listen is taken from a robot of its line.
  std::optional<acl::ontology::Succession> succession;
  /// A master that took over: each robot joins with its pose at the
  /// handover, which must be the formation's initial pose of it bit for
  /// bit (refused with bad-parameters otherwise, or without a pose).
  bool join_at_initial_pose = false;
  /// The agrees go out once every follower has joined (a run with
  /// leadership: each carries every candidate's endpoint).
  bool defer_agrees = false;
};

class Roster {
 public:
  struct Events {
    /// Every follower of the scenario has joined (called once).
    std::function<void()> all_joined;
    /// A state reply of follower i, from its own conversation (robot name
    /// and :conversation-id checked); `envelope` for the policy's checks.
    std::function<void(std::size_t i, const acl::ontology::StepReply& reply,
                       const acl::ontology::Envelope& envelope)>
        reply;
    /// Follower i is gone after the run started (its session ended, or it
    /// left with cancel); the roster has closed it.
    std::function<void(std::size_t i, const std::string& why)> lost;
    /// Follower i's connection ended after the run started and its place is
    /// kept for rejoin_within (the roster has closed it).
    std::function<void(std::size_t i, const std::string& why)> away;
    /// Follower i joins again (its place was kept), saying where it is when
    /// it knows (the subscribe's :pose, checked): the pose its agree starts
    /// it from (nullopt: the scenario's initial pose).
    std::function<std::optional<Pose>(std::size_t i, const std::optional<Pose>& pose)> rejoin;
    /// Robot i's new agree is sent (after `rejoin`): its new session carries
    /// the rest of the run.
    std::function<void(std::size_t i)> rejoined;
  };

  Roster(const boost::asio::any_io_executor& executor, const Scenario& scenario,
         const FormationPlan& plan, net::PeerNetwork& network, RosterOptions options,
         Events events);

  // The network's events.
  void on_connect(const net::Peer& peer);
  void on_frame(const net::Peer& peer, std::string body);
  void on_disconnect(const net::Peer& peer, const net::SessionEnd& why);

  /// The run starts: no join is taken from now on.
  void close_joining() { running_ = true; }
  /// Every joined follower gets cancel with the reason; nothing is received
  /// afterwards. Returns how many were sent one.
  std::size_t cancel_all(acl::ontology::CancelReason reason, const std::string& text);

  /// Joined and neither lost nor cancelled.
  bool active(std::size_t i) const;
  bool lost(std::size_t i) const { return members_[i].lost; }
  /// Its connection ended and its place is kept for a rejoin.
  bool away(std::size_t i) const { return members_[i].away; }
  /// Follower i's connection is closed because of `why` (the clock found it
  /// silent): away with its place kept when rejoin_within > 0, else dropped.
  void lose_connection(std::size_t i, const std::string& why);
  std::size_t joined() const { return joined_; }
  std::size_t size() const { return members_.size(); }
  /// Names of the followers that have not joined, ", "-separated.
  std::string missing() const;
  const std::string& name(std::size_t i) const { return scenario_.followers[i].name; }
  /// The session of follower i while it is joined (the realtime link models
  /// bind it to its link, net/realtime_link.hpp).
  std::optional<net::PeerId> peer(std::size_t i) const { return members_[i].peer; }
  /// Where follower i listens once it takes over (its join's :listen; a
  /// robot of the line of succession), when it said.
  const std::optional<std::string>& listen(std::size_t i) const { return members_[i].listen; }
  /// The agrees' :succession now: RosterOptions::succession with the
  /// endpoints its members gave in their :listen. None without leadership.
  std::optional<acl::ontology::Succession> succession() const;

  /// One message to follower i in its conversation: a content encoded
  /// beforehand (encode_content's text) with :reply-with.
  void send(std::size_t i, acl::Performative performative, std::string_view content_text,
            const std::string& reply_with);
  /// not-understood to follower i, :in-reply-to the message it answers.
  void not_understood(std::size_t i, acl::ontology::NotUnderstoodReason reason,
                      const std::string& text, const std::string& in_reply_to);
  /// A state that breaks a rule of PROTOCOL.md section 7: logged, answered
  /// not-understood (unexpected) with `text` ("FIELD: got V, expected E").
  void refuse_state(std::size_t i, const std::string& in_reply_to, const std::string& text);
  /// Follower i is lost to the run: closed, and never addressed again;
  /// `why` is kept for summary.json's network.dropped.
  void drop(std::size_t i, const std::string& why);
  /// Why the leader dropped follower i (a value out of bounds, silence);
  /// empty when it did not (it may still be lost: it left or hung up).
  const std::string& dropped(std::size_t i) const { return members_[i].dropped; }
  /// Realtime: follower i follows a robot that is lost; it gets `cancel (end
  /// :reason peer-lost)` with `why` and is out of the run (lost() is true,
  /// released() says why).
  void release(std::size_t i, const std::string& why);
  const std::string& released(std::size_t i) const { return members_[i].released; }
  /// Follower i was dropped for what it sent: a value out of bounds
  /// (PROTOCOL.md section 7) or more bytes than its reply budget (section 9).
  bool refused_value(std::size_t i) const { return members_[i].refused_value; }
  /// Follower i's reply budget [bytes per step] (0 before it joined).
  std::size_t reply_budget(std::size_t i) const { return members_[i].budget.per_step(); }

 private:
  struct Member {
    std::optional<net::PeerId> peer;
    std::string address;
    acl::ontology::Envelope envelope;  ///< addressing of its conversation (from its subscribe)
    bool lost = false;
    std::string dropped;         ///< why the leader dropped it
    bool refused_value = false;  ///< dropped for a value out of bounds
    std::string released;        ///< why it was released (a robot it follows is lost)
    bool away = false;           ///< its place is kept for a rejoin
    std::string away_why;        ///< why its connection ended
    std::unique_ptr<boost::asio::steady_timer> away_timer;  ///< the place's end
    /// What it is sent in after its agree (acl/PROTOCOL.md section 12.1).
    acl::Representation representation = acl::Representation::kString;
    ReplyBudget budget;                 ///< bytes it may still send (PROTOCOL.md section 9)
    std::string budget_step;            ///< :reply-with of the last step sent to it
    std::optional<std::string> listen;  ///< its join's :listen
    /// The representation it offered (none: the string form, no choice).
    std::optional<acl::Representation> offered;
    bool agree_pending = false;  ///< joined; its agree waits (defer_agrees)
  };
  /// Follower i's agree: its spec in the scenario, the run's timing.
  acl::ontology::Assignment assignment_of(std::size_t i) const;
  /// Sends follower i its agree.
  void send_agree(std::size_t i, const acl::ontology::Assignment& assignment);

  void on_join(const net::Peer& peer, const acl::Message& message,
               const acl::ontology::Received& received, const acl::ontology::Join& join);
  /// A message to a joined member, in its representation.
  const std::string& body_for(const Member& m, const acl::Message& message);
  void on_bad_message(const net::Peer& peer, const acl::Message& message,
                      const acl::ontology::OntologyError& e);
  void on_joined_content(std::size_t i, const net::Peer& peer, const acl::Message* message,
                         const acl::ontology::Received& received);
  void on_reply(std::size_t i, const acl::ontology::StepReply& reply,
                const acl::ontology::Envelope& envelope);
  /// Gone: cancel (`may_rejoin` false), or the connection ended (true:
  /// away if rejoining is on and the run has started).
  void on_left(std::size_t i, const std::string& why, bool may_rejoin);
  /// Its place is kept for rejoin_within; lost if it is not back by then.
  void go_away(std::size_t i, const std::string& why);
  /// A state with a value out of bounds: not-understood (bad-content) naming
  /// the field, the connection closed, the follower dropped (lost to the run).
  void refuse_value(std::size_t i, const std::string& in_reply_to, const std::string& text);
  /// Charges a frame of follower i to its reply budget; false when it is
  /// over it: the frame is refused unread (not-understood naming the budget)
  /// and the follower dropped.
  bool charge(std::size_t i, const net::Peer& peer, std::size_t body_bytes);
  /// not-understood (reason, text), the connection closed, the follower
  /// dropped for what it sent (summary.json's network.dropped: `why`).
  void drop_for(std::size_t i, acl::ontology::NotUnderstoodReason reason,
                const std::string& in_reply_to, const std::string& text, const std::string& why);
  acl::ontology::Envelope reply_envelope(const acl::ontology::Envelope& request) const;
  void refuse(const net::Peer& peer, const acl::ontology::Envelope& request,
              acl::ontology::RefuseReason reason, const std::string& text);
  void refuse(const net::Peer& peer, const acl::Message& message,
              acl::ontology::RefuseReason reason, const std::string& text);
  void not_understood(const net::Peer& peer, const acl::Message* message,
                      acl::ontology::NotUnderstoodReason reason, const std::string& text);
  std::optional<std::size_t> member_of(const net::Peer& peer) const;
  /// A warning about a connection that has not joined, rate-limited: a
  /// stranger's flood costs a line a second, with the count left out.
  void stranger(const std::string& line);
  std::string describe(const net::Peer& peer) const;

  boost::asio::any_io_executor executor_;
  const Scenario& scenario_;
  const FormationPlan& plan_;
  net::PeerNetwork& network_;
  RosterOptions options_;
  Events events_;
  acl::AgentIdentifier self_;
  std::vector<Member> members_;
  std::map<net::PeerId, std::size_t> by_peer_;
  std::map<net::PeerId, std::unique_ptr<boost::asio::steady_timer>> handshakes_;
  std::size_t joined_ = 0;
  bool running_ = false;
  bool closed_ = false;
  std::string body_;  ///< the frame body being sent
  net::LogLimit stranger_log_, went_away_log_;
};

}  // namespace piconet::leader
