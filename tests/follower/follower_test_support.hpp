// What the follower's tests share: the agree a leader would send a scenario's
// first follower.
#pragma once

#include "acl/ontology.hpp"
#include "common/scenario.hpp"

namespace piconet::follower::test {

/// The assignment of `s.followers[0]` as an agree carries it.
inline acl::ontology::Assignment assignment_of(const Scenario& s) {
  acl::ontology::Assignment a;
  a.follower = s.followers[0];
  a.dt = s.dt;
  a.steps = s.steps();
  a.duration = s.duration;
  a.clock = s.clock;
  return a;
}

}  // namespace piconet::follower::test
