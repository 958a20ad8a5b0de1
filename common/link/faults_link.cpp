#include "common/link/faults_link.hpp"

#include <algorithm>

#include "common/link/seeded_uniform.hpp"

namespace piconet::link {

FaultsLink::FaultsLink(const FaultsLinkSpec& spec, std::uint64_t seed)
    : spec_(spec), engine_(seed) {}

bool FaultsLink::disconnected(double from, double to) const {
  for (const auto& d : spec_.disconnects) {
    if (from < d.to && to >= d.from) return true;
  }
  return false;
}

FaultsLink::Outcome FaultsLink::send(Way way, double sent, std::size_t bytes) {
  const double u_loss = uniform01(engine_);
  const double u_jitter = uniform01(engine_);
  const auto w = static_cast<std::size_t>(way);
  const double start = std::max(sent, free_[w]);
  const double tx = spec_.bandwidth ? static_cast<double>(bytes) / *spec_.bandwidth : 0.0;
  const double arrival = start + tx + spec_.delay + spec_.jitter * u_jitter;
  Outcome out;
  if (disconnected(start, start)) return out;  // not transmitted
  free_[w] = start + tx;
  out.busy = tx;
  const double loss = way == Way::kDown ? spec_.loss_down : spec_.loss_up;
  if (u_loss < loss || disconnected(start, arrival)) return out;
  out.arrival = arrival;
  return out;
}

}  // namespace piconet::link
