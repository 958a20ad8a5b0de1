#pragma once
// The link models on the wall clock (DESIGN.md section 9): the LinkLayer of
// every follower session of a realtime leader. The same models as a lockstep
// run and simulate() (common/link/link_models.hpp: faults, bluetooth-br),
// fed the wall clock instead of simulated time: a frame offered at t seconds
// after the run's start is handed on at the time the model gives, by ONE
// steady_timer on the sessions' executor, or never (lost).
//
// Which process runs what, and why: the leader runs the models of both
// directions of every link; followers run none.
//   - downlink (leader -> follower): on the leader's send, before the frame
//     is sealed and put on the socket;
//   - uplink (follower -> leader): on the leader's receive, after the MAC
//     check and before the frame reaches the application. The uplink frame
//     has crossed the real transport already (loopback, or a radio that adds
//     its own timing): the model's time starts when the leader reads it.
// One process must hold them all: a `bluetooth-br` piconet is ONE schedule
// (the master polls its slaves in turn, every slave's downlink and uplink
// share the master's slots), and a `faults` link draws loss and jitter for
// both directions from one seeded generator in the order frames are offered.
// A follower process needs no scenario and no model; it gets what the leader
// lets through, when the leader lets it through.
//
// What a model sees: message bodies (never the authentication trailer, see
// net::LinkLayer), so a frame it loses takes no sequence number and a keyed
// piconet stays authenticated; and the bytes the frame takes on the stream
// (header, body, trailer when keyed), which the bandwidth cap and the
// piconet's air time count (bluetooth-br adds L2CAP and RFCOMM headers).
//
// Life of a run: every session gets a layer when it is accepted (layer());
// it carries frames ideally (the join conversation is not modelled) until the
// leader binds it to its follower's link (bind(), when the run starts: the
// same messages a lockstep run models) and start()s the models (t = 0).
// stop() (the run's end) puts every layer back to ideal, so the leader's
// cancel is carried as it is today, and discards the frames still held. A
// follower that joins again on a new session (a rejoin) is bound again; its
// link's model, generator and piconet slot carry on.
//
// Disconnect intervals (faults) lose every frame of both directions whose
// flight meets the interval; the session is NOT closed by the model. The link
// stays silent, so the realtime leader drops the follower after its reply
// timeout (`--reply-timeout`, default 60 s: the link supervision timeout of a
// radio link that is gone), and a follower brakes after stale_after; an
// interval shorter than the reply timeout is a gap the run rides through.

#include <array>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <random>
#include <string>
#include <unordered_map>
#include <vector>

#include <boost/asio/any_io_executor.hpp>
#include <boost/asio/steady_timer.hpp>
#include <nlohmann/json.hpp>

#include "common/link/link_models.hpp"
#include "net/peer_network.hpp"
#include "net/session.hpp"

namespace piconet::net {

/// A delivered frame's added latency [s]: the model's (its arrival time
/// minus the offer time) and the measured one (the steady clock from the
/// offer to the hand-on, timer lateness included).
struct LatencySample {
  double model = 0.0;
  double measured = 0.0;
};

/// Delivered frames kept for the percentiles, per direction of a link: every
/// one up to this many (100 Hz for over 16 minutes), then a uniform sample
/// of them (reservoir sampling), so that a long run's memory stays bounded.
/// Counts, sums and maxima are exact.
inline constexpr std::size_t kKeptLatencySamples = 100'000;

/// One direction of one link on the wall clock, over the run.
struct RealtimeWayStats {
  long offered = 0;    ///< frames given to the model after start()
  long lost = 0;       ///< lost by the model (faults loss, a disconnect)
  long delivered = 0;  ///< handed on
  long discarded = 0;  ///< still held when the models stopped
  double model_sum = 0.0, measured_sum = 0.0;
  double model_max = 0.0, measured_max = 0.0;
  /// In delivery order while delivered <= kKeptLatencySamples.
  std::vector<LatencySample> samples;
};

class RealtimeLinks : public std::enable_shared_from_this<RealtimeLinks> {
 public:
  using Clock = std::chrono::steady_clock;

  /// One spec per follower (common/link/link_models.hpp's link_specs()).
  static std::shared_ptr<RealtimeLinks> create(const boost::asio::any_io_executor& executor,
                                               std::vector<LinkSpec> specs);
  RealtimeLinks(const RealtimeLinks&) = delete;
  RealtimeLinks& operator=(const RealtimeLinks&) = delete;
  ~RealtimeLinks();

  /// The layer of `peer`'s new session (net::HubOptions::make_link); ideal
  /// until bind().
  std::shared_ptr<LinkLayer> layer(PeerId peer);
  /// `peer`'s session carries follower i's link from now on; false when no
  /// layer of that peer is alive.
  bool bind(PeerId peer, std::size_t i);
  /// The models' t = 0 is now.
  void start();
  /// Every layer is ideal from now on; held frames are discarded.
  void stop();

  bool running() const { return running_; }
  /// Seconds since start() on the steady clock.
  double now() const;
  const link::LinkModels& models() const { return models_; }
  const RealtimeWayStats& stats(std::size_t i, link::Way way) const {
    return ways_[i][static_cast<std::size_t>(way)];
  }
  /// summary.json's "links" of a realtime run: per follower (names in link
  /// order) its model, the models' counts (messages, lost, resent,
  /// busy_time) and per direction ("down", "up") offered, lost, delivered,
  /// discarded and the added latency {mean, p99, max} [s] of the model and as
  /// measured.
  nlohmann::json summary(const std::vector<std::string>& names) const;

 private:
  class Port;
  friend class Port;
  RealtimeLinks(const boost::asio::any_io_executor& executor, std::vector<LinkSpec> specs);

  /// A frame of link i offered now; `forward` hands it on.
  void offer(std::size_t i, link::Way way, std::string body, std::size_t frame_bytes,
             LinkLayer::Forward forward);
  /// Hands on everything the models deliver by now, then waits for the next.
  void run_due();
  void arm();
  void record(RealtimeWayStats& w, const LatencySample& s);

  struct Held {
    std::size_t link;
    link::Way way;
    double offered;  ///< model time of the offer [s]
    Clock::time_point offered_at;
    std::string body;
    LinkLayer::Forward forward;
  };

  boost::asio::steady_timer timer_;
  link::LinkModels models_;
  std::map<PeerId, std::weak_ptr<Port>> ports_;
  std::unordered_map<std::uint64_t, Held> held_;
  std::vector<std::array<RealtimeWayStats, 2>> ways_;
  std::vector<link::LinkModels::Arrival> arrivals_;
  std::mt19937_64 reservoir_{1};  ///< which samples are kept past kKeptLatencySamples
  Clock::time_point origin_;
  std::optional<Clock::time_point> armed_;  ///< the timer's expiry while it waits
  std::uint64_t generation_ = 0;            ///< of the timer's wait: older waits do nothing
  std::uint64_t next_id_ = 0;
  bool running_ = false;
  bool stopped_ = false;
};

}  // namespace piconet::net
