// validate(FollowerSpec, path): every rule of a follower's own fields, each
// with its message. The scenario reader and the follower reading an agree
// both call it, so these are the rules of both (tests/common/
// scenario_json_test.cpp checks that the reader reports them with its paths).
#include <functional>
#include <limits>
#include <numbers>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "common/scenario.hpp"

namespace piconet {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNan = std::numeric_limits<double>::quiet_NaN();

/// A valid SBC follower (paper Eq. 47: l_d = 2d).
FollowerSpec sbc_follower() {
  FollowerSpec f;
  f.name = "f1";
  f.initial_pose = {0.0, 2.5, 0.0};
  SbcLaw law;
  law.leader = "leader";
  law.target = {2.0, std::numbers::pi / 3, 1.0};
  law.gains = {1.0, 1.0};
  f.law = law;
  return f;
}

/// A valid SSC follower (paper Eq. 49: l_1d = l_2d = 2d).
FollowerSpec ssc_follower() {
  FollowerSpec f;
  f.name = "f2";
  f.initial_pose = {-3.0, 0.5, 0.0};
  SscLaw law;
  law.leader_1 = "leader";
  law.leader_2 = "f1";
  law.target = {2.0, 2.0, 1.0, 1e-3};
  law.phi_1d = 4 * std::numbers::pi / 3;
  f.law = law;
  return f;
}

/// Schedule entries by field name (t, then what changes).
ScheduleEntry change(double t) {
  ScheduleEntry e;
  e.t = t;
  return e;
}
ScheduleEntry change_l_d(double t, double l_d) {
  ScheduleEntry e = change(t);
  e.l_d = l_d;
  return e;
}
ScheduleEntry change_phi_d(double t, double phi_d) {
  ScheduleEntry e = change(t);
  e.phi_d = phi_d;
  return e;
}
ScheduleEntry change_l_1d(double t, double l_1d) {
  ScheduleEntry e = change(t);
  e.l_1d = l_1d;
  return e;
}
ScheduleEntry change_l_2d(double t, double l_2d) {
  ScheduleEntry e = change(t);
  e.l_2d = l_2d;
  return e;
}

SbcLaw& sbc(FollowerSpec& f) { return std::get<SbcLaw>(f.law); }
SscLaw& ssc(FollowerSpec& f) { return std::get<SscLaw>(f.law); }

/// The message validate(f, path) throws, "" when it passes.
std::string error_of(const FollowerSpec& f, const std::string& path = "followers[1]") {
  try {
    validate(f, path);
  } catch (const ScenarioError& e) {
    return e.what();
  }
  return "";
}

/// The message for a change of a valid follower.
std::string error_after(FollowerSpec f, const std::function<void(FollowerSpec&)>& change) {
  change(f);
  return error_of(f);
}

TEST(FollowerValidation, AValidFollowerPasses) {
  EXPECT_EQ(error_of(sbc_follower()), "");
  EXPECT_EQ(error_of(ssc_follower()), "");
  FollowerSpec f = sbc_follower();
  f.schedule = {change_l_d(10.0, 2.5), change_phi_d(20.0, 1.0)};
  f.limits = {1.5, 2.0};
  EXPECT_EQ(error_of(f), "");
  FollowerSpec g = ssc_follower();
  g.schedule = {change_l_1d(5.0, 2.5), change_l_2d(6.0, 3.0)};
  EXPECT_EQ(error_of(g), "");
}

TEST(FollowerValidation, PathPrefixesTheFieldAndIsKeptInTheError) {
  FollowerSpec f = sbc_follower();
  sbc(f).gains.k_1 = -2.0;  // the case: a leader sends k_1 = -2
  try {
    validate(f, "agree");
    ADD_FAILURE() << "no error";
  } catch (const ScenarioError& e) {
    EXPECT_STREQ(e.what(), "agree.controller.gains.k_1 = -2: must be > 0");
    EXPECT_EQ(e.path(), "agree.controller.gains.k_1");
  }
  EXPECT_EQ(error_of(f, "followers[1]"), "followers[1].controller.gains.k_1 = -2: must be > 0");
  EXPECT_EQ(error_of(f, ""), "controller.gains.k_1 = -2: must be > 0");
}

TEST(FollowerValidation, Name) {
  EXPECT_EQ(error_after(sbc_follower(), [](auto& f) { f.name = "f 1"; }),
            "followers[1].name = \"f 1\": must be 1 to 32 characters of A-Z a-z 0-9 _ -, "
            "starting with a letter");
  EXPECT_EQ(error_after(sbc_follower(), [](auto& f) { f.name = ""; }),
            "followers[1].name = \"\": must be 1 to 32 characters of A-Z a-z 0-9 _ -, starting "
            "with a letter");
  EXPECT_EQ(error_after(sbc_follower(), [](auto& f) { f.name = "1f"; }).substr(0, 30),
            "followers[1].name = \"1f\": must");
  EXPECT_EQ(error_after(sbc_follower(), [](auto& f) { f.name = std::string(33, 'a'); }),
            "followers[1].name = \"" + std::string(33, 'a') +
                "\": must be 1 to 32 characters of A-Z a-z 0-9 _ -, starting with a letter");
  EXPECT_EQ(error_after(sbc_follower(), [](auto& f) { f.name = std::string(32, 'a'); }), "");
}

TEST(FollowerValidation, InitialPoseFinite) {
  EXPECT_EQ(error_after(sbc_follower(), [](auto& f) { f.initial_pose.x = kInf; }),
            "followers[1].initial_pose.x = inf: must be finite");
  EXPECT_EQ(error_after(sbc_follower(), [](auto& f) { f.initial_pose.y = kNan; }),
            "followers[1].initial_pose.y = nan: must be finite");
  EXPECT_EQ(error_after(sbc_follower(), [](auto& f) { f.initial_pose.theta = -kInf; }),
            "followers[1].initial_pose.theta = -inf: must be finite");
}

TEST(FollowerValidation, LeaderNames) {
  EXPECT_EQ(error_after(sbc_follower(), [](auto& f) { sbc(f).leader = "a b"; }),
            "followers[1].controller.leader = \"a b\": must be 1 to 32 characters of A-Z a-z "
            "0-9 _ -, starting with a letter");
  EXPECT_EQ(error_after(ssc_follower(), [](auto& f) { ssc(f).leader_1 = ""; }).substr(0, 49),
            "followers[1].controller.leader_1 = \"\": must be 1 ");
  EXPECT_EQ(error_after(ssc_follower(), [](auto& f) { ssc(f).leader_2 = "-x"; }).substr(0, 51),
            "followers[1].controller.leader_2 = \"-x\": must be 1 ");
}

TEST(FollowerValidation, SscLeadersAreTwoDifferentRobots) {
  EXPECT_EQ(error_after(ssc_follower(), [](auto& f) { ssc(f).leader_2 = "leader"; }),
            "followers[1].controller.leader_2 = \"leader\": must differ from leader_1");
}

TEST(FollowerValidation, CastorOffsetPositive) {
  // The case: a leader sends d = 0.
  EXPECT_EQ(error_after(sbc_follower(), [](auto& f) { sbc(f).target.d = 0.0; }),
            "followers[1].controller.target.d = 0: must be > 0");
  EXPECT_EQ(error_after(ssc_follower(), [](auto& f) { ssc(f).target.d = -0.5; }),
            "followers[1].controller.target.d = -0.5: must be > 0");
  EXPECT_EQ(error_after(sbc_follower(), [](auto& f) { sbc(f).target.d = kInf; }),
            "followers[1].controller.target.d = inf: must be finite");
}

TEST(FollowerValidation, TargetSeparationsAtLeastTwoD) {
  EXPECT_EQ(error_after(sbc_follower(), [](auto& f) { sbc(f).target.l_d = 1.5; }),
            "followers[1].controller.target.l_d = 1.5: must be >= 2 d = 2 (collision limit of "
            "paper section 2)");
  // A larger d with the default separation: the same rule, whatever set the value.
  EXPECT_EQ(error_after(sbc_follower(), [](auto& f) { sbc(f).target.d = 1.5; }),
            "followers[1].controller.target.l_d = 2: must be >= 2 d = 3 (collision limit of "
            "paper section 2)");
  EXPECT_EQ(error_after(ssc_follower(), [](auto& f) { ssc(f).target.l_1d = 1.0; }),
            "followers[1].controller.target.l_1d = 1: must be >= 2 d = 2 (collision limit of "
            "paper section 2)");
  EXPECT_EQ(error_after(ssc_follower(), [](auto& f) { ssc(f).target.l_2d = 1.9; }),
            "followers[1].controller.target.l_2d = 1.9: must be >= 2 d = 2 (collision limit of "
            "paper section 2)");
  EXPECT_EQ(error_after(sbc_follower(), [](auto& f) { sbc(f).target.l_d = kInf; }),
            "followers[1].controller.target.l_d = inf: must be finite");
}

TEST(FollowerValidation, MinSinStrictlyBetweenZeroAndOne) {
  const std::vector<std::pair<double, std::string>> cases = {
      {0.0, "0"}, {1.0, "1"}, {-1e-3, "-0.001"}, {2.0, "2"}, {kNan, "nan"}};
  for (const auto& [m, shown] : cases) {
    FollowerSpec f = ssc_follower();
    ssc(f).target.min_sin = m;
    EXPECT_EQ(error_of(f),
              "followers[1].controller.target.min_sin = " + shown + ": must be > 0 and < 1");
  }
  EXPECT_EQ(error_after(ssc_follower(), [](auto& f) { ssc(f).target.min_sin = 0.999; }), "");
}

TEST(FollowerValidation, BearingsFinite) {
  EXPECT_EQ(error_after(sbc_follower(), [](auto& f) { sbc(f).target.phi_d = kNan; }),
            "followers[1].controller.target.phi_d = nan: must be finite");
  EXPECT_EQ(error_after(ssc_follower(), [](auto& f) { ssc(f).phi_1d = kInf; }),
            "followers[1].controller.target.phi_1d = inf: must be finite");
  EXPECT_EQ(error_after(ssc_follower(), [](auto& f) { ssc(f).phi_2d = -kInf; }),
            "followers[1].controller.target.phi_2d = -inf: must be finite");
}

TEST(FollowerValidation, GainsPositive) {
  EXPECT_EQ(error_after(sbc_follower(), [](auto& f) { sbc(f).gains.k_1 = -2.0; }),
            "followers[1].controller.gains.k_1 = -2: must be > 0");
  EXPECT_EQ(error_after(sbc_follower(), [](auto& f) { sbc(f).gains.k_2 = 0.0; }),
            "followers[1].controller.gains.k_2 = 0: must be > 0");
  EXPECT_EQ(error_after(ssc_follower(), [](auto& f) { ssc(f).gains.k_1 = kNan; }),
            "followers[1].controller.gains.k_1 = nan: must be > 0");
  EXPECT_EQ(error_after(ssc_follower(), [](auto& f) { ssc(f).gains.k_2 = kInf; }),
            "followers[1].controller.gains.k_2 = inf: must be finite");
}

TEST(FollowerValidation, ScheduleTimeNotNegative) {
  FollowerSpec f = sbc_follower();
  f.schedule = {change_l_d(-1.0, 3.0)};
  EXPECT_EQ(error_of(f), "followers[1].schedule[0].t = -1: must be >= 0");
  f.schedule = {change_l_d(kNan, 3.0)};
  EXPECT_EQ(error_of(f), "followers[1].schedule[0].t = nan: must be >= 0");
  f.schedule = {change_l_d(kInf, 3.0)};
  EXPECT_EQ(error_of(f), "followers[1].schedule[0].t = inf: must be finite");
  f.schedule = {change_l_d(0.0, 3.0)};
  EXPECT_EQ(error_of(f), "");
}

TEST(FollowerValidation, ScheduleTimesIncrease) {
  FollowerSpec f = sbc_follower();
  f.schedule = {change_l_d(5.0, 3.0), change_l_d(5.0, 4.0)};
  EXPECT_EQ(error_of(f),
            "followers[1].schedule[1].t = 5: must be later than the previous entry's t");
  f.schedule = {change_l_d(5.0, 3.0), change_l_d(4.0, 4.0)};
  EXPECT_EQ(error_of(f),
            "followers[1].schedule[1].t = 4: must be later than the previous entry's t");
}

TEST(FollowerValidation, ScheduleHasOnlyTheLawsFields) {
  // The case: a schedule entry for the other law.
  FollowerSpec f = sbc_follower();
  f.schedule = {change_l_1d(1.0, 3.0)};
  EXPECT_EQ(error_of(f), "followers[1].schedule[0].l_1d = 3: applies to \"ssc\" followers only");
  f.schedule = {change_l_d(1.0, 2.5)};
  f.schedule[0].l_2d = 3.0;
  EXPECT_EQ(error_of(f), "followers[1].schedule[0].l_2d = 3: applies to \"ssc\" followers only");
  FollowerSpec g = ssc_follower();
  g.schedule = {change_phi_d(1.0, 1.0)};
  EXPECT_EQ(error_of(g), "followers[1].schedule[0].phi_d = 1: applies to \"sbc\" followers only");
  g.schedule = {change_l_1d(1.0, 3.0)};
  g.schedule[0].l_d = 2.5;
  EXPECT_EQ(error_of(g), "followers[1].schedule[0].l_d = 2.5: applies to \"sbc\" followers only");
}

TEST(FollowerValidation, ScheduleEntryChangesSomething) {
  FollowerSpec f = sbc_follower();
  f.schedule = {change(1.0)};
  EXPECT_EQ(error_of(f), "followers[1].schedule[0]: must change \"l_d\" or \"phi_d\"");
  FollowerSpec g = ssc_follower();
  g.schedule = {change(1.0)};
  EXPECT_EQ(error_of(g), "followers[1].schedule[0]: must change \"l_1d\" or \"l_2d\"");
}

TEST(FollowerValidation, ScheduleSeparationsAtLeastTwoD) {
  FollowerSpec f = sbc_follower();
  f.schedule = {change_l_d(1.0, 1.0)};
  EXPECT_EQ(error_of(f),
            "followers[1].schedule[0].l_d = 1: must be >= 2 d = 2 (collision limit of paper "
            "section 2)");
  FollowerSpec g = ssc_follower();
  g.schedule = {change_l_1d(1.0, 2.0)};
  g.schedule[0].l_2d = 1.5;
  EXPECT_EQ(error_of(g),
            "followers[1].schedule[0].l_2d = 1.5: must be >= 2 d = 2 (collision limit of paper "
            "section 2)");
  f.schedule = {change_phi_d(1.0, kNan)};
  EXPECT_EQ(error_of(f), "followers[1].schedule[0].phi_d = nan: must be finite");
}

TEST(FollowerValidation, LimitsPositive) {
  EXPECT_EQ(error_after(sbc_follower(), [](auto& f) { f.limits.v_max = -1.0; }),
            "followers[1].limits.v_max = -1: must be > 0");
  EXPECT_EQ(error_after(sbc_follower(), [](auto& f) { f.limits.omega_max = 0.0; }),
            "followers[1].limits.omega_max = 0: must be > 0");
  EXPECT_EQ(error_after(sbc_follower(), [](auto& f) { f.limits.omega_max = kInf; }),
            "followers[1].limits.omega_max = inf: must be finite");
}

TEST(ScenarioErrorOfField, PutsTheStructPathBeforeTheField) {
  const ScenarioError e =
      ScenarioError::of_field("leader.controller.gains", "k_p1 = -1: must be > 0");
  EXPECT_STREQ(e.what(), "leader.controller.gains.k_p1 = -1: must be > 0");
  EXPECT_EQ(e.path(), "leader.controller.gains.k_p1");
  const ScenarioError whole = ScenarioError::of_field("p", "something odd");
  EXPECT_STREQ(whole.what(), "p: something odd");
  EXPECT_EQ(whole.path(), "p");
}

}  // namespace
}  // namespace piconet
