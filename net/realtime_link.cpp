#include "net/realtime_link.hpp"

#include "common/error_stats.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include <boost/asio/error.hpp>

namespace piconet::net {

/// One session's layer: ideal until bound to a link and while the models
/// are not running.
class RealtimeLinks::Port final : public LinkLayer {
 public:
  explicit Port(std::weak_ptr<RealtimeLinks> links) : links_(std::move(links)) {}

  void on_send(std::string body, std::size_t frame_bytes, const Forward& forward) override {
    pass(link::Way::kDown, std::move(body), frame_bytes, forward);
  }
  void on_receive(std::string body, std::size_t frame_bytes, const Forward& forward) override {
    pass(link::Way::kUp, std::move(body), frame_bytes, forward);
  }
  void bind(std::size_t i) { link_ = i; }

 private:
  void pass(link::Way way, std::string body, std::size_t frame_bytes, const Forward& forward) {
    const auto links = links_.lock();
    if (!links || !link_ || !links->running_ || links->models_.ideal(*link_)) {
      return forward(std::move(body));
    }
    links->offer(*link_, way, std::move(body), frame_bytes, forward);
  }

  std::weak_ptr<RealtimeLinks> links_;
  std::optional<std::size_t> link_;
};

namespace {

nlohmann::json latency(const RealtimeWayStats& w, double LatencySample::*which, double sum,
                       double max) {
  std::vector<double> kept;
  kept.reserve(w.samples.size());
  for (const auto& s : w.samples) kept.push_back(s.*which);
  return {{"mean", w.delivered > 0 ? sum / static_cast<double>(w.delivered) : 0.0},
          {"p99", percentile(std::move(kept), 99)},
          {"max", max}};
}

nlohmann::json way_json(const RealtimeWayStats& w) {
  return {
      {"offered", w.offered},
      {"lost", w.lost},
      {"delivered", w.delivered},
      {"discarded", w.discarded},
      {"model_latency", latency(w, &LatencySample::model, w.model_sum, w.model_max)},
      {"measured_latency", latency(w, &LatencySample::measured, w.measured_sum, w.measured_max)}};
}

}  // namespace

std::shared_ptr<RealtimeLinks> RealtimeLinks::create(const boost::asio::any_io_executor& executor,
                                                     std::vector<LinkSpec> specs) {
  return std::shared_ptr<RealtimeLinks>(new RealtimeLinks(executor, std::move(specs)));
}

RealtimeLinks::RealtimeLinks(const boost::asio::any_io_executor& executor,
                             std::vector<LinkSpec> specs)
    : timer_(executor), models_(std::move(specs)), ways_(models_.size()) {}

RealtimeLinks::~RealtimeLinks() { timer_.cancel(); }

std::shared_ptr<LinkLayer> RealtimeLinks::layer(PeerId peer) {
  for (auto it = ports_.begin(); it != ports_.end();) {  // forget ended sessions
    it = it->second.expired() ? ports_.erase(it) : std::next(it);
  }
  auto port = std::make_shared<Port>(weak_from_this());
  ports_[peer] = port;
  return port;
}

bool RealtimeLinks::bind(PeerId peer, std::size_t i) {
  const auto it = ports_.find(peer);
  if (it == ports_.end() || i >= models_.size()) return false;
  const auto port = it->second.lock();
  if (!port) return false;
  port->bind(i);
  return true;
}

void RealtimeLinks::start() {
  if (running_ || stopped_) return;
  origin_ = Clock::now();
  running_ = true;
}

void RealtimeLinks::stop() {
  running_ = false;
  stopped_ = true;
  ++generation_;
  armed_.reset();
  timer_.cancel();
  for (const auto& [id, h] : held_) ++ways_[h.link][static_cast<std::size_t>(h.way)].discarded;
  held_.clear();
}

double RealtimeLinks::now() const {
  return std::chrono::duration<double>(Clock::now() - origin_).count();
}

void RealtimeLinks::offer(std::size_t i, link::Way way, std::string body, std::size_t frame_bytes,
                          LinkLayer::Forward forward) {
  const auto at = Clock::now();
  const double t = std::chrono::duration<double>(at - origin_).count();
  RealtimeWayStats& w = ways_[i][static_cast<std::size_t>(way)];
  ++w.offered;
  const std::uint64_t id = next_id_++;
  if (!models_.offer(i, way, t, frame_bytes, id)) {
    ++w.lost;
    return;
  }
  held_.emplace(id, Held{i, way, t, at, std::move(body), forward});
  // Never handed on from inside the caller's send or receive (it may be
  // iterating over its followers): the timer does it, at once if due.
  arm();
}

void RealtimeLinks::arm() {
  if (!running_) return;
  const double next = models_.next_time();
  if (!std::isfinite(next)) return;
  const auto expiry =
      origin_ + std::chrono::ceil<Clock::duration>(std::chrono::duration<double>(next));
  if (armed_ && *armed_ <= expiry) return;  // the wait in progress comes first
  armed_ = expiry;
  const std::uint64_t generation = ++generation_;
  timer_.expires_at(expiry);
  timer_.async_wait([weak = weak_from_this(), generation](const boost::system::error_code& ec) {
    const auto self = weak.lock();
    if (!self || ec == boost::asio::error::operation_aborted) return;
    if (generation != self->generation_) return;  // a newer wait was armed
    self->armed_.reset();
    self->run_due();
  });
}

void RealtimeLinks::run_due() {
  if (!running_) return;
  while (models_.next_by(now(), arrivals_)) {
    for (const auto& a : arrivals_) {  // a forward may offer(), which leaves arrivals_ alone
      const auto it = held_.find(a.id);
      if (it == held_.end()) continue;
      Held h = std::move(it->second);
      held_.erase(it);
      record(
          ways_[h.link][static_cast<std::size_t>(h.way)],
          {a.time - h.offered, std::chrono::duration<double>(Clock::now() - h.offered_at).count()});
      h.forward(std::move(h.body));
      if (!running_) return;  // the hand-on ended the run
    }
    // A piconet turn whose packet was lost completes no frame: the loop
    // goes on to the next event.
  }
  arm();
}

void RealtimeLinks::record(RealtimeWayStats& w, const LatencySample& s) {
  ++w.delivered;
  w.model_sum += s.model;
  w.measured_sum += s.measured;
  w.model_max = std::max(w.model_max, s.model);
  w.measured_max = std::max(w.measured_max, s.measured);
  if (w.samples.size() < kKeptLatencySamples) {
    w.samples.push_back(s);
    return;
  }
  // Algorithm R: the n-th sample replaces a kept one with probability k / n.
  const auto n = static_cast<std::uint64_t>(w.delivered);
  if (const std::uint64_t j = reservoir_() % n; j < kKeptLatencySamples) w.samples[j] = s;
}

nlohmann::json RealtimeLinks::summary(const std::vector<std::string>& names) const {
  nlohmann::json out = nlohmann::json::object();
  for (std::size_t i = 0; i < models_.size() && i < names.size(); ++i) {
    const link::LinkStats s = models_.stats(i);
    out[names[i]] = {{"model", link_model_name(models_.spec(i))},
                     {"messages", s.messages},
                     {"lost", s.lost},
                     {"resent", s.resent},
                     {"busy_time", s.busy_time},
                     {"down", way_json(ways_[i][0])},
                     {"up", way_json(ways_[i][1])}};
  }
  return out;
}

}  // namespace piconet::net
