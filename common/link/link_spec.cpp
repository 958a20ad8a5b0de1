#include "common/link/link_spec.hpp"

#include <cassert>

namespace piconet {

BtPacketInfo packet_info(BtPacket type) {
  // Bluetooth Core Specification, baseband chapter: ACL packet types, their
  // slots and maximum user payload (the payload header not counted).
  switch (type) {
    case BtPacket::kDM1:
      return {"DM1", 1, 17};
    case BtPacket::kDH1:
      return {"DH1", 1, 27};
    case BtPacket::kDM3:
      return {"DM3", 3, 121};
    case BtPacket::kDH3:
      return {"DH3", 3, 183};
    case BtPacket::kDM5:
      return {"DM5", 5, 224};
    case BtPacket::kDH5:
      return {"DH5", 5, 339};
  }
  assert(false && "packet type not handled");
  return {"?", 1, 0};
}

std::string link_model_name(const LinkSpec& link) {
  if (std::holds_alternative<IdealLink>(link)) return "ideal";
  if (std::holds_alternative<FaultsLinkSpec>(link)) return "faults";
  return "bluetooth-br";
}

std::string stale_policy_name(StalePolicy policy) {
  switch (policy) {
    case StalePolicy::kHold:
      return "hold";
    case StalePolicy::kBrake:
      return "brake";
    case StalePolicy::kExtrapolate:
      return "extrapolate";
  }
  return "?";
}

std::string stale_action_name(StaleAction action) {
  switch (action) {
    case StaleAction::kHold:
      return "hold";
    case StaleAction::kBrake:
      return "brake";
    case StaleAction::kExtrapolate:
      return "extrapolate";
    case StaleAction::kFresh:
      return "fresh";
    case StaleAction::kWaiting:
      return "waiting";
  }
  return "?";
}

StaleAction stale_action_of(StalePolicy policy) {
  switch (policy) {
    case StalePolicy::kHold:
      return StaleAction::kHold;
    case StalePolicy::kBrake:
      return StaleAction::kBrake;
    case StalePolicy::kExtrapolate:
      return StaleAction::kExtrapolate;
  }
  return StaleAction::kBrake;
}

}  // namespace piconet
