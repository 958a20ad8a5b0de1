#include "common/scenario.hpp"

#include <cassert>
#include <cctype>
#include <cmath>
#include <map>
#include <string_view>
#include <type_traits>

namespace piconet {

long Scenario::steps() const { return std::lround(duration / dt); }

std::vector<std::string> leaders_of(const FollowerSpec& follower) {
  if (const auto* sbc = std::get_if<SbcLaw>(&follower.law)) return {sbc->leader};
  const auto& ssc = std::get<SscLaw>(follower.law);
  return {ssc.leader_1, ssc.leader_2};
}

std::vector<std::size_t> formation_order(const Scenario& scenario) {
  const std::size_t n = scenario.followers.size();
  std::map<std::string, std::size_t> index;
  for (std::size_t i = 0; i < n; ++i) index[scenario.followers[i].name] = i;

  std::vector<bool> placed(n, false);
  std::vector<std::size_t> order;
  order.reserve(n);
  while (order.size() < n) {
    bool progress = false;
    for (std::size_t i = 0; i < n; ++i) {
      if (placed[i]) continue;
      bool ready = true;
      for (const auto& name : leaders_of(scenario.followers[i])) {
        const auto it = index.find(name);
        if (it != index.end() && !placed[it->second]) ready = false;
      }
      if (ready) {
        placed[i] = true;
        order.push_back(i);
        progress = true;
        break;  // restart from the lowest index: lower index first among ready ones
      }
    }
    assert(progress && "formation graph has a cycle (scenario_from_json rejects it)");
    if (!progress) break;
  }
  return order;
}

std::string controller_name(const LeaderSpec& leader) {
  if (const auto* tracking = std::get_if<TrackingTask>(&leader.task)) {
    return std::visit(
        [](const auto& gains) -> std::string {
          using G = std::decay_t<decltype(gains)>;
          if constexpr (std::is_same_v<G, tracking::ApproximateLinearizationGains>) {
            return "approximate_linearization";
          } else if constexpr (std::is_same_v<G, tracking::CascadedGains>) {
            return "cascaded";
          } else if constexpr (std::is_same_v<G, tracking::ErrorModelGains>) {
            return "error_model";
          } else if constexpr (std::is_same_v<G, tracking::DynamicFeedbackGains>) {
            return "dynamic_feedback";
          } else {
            static_assert(kControllerNotHandled<G>, "controller not handled");
          }
        },
        tracking->controller);
  }
  return std::visit(
      [](const auto& gains) -> std::string {
        using G = std::decay_t<decltype(gains)>;
        if constexpr (std::is_same_v<G, posture::SmoothTimeVaryingGains>) {
          return "smooth_time_varying";
        } else if constexpr (std::is_same_v<G, posture::PolarGains>) {
          return "polar";
        } else if constexpr (std::is_same_v<G, posture::DynamicFeedbackPostureGains>) {
          return "dynamic_feedback";
        } else {
          static_assert(kControllerNotHandled<G>, "controller not handled");
        }
      },
      std::get<PostureTask>(leader.task).controller);
}

std::string controller_name(const FollowerSpec& follower) {
  return std::holds_alternative<SbcLaw>(follower.law) ? "sbc" : "ssc";
}

ScenarioError::ScenarioError(std::string path, const std::string& message)
    : std::runtime_error(path + message), path_(std::move(path)) {}

ScenarioError ScenarioError::of_field(const std::string& parent, const std::string& message) {
  std::size_t end = 0;
  while (end < message.size() &&
         (std::isalnum(static_cast<unsigned char>(message[end])) || message[end] == '_')) {
    ++end;
  }
  const std::string_view rest = std::string_view(message).substr(end);
  if (end > 0 && (rest.rfind(" = ", 0) == 0 || rest.rfind(": ", 0) == 0)) {
    const std::string field = message.substr(0, end);
    return ScenarioError(parent.empty() ? field : parent + "." + field, std::string(rest));
  }
  return ScenarioError(parent, ": " + message);
}

bool senses(const FollowerSpec& follower) {
  return follower.sensing && follower.sensing->mode != estimation::SensingMode::kCommunicated;
}

}  // namespace piconet
