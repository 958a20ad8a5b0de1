#include "common/robot_model.hpp"

#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "common/feedforward.hpp"
#include "common/formation/relative.hpp"
#include "common/input_limits.hpp"
#include "common/unicycle.hpp"

namespace piconet {
namespace {

LeaderSpec line_leader(const TrackingController& controller) {
  LeaderSpec spec;
  spec.initial_pose = {0.0, 0.0, 0.0};
  spec.task = TrackingTask{line_trajectory({0.0, 0.0}, {1.0, 0.0}), Direction::kForward, controller,
                           std::nullopt};
  return spec;
}

FollowerSpec sbc_follower(Pose start, double phi_d) {
  FollowerSpec spec;
  spec.name = "f1";
  spec.initial_pose = start;
  SbcLaw law;
  law.leader = "leader";
  law.target = {2.0, phi_d, 1.0};
  spec.law = law;
  return spec;
}

TEST(LeaderModel, StaysOnAReferenceItStartsOn) {
  // A leader starting on a straight reference with the reference's heading
  // and speed has zero error for every law: the feedback terms vanish.
  for (const TrackingController& c : {TrackingController{tracking::ApproximateLinearizationGains{}},
                                      TrackingController{tracking::CascadedGains{}},
                                      TrackingController{tracking::ErrorModelGains{}},
                                      TrackingController{tracking::DynamicFeedbackGains{}}}) {
    LeaderModel leader(line_leader(c), 0.005);
    for (long k = 0; k < 200; ++k) {
      leader.compute(k);
      EXPECT_NEAR(leader.position_error(), 0.0, 1e-12);
      EXPECT_NEAR(leader.twist().v, 1.0, 1e-12);
      EXPECT_NEAR(leader.twist().omega, 0.0, 1e-12);
      leader.advance();
    }
  }
}

TEST(LeaderModel, FromALaterStepItStartsThereWithXiAtThatTimesVd) {
  LeaderSpec spec;
  spec.initial_pose = {0.5, -0.2, 0.1};
  spec.task = TrackingTask{eight_trajectory(), Direction::kForward,
                           tracking::DynamicFeedbackGains{}, std::nullopt};
  // From step 0 it is the ordinary model, to the bit.
  LeaderModel a(spec, 0.005);
  LeaderModel b(spec, 0.005, 0);
  for (long k = 0; k < 50; ++k) {
    a.compute(k);
    b.compute(k);
    ASSERT_EQ(a.row(), b.row()) << k;
    a.advance();
    b.advance();
  }
  LeaderModel later(spec, 0.005, 2000);
  later.compute(2000);
  EXPECT_EQ(later.row().k, 2000);
  EXPECT_EQ(later.row().t, 10.0);
  double theta_d = spec.initial_pose.theta;
  EXPECT_EQ(*later.xi(), feedforward(10.0, eight_trajectory(), Direction::kForward, theta_d).v_d);
  EXPECT_EQ(later.desired_pose().x, eight_trajectory().at(10.0).p.x);
}

TEST(LeaderModel, HaltedItStandsStillWhileItsReferenceGoesOn) {
  LeaderModel leader(line_leader(tracking::DynamicFeedbackGains{}), 0.01);
  for (long k = 0; k < 10; ++k) {
    leader.compute(k);
    leader.advance();
  }
  const Pose at = leader.pose();
  const double xi = *leader.xi();
  leader.halt();
  for (long k = 10; k < 110; ++k) {
    leader.compute(k);
    EXPECT_EQ(leader.twist(), Twist{});
    leader.advance();
  }
  leader.compute(110);
  EXPECT_EQ(leader.pose(), at);
  EXPECT_EQ(*leader.xi(), xi);
  EXPECT_NEAR(leader.desired_pose().x, 1.1, 1e-12);  // the line at 1 m/s, at t = 1.1 s
  EXPECT_NEAR(leader.position_error(), 1.1 - at.x, 1e-12);
}

TEST(LeaderModel, RowHoldsTheReferenceAndTheRecomputedError) {
  LeaderSpec spec;
  spec.initial_pose = {0.5, -0.2, 0.1};
  spec.task = TrackingTask{eight_trajectory(), Direction::kForward,
                           tracking::DynamicFeedbackGains{}, std::nullopt};
  const double dt = 0.01;
  LeaderModel leader(spec, dt);
  // xi(0) = v_d(0) (Table 1): |p'(0)| of Eq. (44) = sqrt(0.5^2 + 0.25^2).
  EXPECT_NEAR(*leader.xi(), std::hypot(0.5, 0.25), 1e-15);
  Pose expected = spec.initial_pose;
  for (long k = 0; k < 50; ++k) {
    leader.compute(k);
    const TraceRow row = leader.row();
    EXPECT_EQ(row.k, k);
    EXPECT_EQ(row.t, static_cast<double>(k) * dt);  // t_k = k dt, never accumulated
    const FlatOutput flat = eight_trajectory().at(row.t);
    ASSERT_TRUE(row.ref.has_value());
    EXPECT_NEAR(row.ref->x, flat.p.x, 1e-15);
    EXPECT_NEAR(row.ref->y, flat.p.y, 1e-15);
    EXPECT_NEAR(*row.position_error, std::hypot(row.pose.x - flat.p.x, row.pose.y - flat.p.y),
                1e-15);
    EXPECT_EQ(row.pose, expected);  // the pose integrated with the held input
    EXPECT_FALSE(row.formation_error.has_value());
    expected = integrate(expected, row.twist, dt);
    leader.advance();
  }
}

TEST(LeaderModel, StaticLawsHaveNoCompensatorState) {
  LeaderModel leader(line_leader(tracking::CascadedGains{}), 0.01);
  EXPECT_FALSE(leader.xi().has_value());
  LeaderSpec posture;
  posture.initial_pose = {-10.0, -10.0, 0.0};
  posture.task = PostureTask{Pose{}, posture::SmoothTimeVaryingGains{}};
  LeaderModel stv(posture, 0.01);
  // x_d(0) is the robot's x in the goal frame (posture::initial_state).
  EXPECT_NEAR(*stv.xi(), -10.0, 1e-12);
  stv.compute(0);
  EXPECT_EQ(stv.desired_pose(), Pose{});
  EXPECT_NEAR(stv.position_error(), std::hypot(10.0, 10.0), 1e-12);
}

TEST(FollowerModel, ScheduleSwitchesTheBearingAtItsTime) {
  FollowerSpec spec = sbc_follower({0, 2.5, 0}, std::numbers::pi / 3);
  spec.schedule = {ScheduleEntry{100.0, std::nullopt, std::numbers::pi + std::numbers::pi / 3,
                                 std::nullopt, std::nullopt},
                   ScheduleEntry{150.0, 3.0, std::nullopt, std::nullopt, std::nullopt}};
  const FollowerModel f(spec, 0.01);
  EXPECT_NEAR(f.sbc_target_at(99.99).phi_d, std::numbers::pi / 3, 0.0);
  EXPECT_NEAR(f.sbc_target_at(100.0).phi_d, std::numbers::pi + std::numbers::pi / 3,
              0.0);  // Eq. (48): t >= 100
  EXPECT_NEAR(f.sbc_target_at(120.0).l_d, 2.0, 0.0);
  EXPECT_NEAR(f.sbc_target_at(150.0).l_d, 3.0, 0.0);
  EXPECT_NEAR(f.sbc_target_at(150.0).phi_d, std::numbers::pi + std::numbers::pi / 3,
              0.0);  // earlier changes persist
}

TEST(FollowerModel, RowValuesRecomputedIndependently) {
  const Pose leader{1.0, 2.0, 0.3};
  const Pose start{0.0, 4.0, -0.2};
  FollowerModel f(sbc_follower(start, std::numbers::pi / 3), 0.01);
  const std::vector<formation::RobotState> given = {{leader, {1.0, 0.1}}};
  f.compute(0, given);
  const Pose ideal_leader{1.5, 2.0, 0.0};
  const std::vector<Pose> ideal = {ideal_leader};
  const TraceRow row = f.row(ideal);
  // Formation point: p_l + l_d (cos(theta_l + phi_d), sin(theta_l + phi_d)).
  const double fx = leader.x + 2.0 * std::cos(leader.theta + std::numbers::pi / 3);
  const double fy = leader.y + 2.0 * std::sin(leader.theta + std::numbers::pi / 3);
  EXPECT_NEAR(row.ref->x, fx, 1e-15);
  EXPECT_NEAR(row.ref->y, fy, 1e-15);
  const double cx = start.x + std::cos(start.theta);  // castor point, d = 1
  const double cy = start.y + std::sin(start.theta);
  EXPECT_NEAR(*row.formation_error, std::hypot(cx - fx, cy - fy), 1e-15);
  const double ix = ideal_leader.x + 2.0 * std::cos(std::numbers::pi / 3);
  const double iy = ideal_leader.y + 2.0 * std::sin(std::numbers::pi / 3);
  EXPECT_NEAR(*row.position_error, std::hypot(cx - ix, cy - iy), 1e-15);
  EXPECT_NEAR(*row.sep_1, std::hypot(cx - leader.x, cy - leader.y), 1e-15);
  EXPECT_NEAR(*row.bearing_1, wrap_angle(std::atan2(cy - leader.y, cx - leader.x) - leader.theta),
              1e-15);
  EXPECT_FALSE(row.sep_2.has_value());
  EXPECT_FALSE(row.xi.has_value());
  // A mirror fed the reported state (as the leader process records a remote
  // follower) gives the same row, bit for bit.
  FollowerModel mirror(sbc_follower({9.0, 9.0, 9.0}, std::numbers::pi / 3), 0.01);
  const std::vector<formation::RobotState> leader_states = {{leader, Twist{}}};
  mirror.observe(0, f.state().pose, f.state().twist, leader_states);
  EXPECT_EQ(mirror.row(ideal), row);
  // The ideal pose puts the castor point on the ideal formation point.
  const Point c = formation::castor_point(f.ideal_pose(ideal), 1.0);
  EXPECT_NEAR(c.x, ix, 1e-15);
  EXPECT_NEAR(c.y, iy, 1e-15);
}

TEST(FollowerModel, HoldsAFormationItStartsIn) {
  // The leader drives straight at 1 m/s; the follower starts with its castor
  // point on the formation point and the leader's heading: the formation
  // error stays at rounding level (the law's output error obeys z' = -K z).
  const double dt = 0.01;
  Pose leader{0.0, 0.0, 0.0};
  const Twist u_l{1.0, 0.0};
  const Point p = formation::desired_castor_point(leader, 2.0, 2 * std::numbers::pi / 3);
  FollowerModel f(sbc_follower({p.x - 1.0, p.y, 0.0}, 2 * std::numbers::pi / 3), dt);
  for (long k = 0; k < 500; ++k) {
    const std::vector<formation::RobotState> given = {{leader, u_l}};
    f.compute(k, given);
    const std::vector<Pose> ideal = {leader};
    EXPECT_NEAR(*f.row(ideal).formation_error, 0.0, 1e-9);
    f.advance();
    leader = integrate(leader, u_l, dt);
  }
}

TEST(FollowerModel, SscFormationPointIsAtBothSeparations) {
  FollowerSpec spec;
  spec.name = "f2";
  spec.initial_pose = {-3.0, 0.5, 0.0};
  spec.law =
      SscLaw{"leader", "f1", {2.0, 2.5, 1.0, 1e-3}, {}, 4 * std::numbers::pi / 3, std::nullopt};
  FollowerModel f(spec, 0.01);
  EXPECT_EQ(f.leaders(), (std::vector<std::string>{"leader", "f1"}));
  const Pose r1{0.0, 0.0, 0.0};
  const Pose r2{0.0, 1.732, 0.0};
  const std::vector<formation::RobotState> given = {{r1, {1, 0}}, {r2, {1, 0}}};
  f.compute(0, given);
  const std::vector<Pose> poses = {r1, r2};
  const Point p = f.formation_point(poses);
  EXPECT_NEAR(std::hypot(p.x - r1.x, p.y - r1.y), 2.0, 1e-12);
  EXPECT_NEAR(std::hypot(p.x - r2.x, p.y - r2.y), 2.5, 1e-12);
  EXPECT_LT(p.x, 0.0);  // the intersection on the side of phi_1d = 240 deg
  const TraceRow row = f.row(poses);
  EXPECT_TRUE(row.sep_2.has_value());
  EXPECT_TRUE(row.bearing_2.has_value());
  EXPECT_NEAR(*row.position_error, *row.formation_error, 0.0);  // leaders on their ideal
}

TEST(FollowerModel, RecordIsRowIdealPoseAndCastorPointAtOnce) {
  // The Recorder's one call per step gives what row(), ideal_pose() and
  // castor_point() give, bit for bit: SBC, and SSC both with phi_1d and with
  // the nearest intersection (the castor point as the hint).
  FollowerSpec ssc_phi;
  ssc_phi.name = "f2";
  ssc_phi.initial_pose = {-3.0, 0.5, 0.3};
  ssc_phi.law =
      SscLaw{"leader", "f1", {2.0, 2.5, 1.0, 1e-3}, {}, 4 * std::numbers::pi / 3, std::nullopt};
  FollowerSpec ssc_nearest = ssc_phi;
  std::get<SscLaw>(ssc_nearest.law).phi_1d = std::nullopt;
  std::mt19937_64 rng(12);
  std::uniform_real_distribution<double> jitter(-0.3, 0.3);
  for (const FollowerSpec& spec : {sbc_follower({-2.5, 0.7, 0.2}, 2.5), ssc_phi, ssc_nearest}) {
    FollowerModel f(spec, 0.01);
    for (long k = 0; k < 20; ++k) {
      const Pose r1{0.1 * static_cast<double>(k), jitter(rng), jitter(rng)};
      const Pose r2{jitter(rng), 1.732 + jitter(rng), jitter(rng)};
      std::vector<formation::RobotState> given = {{r1, {1, 0.1}}};
      std::vector<Pose> ideal = {Pose{r1.x + jitter(rng), r1.y, r1.theta}};
      if (f.leaders().size() > 1) {
        given.push_back({r2, {0.9, -0.1}});
        ideal.push_back(Pose{r2.x, r2.y + jitter(rng), r2.theta});
      }
      f.compute(k, given);
      const FollowerModel::Record r = f.record(ideal);
      EXPECT_EQ(r.row, f.row(ideal)) << spec.name << " k = " << k;
      EXPECT_EQ(r.ideal_pose, f.ideal_pose(ideal)) << spec.name << " k = " << k;
      const Point castor = formation::castor_point(f.pose(), f.d());
      EXPECT_EQ(r.castor, castor);
      // The row's own values against the public pieces they are made of.
      EXPECT_EQ(*r.row.position_error, formation::distance(castor, f.formation_point(ideal)));
      const auto sb1 = formation::separation_bearing(given[0].pose, f.pose(), f.d());
      EXPECT_EQ(*r.row.sep_1, sb1.l);
      EXPECT_EQ(*r.row.bearing_1, sb1.phi);
      f.advance();
    }
  }
}

TEST(FollowerModel, ObserveReproducesTheRowOfAComputedStep) {
  // The leader process records a follower that runs elsewhere by observe():
  // given the pose, input and leaders' states that follower had, row() and
  // ideal_pose() are those of the follower's own model, bit for bit.
  const double dt = 0.01;
  LeaderModel leader(line_leader(tracking::DynamicFeedbackGains{}), dt);
  FollowerModel follower(sbc_follower({-2.5, 0.7, 0.2}, 2.5), dt);
  FollowerModel observer(sbc_follower({0.0, 0.0, 0.0}, 2.5), dt);
  for (long k = 0; k < 50; ++k) {
    leader.compute(k);
    const std::vector<formation::RobotState> given = {leader.state()};
    const std::vector<Pose> ideal = {leader.desired_pose()};
    follower.compute(k, given);
    observer.observe(k, follower.pose(), follower.twist(), given);
    EXPECT_EQ(observer.row(ideal), follower.row(ideal)) << "k = " << k;
    EXPECT_EQ(observer.ideal_pose(ideal), follower.ideal_pose(ideal)) << "k = " << k;
    leader.advance();
    follower.advance();
  }
}

TEST(FollowerModel, LimitedRowsHoldTheCommandAndObserveReproducesThem) {
  // A follower with limits, far from its formation point: the law commands
  // more than the robot may apply. Each row holds the law's command next to
  // the applied input; an observer given the command only where the limits
  // changed it (what the follower process sends) writes the same rows.
  const double dt = 0.01;
  LeaderModel leader(line_leader(tracking::DynamicFeedbackGains{}), dt);
  FollowerSpec spec = sbc_follower({-6.0, 4.0, 2.0}, 2.5);
  spec.limits = InputLimits{1.5, 1.0};
  FollowerModel follower(spec, dt);
  FollowerModel observer(spec, dt);
  FollowerModel unlimited(sbc_follower({-6.0, 4.0, 2.0}, 2.5), dt);
  int changed = 0;
  for (long k = 0; k < 1500; ++k) {
    leader.compute(k);
    const std::vector<formation::RobotState> given = {leader.state()};
    const std::vector<Pose> ideal = {leader.desired_pose()};
    const Twist u = follower.compute(k, given);
    unlimited.restart(k, follower.pose());
    const Twist law = unlimited.compute(k, given);  // the law alone, same pose
    const TraceRow row = follower.row(ideal);
    ASSERT_TRUE(row.commanded.has_value());
    EXPECT_EQ(*row.commanded, law) << "k = " << k;
    EXPECT_EQ(follower.commanded(), law);
    EXPECT_EQ(row.twist, u);
    EXPECT_EQ(row.twist, saturate(law, spec.limits));
    EXPECT_EQ(row.at_limit(), law != u);
    changed += row.at_limit();
    const std::optional<Twist> sent = law != u ? std::optional<Twist>(law) : std::nullopt;
    observer.observe(k, follower.pose(), u, given, sent);
    EXPECT_EQ(observer.row(ideal), row) << "k = " << k;
    EXPECT_FALSE(unlimited.row(ideal).commanded.has_value());  // no limits, no column
    leader.advance();
    follower.advance();
  }
  EXPECT_GT(changed, 10);    // the limits acted
  EXPECT_LT(changed, 1500);  // and let go once the follower came close
}

TEST(FollowerModel, RestartContinuesFromTheGivenPose) {
  const double dt = 0.01;
  FollowerModel follower(sbc_follower({-2.5, 0.7, 0.2}, 2.5), dt);
  const Pose there{1.0, -1.0, 0.5};
  follower.restart(7, there);
  EXPECT_EQ(follower.step(), 7);
  EXPECT_EQ(follower.pose(), there);
  const std::vector<formation::RobotState> given = {{{3.0, 0.0, 0.0}, {1.0, 0.0}}};
  const Twist u = follower.compute(7, given);
  follower.advance();
  const Pose expected = integrate(there, u, dt);
  EXPECT_NEAR(follower.pose().x, expected.x, 1e-15);
  EXPECT_NEAR(follower.pose().y, expected.y, 1e-15);
  EXPECT_NEAR(follower.pose().theta, expected.theta, 1e-15);
  EXPECT_EQ(follower.step(), 8);
}

}  // namespace
}  // namespace piconet
