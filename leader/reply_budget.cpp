#include "leader/reply_budget.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace piconet::leader {

namespace ont = acl::ontology;

std::size_t largest_state_frame(const acl::AgentIdentifier& follower,
                                const acl::AgentIdentifier& leader,
                                const std::string& conversation_id, std::int64_t steps,
                                acl::Representation r, bool authenticated) {
  // The longest shortest-round-trip text of a double (and of %.17g): a sign,
  // 17 digits, a point and a 3-digit negative exponent.
  const double longest = -std::numeric_limits<double>::min();  // -2.2250738585072014e-308
  ont::Envelope e;
  e.sender = follower;
  e.receivers = {leader};
  e.conversation_id = conversation_id;
  e.in_reply_to = ont::step_reply_with(steps);
  ont::StepReply state;
  state.k = steps;
  state.t = longest;
  state.sent = longest;
  state.status = ont::FollowerStatus::kTracking;
  state.robot = {follower.name, {longest, longest, longest}, {longest, longest}};
  state.commanded = Twist{longest, longest};
  const std::string body = acl::encode_as(ont::make_message(e, ont::Content{state}), r);
  return kFrameHeaderBytes + body.size() + (authenticated ? kMacTrailerBytes : 0);
}

std::size_t held_steps(bool realtime, double rate_hz) {
  if (!realtime) return 2;
  return std::max<std::size_t>(2, static_cast<std::size_t>(std::ceil(rate_hz)));
}

}  // namespace piconet::leader
