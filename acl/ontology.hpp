#pragma once
// The `piconet-formation` ontology: the contents of the messages of one
// follower's conversation with the robot that runs the formation (DESIGN.md
// section 4, acl/PROTOCOL.md), and builders of whole messages.
//
// Contents are s-expressions in the spirit of FIPA-SL, written and read with
// the expression grammar of the codec (acl/codec.hpp):
//
//   subscribe       (join :robot NAME :version 1 [:pose (pose :x X :y Y :theta TH)]
//                      [:listen "URI"])
//   agree           (assignment :robot NAME :dt DT :steps N :duration T
//                      :clock (clock :mode lockstep|realtime :rate-hz F :stale-after S)
//                      :initial-pose (pose :x X :y Y :theta TH)
//                      :law (sbc :leader NAME :l-d L :phi-d PHI :d D :k-1 K1 :k-2 K2)
//                         | (ssc :leader-1 NAME :leader-2 NAME :l-1d L1 :l-2d L2 :d D
//                              :min-sin M :k-1 K1 :k-2 K2 [:phi-1d P1] [:phi-2d P2])
//                      :schedule ((change :t T [:l-d L] [:phi-d P] [:l-1d L1] [:l-2d L2]) ...)
//                      [:via ADAPTER] [:v-max V] [:omega-max W]
//                      [:sensing (sensing :mode MODE [:rate-hz R] :range-sigma S_R
//                         :bearing-sigma S_B [:heading-sigma S_H] :seed N
//                         :accel-sigma S_A :angular-accel-sigma S_W)]
//                      [:succession (succession :digest "HEX" :lost-after S :deadline D
//                         :line (NAME ...))])
//   refuse          (refusal :reason REASON :text "why")
//   inform (step)   (step :k K :t T :sent WALL
//                      :robots ((robot :name NAME :x X :y Y :theta TH :v V :omega W) ...)
//                      [:link (link :action ACTION :held (K ...))]
//                      [:seen ((pose :x X :y Y :theta TH) ...)])
//   inform (handover) (handover :k K :to NAME :endpoint "URI" :why scheduled|lost|silent
//                      :out (NAME ...)
//                      :robots ((robot :name NAME :x X :y Y :theta TH :v V :omega W) ...))
//   inform (reply)  (state :k K :t T :sent WALL :status tracking|braking
//                      :robot (robot :name NAME :x X :y Y :theta TH :v V :omega W)
//                      [:commanded (twist :v V :omega W)])
//   cancel          (end :reason REASON :text "why")   REASON: run-complete, shutdown,
//                      peer-lost, error or handover
//   not-understood  (error :reason REASON :text "why")
//
// An endpoint URI (:listen, :endpoint) is a string of 1 to 256 bytes of
// printable ASCII without spaces; the digest a string of 64 lowercase hex
// digits; the lists of names (:line 1 to 255, :out 0 to 255, the handover's
// :robots 1 to 255) name no robot twice; `()` is an empty list.
//
// Every double is written by acl/number (shortest round-trip text) and comes
// back bit-identical. Nothing here assumes which robot leads: a step is a
// step because of its content, and the sender's AID says who sent it.

#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "acl/expression.hpp"
#include "acl/message.hpp"
#include "common/pose.hpp"
#include "common/scenario.hpp"

namespace piconet::acl::ontology {

inline constexpr std::string_view kOntology = "piconet-formation";  ///< :ontology
inline constexpr std::string_view kProtocol = "fipa-subscribe";     ///< :protocol
inline constexpr std::string_view kLanguage = "fipa-sl";            ///< :language
inline constexpr std::int64_t kProtocolVersion = 1;                 ///< join :version

// ---------------------------------------------------------------- contents

/// subscribe: a robot asks to join the formation under its scenario name.
struct Join {
  std::string robot;
  std::int64_t version = kProtocolVersion;
  /// The robot's pose now, when it knows it (a realtime rejoin after its
  /// link dropped, PROTOCOL.md section 5 "Rejoining"): the leader takes it
  /// back from there. Checked like a state's pose (acl/bounds.hpp).
  std::optional<Pose> pose;
  /// A candidate of the line of succession (PROTOCOL.md section 15): the
  /// endpoint URI it listens on, bound before it joins, where the others
  /// are to go when it takes over. At most 256 bytes.
  std::optional<std::string> listen;
  friend bool operator==(const Join&, const Join&) = default;
};

/// A candidate's endpoint in agree's :succession.
struct CandidateEndpoint {
  std::string robot;
  std::string uri;  ///< at most 256 bytes
  friend bool operator==(const CandidateEndpoint&, const CandidateEndpoint&) = default;
};

/// agree's :succession (PROTOCOL.md section 15):
///   (succession :digest HEX :lost-after S :deadline D :line (NAME ...)
///      [:endpoints ((endpoint :robot NAME :uri "URI") ...)])
struct Succession {
  /// SHA-256 of the scenario as the master read it (scenario_digest()):
  /// exactly 64 lowercase hex digits.
  std::string digest;
  double lost_after = 0.5;        ///< [s], > 0
  double deadline = 30.0;         ///< [s], > 0: a handover's last join is due within it
  std::vector<std::string> line;  ///< the robots that can take over, in order; 1 or more
  /// Where the candidates of the line listen (their joins' :listen), those
  /// that said; each a robot of the line, at most once. The master sends
  /// the agrees once every robot has joined, so every robot learns every
  /// endpoint: where to go when the master falls silent.
  std::vector<CandidateEndpoint> endpoints;
  /// The endpoint of `robot`, or none.
  const std::string* endpoint_of(const std::string& robot) const {
    for (const auto& e : endpoints) {
      if (e.robot == robot) return &e.uri;
    }
    return nullptr;
  }
  friend bool operator==(const Succession&, const Succession&) = default;
};

/// agree: everything a follower needs to run: its own parameters and the
/// run's timing. Its name is follower.name. Decoding checks the follower's
/// fields for form only; their rules are validate(follower, "agree")'s
/// (common/scenario.hpp), which the follower applies before it runs.
struct Assignment {
  FollowerSpec follower;
  double dt = 0.01;        ///< step [s]
  std::int64_t steps = 0;  ///< number of steps; the run has rows k = 0 .. steps
  double duration = 0.0;   ///< [s]
  ClockSpec clock;         ///< mode, rate_hz, stale_after
  /// A run whose leadership moves (PROTOCOL.md section 15): its line of
  /// succession and the scenario's digest, for every robot.
  std::optional<Succession> succession;
};

enum class RefuseReason {
  kUnknownRobot,    ///< unknown-robot: the scenario has no follower of that name
  kDuplicateRobot,  ///< duplicate-robot: a robot of that name has joined already
  kPiconetFull,     ///< piconet-full: the hub holds its maximum of followers
  kBadOntology,     ///< bad-ontology: :ontology is not piconet-formation
  kBadProtocol,     ///< bad-protocol: :protocol, :language or join :version not ours
  kBadParameters,   ///< bad-parameters: the join content is malformed
};

/// refuse: why a join was turned down.
struct Refusal {
  RefuseReason reason = RefuseReason::kUnknownRobot;
  std::string text;  ///< for people; may be empty
  friend bool operator==(const Refusal&, const Refusal&) = default;
};

/// A robot's state at t_k as the others see it: pose at t_k and the input it
/// holds over [t_k, t_k+1).
struct RobotReport {
  std::string name;
  Pose pose;
  Twist twist;
  friend bool operator==(const RobotReport&, const RobotReport&) = default;
};

/// Why the master's role moves.
enum class HandoverReason {
  kScheduled,  ///< scheduled: a change of the scenario's leadership.changes
  kLost,       ///< lost: the master was lost (leadership.losses) and fell silent
  kSilent,     ///< silent: its links were down for longer than lost_after
};

/// inform from the master, instead of step k (PROTOCOL.md section 15):
///   (handover :k K :to NAME :endpoint "URI" :why REASON :out (NAME ...)
///      :robots ((robot :name NAME :x X :y Y :theta TH :v V :omega W) ...))
/// From step k `to` is the master, listening on `endpoint`; the robots in
/// `out` leave the formation; every robot's state at t_k (its pose after
/// step k - 1 and the input it held over it) is in `robots`, the same
/// doubles for everyone, so that the next formation is computed alike.
struct Handover {
  std::int64_t k = 0;
  std::string to;
  std::string endpoint;  ///< at most 256 bytes
  HandoverReason why = HandoverReason::kScheduled;
  std::vector<std::string> out;
  std::vector<RobotReport> robots;
  friend bool operator==(const Handover&, const Handover&) = default;
};

/// A lockstep step under a link model (PROTOCOL.md section 11): what the
/// model has delivered to the receiver by t_k and what it does with it.
struct StepLink {
  /// waiting, fresh, hold, brake or extrapolate (the trace's stale_action).
  StaleAction action = StaleAction::kFresh;
  /// Per robot of the step, in its order: the step its state is of (the
  /// state's age is t - held * dt). Empty while waiting (no robots then).
  std::vector<std::int64_t> held;
  friend bool operator==(const StepLink&, const StepLink&) = default;
};

/// inform from the robot running the formation: step k at t_k = k * dt, with
/// the states and inputs of the robots the receiver follows (under a link
/// model: the newest states the model delivered by t_k, and `link`).
struct Step {
  std::int64_t k = 0;
  double t = 0.0;     ///< t_k [s]
  double sent = 0.0;  ///< sender's wall clock at sending: seconds since 1970-01-01T00:00:00Z
  std::vector<RobotReport> robots;
  std::optional<StepLink> link;  ///< lockstep under a link model only
  /// To a sensing follower under a link model (PROTOCOL.md section 14): the
  /// true poses at t_k of the robots it follows, in its law's order, which
  /// its sensor measures (`robots` are then what the link delivered, maybe
  /// older). Empty otherwise.
  std::vector<Pose> seen;
  friend bool operator==(const Step&, const Step&) = default;
};

enum class FollowerStatus {
  kTracking,  ///< tracking: the input comes from the formation law
  kBraking,   ///< braking: no command for stale_after (realtime), input (0, 0)
};

/// inform from a follower, :in-reply-to the step: its state for step k.
struct StepReply {
  std::int64_t k = 0;
  double t = 0.0;     ///< t_k [s]
  double sent = 0.0;  ///< sender's wall clock at sending [s since the Unix epoch]
  FollowerStatus status = FollowerStatus::kTracking;
  RobotReport robot;  ///< pose at t_k, input held over step k
  /// The law's input for step k before the follower's input limits scaled
  /// it into robot.twist; sent only on the steps where they did.
  std::optional<Twist> commanded;
  friend bool operator==(const StepReply&, const StepReply&) = default;
};

enum class CancelReason {
  kRunComplete,  ///< run-complete: every step is done
  kShutdown,     ///< shutdown: the sender was asked to stop (a signal, an operator)
  kPeerLost,     ///< peer-lost: a robot of the formation vanished or timed out
  kError,        ///< error: the sender can not go on (text says why)
  kHandover,     ///< handover: the master's role moves (after an inform handover)
};

/// cancel: the end of the conversation, from either side.
struct Cancellation {
  CancelReason reason = CancelReason::kRunComplete;
  std::string text;
  friend bool operator==(const Cancellation&, const Cancellation&) = default;
};

enum class NotUnderstoodReason {
  kBadMessage,   ///< bad-message: not an SC00070 message
  kBadOntology,  ///< bad-ontology: :ontology missing or not piconet-formation
  kBadProtocol,  ///< bad-protocol: :protocol or :language missing or not ours
  kBadContent,   ///< bad-content: the content does not follow the ontology
  kUnexpected,   ///< unexpected: a valid message that has no place at this point
};

/// not-understood: why a message was not understood.
struct NotUnderstood {
  NotUnderstoodReason reason = NotUnderstoodReason::kBadContent;
  std::string text;
  friend bool operator==(const NotUnderstood&, const NotUnderstood&) = default;
};

using Content =
    std::variant<Join, Assignment, Refusal, Step, StepReply, Cancellation, NotUnderstood, Handover>;

/// Wire words of the reason codes and statuses ("piconet-full", "braking",
/// "extrapolate").
std::string_view to_string(RefuseReason r);
std::string_view to_string(CancelReason r);
std::string_view to_string(NotUnderstoodReason r);
std::string_view to_string(FollowerStatus s);
std::string_view to_string(StaleAction a);
std::string_view to_string(HandoverReason r);

/// The performative that carries each content.
Performative performative_of(const Content& c);

// ------------------------------------------------------------------ errors

/// A message or content that does not follow the ontology. what() reads
/// "step.robots[2].x: expected a number, got word foo"; path() is the part
/// before the colon, kind() what an answer should say (refuse/not-understood).
class OntologyError : public std::runtime_error {
 public:
  enum class Kind {
    kOntology,      ///< :ontology missing or wrong
    kProtocol,      ///< :protocol, :language or join :version missing or wrong
    kPerformative,  ///< a performative the conversation does not use, or not for this content
    kEnvelope,      ///< :sender, :receiver, :conversation-id and the like
    kContent,       ///< the content itself
  };
  OntologyError(Kind kind, std::string path, const std::string& message);
  Kind kind() const noexcept { return kind_; }
  const std::string& path() const noexcept { return path_; }

 private:
  Kind kind_;
  std::string path_;
};

// ------------------------------------------------- contents <-> expressions

/// Content as text, in the canonical form of encode_expression, written
/// directly (no expression tree). Throws acl::NumberError when a double is
/// NaN or infinite (and then appends nothing).
std::string encode_content(const Content& c);
void encode_content(const Content& c, std::string& out);  ///< appends to out
/// Content as an expression (parse_expression of encode_content).
Expression to_expression(const Content& c);

/// Reads a content expression; its head word says which content it is.
/// Throws OntologyError (kind kContent) naming the field and the reason.
Content content_from_expression(const Expression& e);
/// parse_expression + content_from_expression; parse errors become
/// OntologyError with path "content" and the byte offset.
Content decode_content(std::string_view text);

// -------------------------------------------------------- whole messages

/// Who sends to whom in which conversation. Empty reply_with / in_reply_to
/// are left out of the message.
struct Envelope {
  AgentIdentifier sender;
  std::vector<AgentIdentifier> receivers;
  std::string conversation_id;
  std::string reply_with;
  std::string in_reply_to;
  friend bool operator==(const Envelope&, const Envelope&) = default;
};

/// A whole message: performative from the content, :ontology
/// piconet-formation, :protocol fipa-subscribe, :language fipa-sl, the
/// envelope's addressing and the encoded content.
Message make_message(const Envelope& envelope, const Content& content);
/// The same for a content already encoded (encode_content's text for a
/// content that `performative` carries).
Message make_message(const Envelope& envelope, Performative performative,
                     std::string_view content_text);

/// What a received message says.
struct Received {
  Envelope envelope;
  Content content;
};

/// Checks the message belongs to the conversation (ontology, protocol,
/// language, performative, sender, receiver, conversation-id, a join's
/// version) and decodes its content. Throws OntologyError.
Received decode_message(const Message& m);

/// Conventional :reply-with of step k ("step-12") and of a join ("join-NAME").
std::string step_reply_with(std::int64_t k);
std::string join_reply_with(std::string_view robot);

/// A Word if `text` is a safe SC00070 word, else a String expression.
Expression name_expression(std::string_view text);

/// A letter or '_' first, then letters, digits and "_-.:": a word every
/// SC00070 reader takes as a word (names that are not go as strings).
bool is_safe_word(std::string_view text);

// ---------------------------------------------------------- the hot path
//
// Every lockstep step costs the leader one step message out and one state
// message in per follower, and a follower the reverse. These two functions
// are that path; they give exactly what the general ones give (tests and the
// acl_parse_fuzz target check it), only without building a Message or an
// expression tree in between.

/// The frame body of a message: the same bytes as
/// acl::encode_message(make_message(envelope, content)), written straight
/// when every name is a safe word and the sender and receivers carry nothing
/// but a name (the general path otherwise). Throws what that throws
/// (acl::NumberError for a NaN, acl::EncodeError), appending nothing then.
void encode(const Envelope& envelope, const Content& content, std::string& out);
std::string encode(const Envelope& envelope, const Content& content);
/// The same for a content already encoded (encode_content's text for a
/// content that `performative` carries): how one step goes to every follower
/// of a robot, encoded once. Throws acl::EncodeError as the general path does
/// for an envelope it cannot write.
void encode(const Envelope& envelope, Performative performative, std::string_view content_text,
            std::string& out);

/// decode_message(parse_message(body)) for a step or state inform written in
/// the canonical form encode() writes, read without a tree; nullopt for
/// anything else (another content, another spelling, an error), which the
/// caller then gives to the general path for its answer or its error.
std::optional<Received> decode_canonical(std::string_view body);

}  // namespace piconet::acl::ontology
