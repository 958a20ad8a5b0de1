#include "common/robot_model.hpp"

#include <cassert>
#include <cmath>
#include <type_traits>

#include "common/formation/relative.hpp"
#include "common/posture/dynamic_feedback_posture.hpp"
#include "common/posture/polar.hpp"
#include "common/tracking/approximate_linearization.hpp"
#include "common/tracking/cascaded.hpp"
#include "common/tracking/error_model_linearization.hpp"
#include "common/unicycle.hpp"

namespace piconet {

// ---------------------------------------------------------------------------
// Leader

LeaderModel::LeaderModel(const LeaderSpec& spec, double dt) : LeaderModel(spec, dt, 0) {}

LeaderModel::LeaderModel(const LeaderSpec& spec, double dt, long first_step)
    : spec_(spec),
      dt_(dt),
      k_(first_step),
      pose_(spec.initial_pose),
      previous_theta_d_(spec.initial_pose.theta) {
  if (const auto* task = std::get_if<TrackingTask>(&spec_.task)) {
    if (std::holds_alternative<tracking::DynamicFeedbackGains>(task->controller)) {
      const double t_0 = static_cast<double>(first_step) * dt;
      const double v_d0 =
          feedforward(t_0, task->trajectory, task->direction, previous_theta_d_).v_d;
      xi_ = tracking::DynamicFeedbackState{task->xi_0.value_or(v_d0)};
    }
  } else {
    const auto& stabilize = std::get<PostureTask>(spec_.task);
    if (const auto* g = std::get_if<posture::DynamicFeedbackPostureGains>(&stabilize.controller)) {
      xi_ = posture::initial_state(pose_, stabilize.goal, *g);
    } else if (std::holds_alternative<posture::SmoothTimeVaryingGains>(stabilize.controller)) {
      x_d_ = posture::initial_state(pose_, stabilize.goal);
    }
  }
}

Twist LeaderModel::compute(long k) {
  assert(k == k_ && !computed_ && "compute() once per step, steps in order");
  k_ = k;
  const double t = static_cast<double>(k) * dt_;
  if (const auto* task = std::get_if<TrackingTask>(&spec_.task)) {
    const Reference ref = feedforward(t, task->trajectory, task->direction, previous_theta_d_);
    previous_theta_d_ = ref.theta_d;
    desired_ = Pose{ref.x_d, ref.y_d, ref.theta_d};
    twist_ = std::visit(
        [&](const auto& gains) -> Twist {
          using G = std::decay_t<decltype(gains)>;
          if constexpr (std::is_same_v<G, tracking::ApproximateLinearizationGains>) {
            return tracking::approximate_linearization(pose_, ref, gains);
          } else if constexpr (std::is_same_v<G, tracking::CascadedGains>) {
            return tracking::cascaded(pose_, ref, gains);
          } else if constexpr (std::is_same_v<G, tracking::ErrorModelGains>) {
            return tracking::error_model_linearization(pose_, ref, gains);
          } else if constexpr (std::is_same_v<G, tracking::DynamicFeedbackGains>) {
            xi_output_ = tracking::dynamic_feedback(pose_, *xi_, ref, gains);
            return xi_output_.twist;
          } else {
            static_assert(kControllerNotHandled<G>, "controller not handled");
          }
        },
        task->controller);
  } else {
    const auto& stabilize = std::get<PostureTask>(spec_.task);
    desired_ = stabilize.goal;
    twist_ = std::visit(
        [&](const auto& gains) -> Twist {
          using G = std::decay_t<decltype(gains)>;
          if constexpr (std::is_same_v<G, posture::SmoothTimeVaryingGains>) {
            x_d_output_ = posture::smooth_time_varying(pose_, stabilize.goal, t, *x_d_, gains);
            return x_d_output_.twist;
          } else if constexpr (std::is_same_v<G, posture::PolarGains>) {
            return posture::polar(pose_, stabilize.goal, gains);
          } else if constexpr (std::is_same_v<G, posture::DynamicFeedbackPostureGains>) {
            xi_output_ = posture::dynamic_feedback_posture(pose_, stabilize.goal, *xi_, gains);
            return xi_output_.twist;
          } else {
            static_assert(kControllerNotHandled<G>, "controller not handled");
          }
        },
        stabilize.controller);
  }
  commanded_ = twist_;
  twist_ = saturate(commanded_, spec_.limits);
  if (halted_) twist_ = commanded_ = Twist{};
  computed_ = true;
  return twist_;
}

void LeaderModel::advance() {
  assert(computed_ && "advance() after compute()");
  pose_ = integrate(pose_, twist_, dt_);
  if (!halted_) {
    if (xi_) *xi_ = tracking::step(*xi_, xi_output_, dt_);
    if (x_d_) *x_d_ = posture::step(*x_d_, x_d_output_, dt_);
  }
  computed_ = false;
  ++k_;
}

std::optional<double> LeaderModel::xi() const {
  if (xi_) return xi_->xi;
  if (x_d_) return x_d_->x_d;
  return std::nullopt;
}

double LeaderModel::position_error() const {
  return std::hypot(pose_.x - desired_.x, pose_.y - desired_.y);
}

TraceRow LeaderModel::row() const {
  TraceRow r;
  r.k = k_;
  r.t = static_cast<double>(k_) * dt_;
  r.pose = pose_;
  r.twist = twist_;
  if (spec_.limits.any()) r.commanded = commanded_;
  r.xi = xi();
  r.ref = Point{desired_.x, desired_.y};
  r.position_error = position_error();
  return r;
}

// ---------------------------------------------------------------------------
// Follower

FollowerModel::FollowerModel(const FollowerSpec& spec, double dt)
    : spec_(spec), dt_(dt), leaders_(leaders_of(spec)), pose_(spec.initial_pose) {}

double FollowerModel::d() const {
  if (const auto* sbc = std::get_if<SbcLaw>(&spec_.law)) return sbc->target.d;
  return std::get<SscLaw>(spec_.law).target.d;
}

formation::SbcTarget FollowerModel::sbc_target_at(double t) const {
  formation::SbcTarget target = std::get<SbcLaw>(spec_.law).target;
  for (const auto& e : spec_.schedule) {
    if (e.t > t) break;
    if (e.l_d) target.l_d = *e.l_d;
    if (e.phi_d) target.phi_d = *e.phi_d;
  }
  return target;
}

formation::SscTarget FollowerModel::ssc_target_at(double t) const {
  formation::SscTarget target = std::get<SscLaw>(spec_.law).target;
  for (const auto& e : spec_.schedule) {
    if (e.t > t) break;
    if (e.l_1d) target.l_1d = *e.l_1d;
    if (e.l_2d) target.l_2d = *e.l_2d;
  }
  return target;
}

Twist FollowerModel::compute(long k, std::span<const formation::RobotState> leaders) {
  assert(k == k_ && !computed_ && "compute() once per step, steps in order");
  assert(leaders.size() == leaders_.size());
  const double t = static_cast<double>(k) * dt_;
  leader_poses_.clear();
  for (const auto& l : leaders) leader_poses_.push_back(l.pose);
  if (const auto* sbc = std::get_if<SbcLaw>(&spec_.law)) {
    commanded_ = formation::sbc(leaders[0], pose_, sbc_target_at(t), sbc->gains);
  } else {
    const auto& ssc = std::get<SscLaw>(spec_.law);
    commanded_ = formation::ssc(leaders[0], leaders[1], pose_, ssc_target_at(t), ssc.gains);
  }
  twist_ = saturate(commanded_, spec_.limits);
  computed_ = true;
  return twist_;
}

void FollowerModel::advance() {
  assert(computed_ && "advance() after compute()");
  pose_ = integrate(pose_, twist_, dt_);
  computed_ = false;
  ++k_;
}

void FollowerModel::restart(long k, const Pose& pose) {
  k_ = k;
  pose_ = pose;
  computed_ = false;
}

void FollowerModel::observe(long k, const Pose& pose, const Twist& twist,
                            std::span<const formation::RobotState> leaders,
                            const std::optional<Twist>& commanded) {
  assert(leaders.size() == leaders_.size());
  k_ = k;
  pose_ = pose;
  twist_ = twist;
  commanded_ = commanded.value_or(twist);
  leader_poses_.clear();
  for (const auto& l : leaders) leader_poses_.push_back(l.pose);
  computed_ = true;
}

Point FollowerModel::formation_point(std::span<const Pose> leaders) const {
  return formation_point(leaders, formation::castor_point(pose_, d()));
}

Point FollowerModel::formation_point(std::span<const Pose> leaders, Point castor) const {
  assert(leaders.size() == leaders_.size());
  const double t = static_cast<double>(k_) * dt_;
  if (std::holds_alternative<SbcLaw>(spec_.law)) {
    const auto target = sbc_target_at(t);
    return formation::desired_castor_point(leaders[0], target.l_d, target.phi_d);
  }
  const auto& ssc = std::get<SscLaw>(spec_.law);
  const auto target = ssc_target_at(t);  // a schedule changes l_1d, l_2d, never d
  Point hint = castor;
  if (!ssc.phi_1d && ssc.phi_2d) {
    hint = formation::desired_castor_point(leaders[1], target.l_2d, *ssc.phi_2d);
  }
  return formation::ssc_formation_point(leaders[0], leaders[1], target.l_1d, target.l_2d, hint,
                                        ssc.phi_1d);
}

Pose FollowerModel::ideal_pose(std::span<const Pose> leaders_ideal) const {
  const Point p = formation_point(leaders_ideal);
  const double theta = pose_.theta;
  return Pose{p.x - d() * std::cos(theta), p.y - d() * std::sin(theta), theta};
}

TraceRow FollowerModel::row(std::span<const Pose> leaders_ideal) const {
  return record(leaders_ideal).row;
}

FollowerModel::Record FollowerModel::record(std::span<const Pose> leaders_ideal) const {
  assert(computed_ && "row() after compute()");
  // castor_point(pose_, d) and ideal_pose()'s offset, from one cosine and sine.
  const double d = this->d();
  const double c = std::cos(pose_.theta);
  const double s = std::sin(pose_.theta);
  const Point castor{pose_.x + d * c, pose_.y + d * s};
  Record out{{}, {}, castor};
  TraceRow& r = out.row;
  r.k = k_;
  r.t = static_cast<double>(k_) * dt_;
  r.pose = pose_;
  r.twist = twist_;
  if (spec_.limits.any()) r.commanded = commanded_;
  const Point ref = formation_point(leader_poses_, castor);
  r.ref = ref;
  r.formation_error = formation::distance(castor, ref);
  const Point ideal = formation_point(leaders_ideal, castor);
  r.position_error = formation::distance(castor, ideal);
  const auto sb1 = formation::separation_bearing_to(leader_poses_[0], castor);
  r.sep_1 = sb1.l;
  r.bearing_1 = sb1.phi;
  if (leader_poses_.size() > 1) {
    const auto sb2 = formation::separation_bearing_to(leader_poses_[1], castor);
    r.sep_2 = sb2.l;
    r.bearing_2 = sb2.phi;
  }
  out.ideal_pose = Pose{ideal.x - d * c, ideal.y - d * s, pose_.theta};
  return out;
}

}  // namespace piconet
