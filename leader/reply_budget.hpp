#pragma once
// The per-step budget of bytes a joined follower may send the leader
// (acl/PROTOCOL.md section 9, "Reply budget"): what a step legitimately
// needs from a follower is one state, so every step sent to it gives it
// room for twice the largest state it can send, framed (the largest state
// once more for what the protocol allows around it: AID addresses, keys a
// later version adds, a not-understood or its cancel in the same step).
// Budget it does not spend carries over, up to two steps' worth in lockstep
// (where one state answers each step) and one second's worth in realtime
// (rate-hz steps, at least two: a radio link that stalls hands over the
// replies it held all at once). Every frame it sends costs its bytes on the
// wire (4-byte header, message, 40-byte trailer with a key) before it is
// decoded; a frame over what is left is refused.
//
// The largest state is computed with the encoder, for this follower: its
// own AID (as its subscribe wrote it), the leader's, its conversation-id,
// `:in-reply-to step-STEPS`, status tracking, `:commanded` present and every
// double at the longest text a double has (24 characters,
// -2.2250738585072014e-308), in the representation agreed at join.

#include <cstddef>
#include <cstdint>
#include <string>

#include "acl/message.hpp"
#include "acl/ontology.hpp"
#include "acl/representation.hpp"

namespace piconet::leader {

/// With a key, every frame body ends with this trailer (PROTOCOL.md section
/// 13): an 8-byte sequence number and a 32-byte HMAC-SHA256 tag.
inline constexpr std::size_t kMacTrailerBytes = 40;
/// The frame header: the body's length, 4 bytes big-endian.
inline constexpr std::size_t kFrameHeaderBytes = 4;

/// The bytes on the wire of the largest state message follower `follower`
/// can send in its conversation (`conversation_id`) with `leader`, for a run
/// of `steps` steps in representation `r`, framed, with the MAC trailer when
/// `authenticated`.
std::size_t largest_state_frame(const acl::AgentIdentifier& follower,
                                const acl::AgentIdentifier& leader,
                                const std::string& conversation_id, std::int64_t steps,
                                acl::Representation r, bool authenticated);

/// A follower's budget: per_step bytes for each step sent to it, at most
/// held_steps * per_step held.
class ReplyBudget {
 public:
  ReplyBudget() = default;
  /// Starts full: a follower may answer before its first step.
  ReplyBudget(std::size_t per_step, std::size_t held_steps)
      : per_step_(per_step), most_(held_steps * per_step), left_(most_) {}

  /// A step was sent to the follower.
  void on_step_sent() { left_ = most_ - left_ < per_step_ ? most_ : left_ + per_step_; }
  /// Takes `bytes` for a frame; false (and nothing taken) when fewer are left.
  bool spend(std::size_t bytes) {
    if (bytes > left_) return false;
    left_ -= bytes;
    return true;
  }
  std::size_t per_step() const { return per_step_; }
  std::size_t most() const { return most_; }
  std::size_t left() const { return left_; }

 private:
  std::size_t per_step_ = 0;
  std::size_t most_ = 0;
  std::size_t left_ = 0;
};

/// How many steps' worth a follower may hold: 2 in lockstep, rate-hz (one
/// second's worth, at least 2) in realtime.
std::size_t held_steps(bool realtime, double rate_hz);

}  // namespace piconet::leader
