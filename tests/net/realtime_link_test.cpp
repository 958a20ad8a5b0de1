// The link models on the wall clock (net/realtime_link.hpp), measured over
// loopback TCP: the leader's side of each pair of sessions carries a layer of
// one RealtimeLinks, the follower's side none, and the test timestamps each
// body when it sends it and when the other side hands it up.
//
// Tolerances. A steady_timer never fires early, so every frame's measured
// latency is at least the model's: the lower bounds are strict (the model's
// value itself, recomputed here independently where it depends on draws).
// The upper bounds are generous because the machine is loaded (several
// builds share two cores, load averages of 15): a woken timer may wait
// 10 to 20 ms for a core, the process may be descheduled for a few hundred
// milliseconds, and then the frames in flight are all late. So the bound
// that catches a layer adding a delay, a serialisation or a round too many
// is on the median of the excess over the model (50 ms, half the 100 ms
// fixed delay a doubling would add), which a few stalls do not move; the
// largest single excess is bounded only against a hang (500 ms).
#include "net/realtime_link.hpp"

#include <algorithm>
#include <chrono>
#include <memory>
#include <numeric>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <boost/asio/io_context.hpp>

#include "common/link/seeded_uniform.hpp"
#include "net/auth.hpp"
#include "net/socket.hpp"

namespace piconet::net {
namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

constexpr double kSlot = link::kSlot;
/// Median of (measured - model) at most [s].
constexpr double kMedianExcess = 0.050;
/// Largest single (measured - model) [s]: one long descheduling.
constexpr double kMaxExcess = 0.500;

double seconds(Clock::duration d) { return std::chrono::duration<double>(d).count(); }

class RealtimeLinkTest : public ::testing::Test {
 protected:
  struct Pair {
    std::shared_ptr<Session> leader;    ///< with the link layer
    std::shared_ptr<Session> follower;  ///< without
    std::vector<std::pair<std::string, Clock::time_point>> at_follower, at_leader;
    bool ended = false;
  };

  /// n connected pairs over loopback; the leader's sides get links_'s layers,
  /// bound to links 0..n-1 unless `bind` is false.
  void connect(std::size_t n, std::vector<LinkSpec> specs, bool bind = true,
               std::shared_ptr<const SessionAuth> leader_auth = nullptr,
               std::shared_ptr<const SessionAuth> follower_auth = nullptr) {
    links_ = RealtimeLinks::create(io_.get_executor(), std::move(specs));
    auto listener = Listener::open(io_.get_executor(), Endpoint::parse("tcp://127.0.0.1:0"));
    std::optional<Protocol::socket> accepted;
    listener->start([&](Protocol::socket s) { accepted.emplace(std::move(s)); });
    for (std::size_t i = 0; i < n; ++i) {
      accepted.reset();
      std::optional<ConnectResult> connected;
      async_connect(io_.get_executor(), listener->local_endpoint(), {},
                    [&](ConnectResult r) { connected = std::move(r); });
      ASSERT_TRUE(run_until([&] { return accepted && connected; }));
      ASSERT_FALSE(connected->ec) << connected->error;
      SessionOptions leader_options;
      leader_options.link = links_->layer(PeerId{i + 1});
      leader_options.auth = leader_auth;
      SessionOptions follower_options;
      follower_options.auth = follower_auth;
      auto p = std::make_unique<Pair>();
      p->leader = Session::create(std::move(*accepted), leader_options);
      p->follower = Session::create(std::move(connected->socket), follower_options);
      Pair* raw = p.get();
      p->leader->start(
          [raw](std::string b) { raw->at_leader.emplace_back(std::move(b), Clock::now()); },
          [raw](const SessionEnd&) { raw->ended = true; });
      p->follower->start(
          [raw](std::string b) { raw->at_follower.emplace_back(std::move(b), Clock::now()); },
          [raw](const SessionEnd&) { raw->ended = true; });
      if (bind) {
        ASSERT_TRUE(links_->bind(PeerId{i + 1}, i));
      }
      pairs_.push_back(std::move(p));
    }
    listener->stop();
  }

  void TearDown() override {
    for (auto& p : pairs_) {
      p->leader->stop();
      p->follower->stop();
    }
    if (links_) links_->stop();
  }

  template <class Predicate>
  bool run_until(Predicate done, std::chrono::milliseconds limit = 10000ms) {
    const auto deadline = Clock::now() + limit;
    io_.restart();
    while (!done() && Clock::now() < deadline) io_.run_one_until(deadline);
    return done();
  }
  void run_for(std::chrono::milliseconds d) {
    run_until([] { return false; }, d);
  }

  /// Sends body "0", "1", ... padded to `bytes` from the leader to follower
  /// `i`, `count` of them `gap` apart (timer driven); returns each send time.
  std::vector<Clock::time_point> send_down(std::size_t i, int count, std::chrono::microseconds gap,
                                           std::size_t bytes = 16) {
    std::vector<Clock::time_point> sent;
    auto next = Clock::now();
    for (int j = 0; j < count; ++j) {
      run_until([&] { return Clock::now() >= next; }, 1000ms);
      std::string body = std::to_string(j);
      body.resize(std::max(bytes, body.size()), ' ');
      sent.push_back(Clock::now());
      pairs_[i]->leader->send(body);
      next += gap;
    }
    return sent;
  }

  /// Per body index, its latency [s] from `sent` to its arrival at the follower.
  static std::vector<double> latencies(const Pair& p, const std::vector<Clock::time_point>& sent) {
    std::vector<double> out(sent.size(), -1.0);
    for (const auto& [body, at] : p.at_follower) {
      const auto j = static_cast<std::size_t>(std::stoul(body));
      out[j] = seconds(at - sent[j]);
    }
    return out;
  }

  boost::asio::io_context io_;
  std::shared_ptr<RealtimeLinks> links_;
  std::vector<std::unique_ptr<Pair>> pairs_;
};

FaultsLinkSpec faults(double delay, double jitter = 0.0) {
  FaultsLinkSpec f;
  f.seed = 7;
  f.delay = delay;
  f.jitter = jitter;
  return f;
}

double mean(const std::vector<double>& v) {
  return std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

TEST_F(RealtimeLinkTest, AFixedDelayIsAddedNeverLessAndLittleMore) {
  const double delay = 0.100;
  connect(1, {faults(delay)});
  links_->start();
  const auto sent = send_down(0, 40, 5ms);
  ASSERT_TRUE(run_until([&] { return pairs_[0]->at_follower.size() == 40; }));
  const auto lat = latencies(*pairs_[0], sent);
  std::vector<double> excess;
  for (const double l : lat) {
    EXPECT_GE(l, delay);  // strict: a timer never fires early
    excess.push_back(l - delay);
  }
  EXPECT_LE(median(excess), kMedianExcess);
  EXPECT_LE(*std::max_element(excess.begin(), excess.end()), kMaxExcess);
  const auto& w = links_->stats(0, link::Way::kDown);
  EXPECT_EQ(w.delivered, 40);
  ASSERT_EQ(w.samples.size(), 40u);
  for (const auto& sample : w.samples) {
    EXPECT_NEAR(sample.model, delay, 1e-9);
    EXPECT_GE(sample.measured, sample.model);
  }
  EXPECT_NEAR(w.model_sum / 40, delay, 1e-9);
  EXPECT_NEAR(w.model_max, delay, 1e-9);
  std::printf("fixed delay %.1f ms: measured over loopback mean %.3f ms, max %.3f ms\n",
              delay * 1e3, mean(lat) * 1e3, *std::max_element(lat.begin(), lat.end()) * 1e3);
}

// delay + jitter U, U uniform in [0, 1): each frame's model latency is
// recomputed here from the link's seed (the second draw of each offer), the
// measured one is never below it, and their distribution is the uniform one.
TEST_F(RealtimeLinkTest, JitterFollowsTheSeededUniformFrameByFrame) {
  const double delay = 0.010, jitter = 0.040;
  const int n = 200;
  connect(1, {faults(delay, jitter)});
  links_->start();
  const auto sent = send_down(0, n, 2ms);
  ASSERT_TRUE(run_until([&] { return pairs_[0]->at_follower.size() == n; }));
  const auto lat = latencies(*pairs_[0], sent);
  std::mt19937_64 engine(link::link_seed(7, 0));
  std::vector<double> model, excess;
  for (int j = 0; j < n; ++j) {
    (void)link::uniform01(engine);  // the loss draw
    model.push_back(delay + jitter * link::uniform01(engine));
    EXPECT_GE(lat[j], model.back()) << "frame " << j;
    excess.push_back(lat[j] - model.back());
  }
  EXPECT_LE(median(excess), kMedianExcess);
  EXPECT_LE(*std::max_element(excess.begin(), excess.end()), kMaxExcess);
  // The draws are uniform: mean delay + jitter / 2 (standard error
  // jitter / sqrt(12 n) = 0.8 ms), and a quarter of them in each quarter.
  EXPECT_NEAR(mean(model), delay + jitter / 2, 0.004);
  for (int q = 0; q < 4; ++q) {
    const auto in = std::count_if(model.begin(), model.end(), [&](double m) {
      return m >= delay + jitter * q / 4 && m < delay + jitter * (q + 1) / 4;
    });
    EXPECT_NEAR(static_cast<double>(in) / n, 0.25, 0.10) << "quarter " << q;
  }
  // The layer's own record agrees frame by frame (in the order delivered).
  const auto& w = links_->stats(0, link::Way::kDown);
  std::vector<double> recorded, expected = model;
  for (const auto& sample : w.samples) recorded.push_back(sample.model);
  std::sort(recorded.begin(), recorded.end());
  std::sort(expected.begin(), expected.end());
  ASSERT_EQ(recorded.size(), expected.size());
  for (std::size_t j = 0; j < expected.size(); ++j) EXPECT_NEAR(recorded[j], expected[j], 1e-9);
  std::printf(
      "jitter: model mean %.3f ms, measured mean %.3f ms, excess mean %.3f ms max %.3f ms\n",
      mean(model) * 1e3, mean(lat) * 1e3, mean(excess) * 1e3,
      *std::max_element(excess.begin(), excess.end()) * 1e3);
}

// A frame of B bytes on the stream takes B / rate and queues behind the one
// before: 20 frames of 500 bytes (a 496-byte body and the 4-byte header) at
// 20,000 bytes/s, sent at once, arrive 25 ms apart, the last after 500 ms.
TEST_F(RealtimeLinkTest, ABandwidthCapSerialisesFramesOnTheWallClock) {
  FaultsLinkSpec f;
  f.bandwidth = 20000.0;
  connect(1, {f});
  links_->start();
  const auto sent = send_down(0, 20, 0us, 496);
  ASSERT_TRUE(run_until([&] { return pairs_[0]->at_follower.size() == 20; }));
  std::vector<double> since_first(20);
  for (const auto& [body, at] : pairs_[0]->at_follower) {
    since_first[std::stoul(body)] = seconds(at - sent[0]);
  }
  std::vector<double> excess;
  for (int j = 0; j < 20; ++j) {
    EXPECT_GE(since_first[j], 0.025 * (j + 1)) << "frame " << j;
    EXPECT_LE(since_first[j], 0.025 * (j + 1) + kMaxExcess) << "frame " << j;
    excess.push_back(since_first[j] - 0.025 * (j + 1));
  }
  // Only the frames due while a stall lasts are late: the median is not.
  EXPECT_LE(median(excess), kMedianExcess);
  EXPECT_NEAR(links_->models().stats(0).busy_time, 0.5, 1e-9);
  std::printf("bandwidth: 20 x 500 bytes at 20 kB/s, last after %.3f ms (model 500 ms)\n",
              since_first[19] * 1e3);
}

// Seven slaves of one piconet, one 420-byte step each, all sent at once: a
// frame takes 420 + 4 + 4 (L2CAP) + 5 (RFCOMM) = 433 bytes, a DH5 (339) and
// a DH3 (94), one per turn; slaves answer NULL. Round 1 is 7 x (5 + 1) = 42
// slots, round 2 7 x (3 + 1) = 28. The first data turn starts at the first
// even slot after the frames were queued (S, at most 2 slots after), and the
// k-th slave served completes at the end of its DH3: S + 42 + 4k + 3 slots.
TEST_F(RealtimeLinkTest, SevenSlavesShareOnePiconetRoundOnTheWallClock) {
  connect(7, std::vector<LinkSpec>(7, BluetoothLinkSpec{}));
  links_->start();
  std::vector<Clock::time_point> sent;
  std::string body(420, 'x');
  for (std::size_t i = 0; i < 7; ++i) {
    body[0] = static_cast<char>('0' + i);
    sent.push_back(Clock::now());
    pairs_[i]->leader->send(body);
  }
  ASSERT_TRUE(run_until([&] {
    return std::all_of(pairs_.begin(), pairs_.end(),
                       [](const auto& p) { return p->at_follower.size() == 1; });
  }));
  std::vector<double> model;
  double last = 0.0;
  for (std::size_t i = 0; i < 7; ++i) {
    const auto& w = links_->stats(i, link::Way::kDown);
    ASSERT_EQ(w.samples.size(), 1u);
    model.push_back(w.samples[0].model);
    const double measured = seconds(pairs_[i]->at_follower[0].second - sent[i]);
    EXPECT_GE(measured, model.back()) << "slave " << i;
    EXPECT_LE(measured, model.back() + kMaxExcess) << "slave " << i;
    last = std::max(last, measured);
  }
  std::sort(model.begin(), model.end());
  // The k-th served: model_k = S + (45 + 4k) slots - its offer time, offers
  // within `spread` of each other from t0 on, S within 2 slots of them.
  const double spread = seconds(sent.back() - sent.front()) + 1e-6;
  if (spread > kSlot) GTEST_SKIP() << "the seven sends took " << spread << " s (descheduled)";
  EXPECT_GE(model.front(), 45 * kSlot - spread);
  EXPECT_LT(model.front(), 47 * kSlot + spread);
  for (std::size_t k = 1; k < 7; ++k) EXPECT_NEAR(model[k] - model[k - 1], 4 * kSlot, spread);
  EXPECT_LT(model.back(), 71 * kSlot + spread);
  std::printf("piconet round: the last of 7 steps after %.3f ms (model %.3f ms)\n", last * 1e3,
              model.back() * 1e3);
}

TEST_F(RealtimeLinkTest, FramesPassIdeallyBeforeStartUnboundAndAfterStop) {
  connect(2, {faults(0.5), faults(0.5)}, /*bind=*/false);
  ASSERT_TRUE(links_->bind(PeerId{1}, 0));  // pair 1 stays unbound
  pairs_[0]->leader->send("before start");
  ASSERT_TRUE(run_until([&] { return pairs_[0]->at_follower.size() == 1; }, 300ms));
  links_->start();
  pairs_[1]->leader->send("unbound");
  ASSERT_TRUE(run_until([&] { return pairs_[1]->at_follower.size() == 1; }, 300ms));
  pairs_[0]->leader->send("held");
  run_for(50ms);
  EXPECT_EQ(pairs_[0]->at_follower.size(), 1u);  // 0.5 s on its way
  links_->stop();
  pairs_[0]->leader->send("after stop");
  ASSERT_TRUE(run_until([&] { return pairs_[0]->at_follower.size() == 2; }, 300ms));
  EXPECT_EQ(pairs_[0]->at_follower[1].first, "after stop");
  run_for(600ms);  // "held" was discarded
  EXPECT_EQ(pairs_[0]->at_follower.size(), 2u);
  EXPECT_EQ(links_->stats(0, link::Way::kDown).discarded, 1);
  EXPECT_FALSE(links_->bind(PeerId{9}, 0));
}

// Without sockets: the layer called as a session calls it. A modelled frame
// is never handed on from inside the caller's send (the caller may be
// iterating over its followers), even with no delay; an ideal link's is.
TEST(RealtimeLinks, HandsOnFromTheTimerNeverFromInsideTheSend) {
  boost::asio::io_context io;
  auto links = RealtimeLinks::create(io.get_executor(), {FaultsLinkSpec{}, IdealLink{}});
  auto modelled = links->layer(PeerId{1});
  auto ideal = links->layer(PeerId{2});
  ASSERT_TRUE(links->bind(PeerId{1}, 0));
  ASSERT_TRUE(links->bind(PeerId{2}, 1));
  links->start();
  std::vector<std::string> out;
  const auto keep = [&](std::string b) { out.push_back(std::move(b)); };
  modelled->on_send("a", 5, keep);
  modelled->on_receive("b", 5, keep);
  EXPECT_TRUE(out.empty());
  ideal->on_send("c", 5, keep);
  EXPECT_EQ(out, (std::vector<std::string>{"c"}));
  io.run_for(50ms);
  EXPECT_EQ(out, (std::vector<std::string>{"c", "a", "b"}));
  EXPECT_EQ(links->stats(0, link::Way::kDown).delivered, 1);
  EXPECT_EQ(links->stats(0, link::Way::kUp).delivered, 1);
  EXPECT_EQ(links->stats(1, link::Way::kDown).offered, 0);  // ideal: not modelled at all
  // A layer whose RealtimeLinks is gone carries frames ideally.
  links.reset();
  modelled->on_send("d", 5, keep);
  EXPECT_EQ(out.back(), "d");
}

// A long run keeps at most kKeptLatencySamples per direction (a uniform
// sample of them past that); counts, means and maxima stay exact.
TEST(RealtimeLinks, KeepsABoundedSampleOfALongRunsLatencies) {
  boost::asio::io_context io;
  FaultsLinkSpec f;
  f.delay = 0.001;
  auto links = RealtimeLinks::create(io.get_executor(), {f});
  auto layer = links->layer(PeerId{1});
  ASSERT_TRUE(links->bind(PeerId{1}, 0));
  links->start();
  const long n = static_cast<long>(kKeptLatencySamples) * 3 / 2;
  long out = 0;
  for (long j = 0; j < n; ++j) layer->on_send("x", 5, [&](std::string) { ++out; });
  while (out < n && io.run_one_for(2s) > 0) {
  }
  ASSERT_EQ(out, n);
  const auto& w = links->stats(0, link::Way::kDown);
  EXPECT_EQ(w.delivered, n);
  EXPECT_EQ(w.samples.size(), kKeptLatencySamples);
  EXPECT_NEAR(w.model_sum / static_cast<double>(n), 0.001, 1e-12);
  EXPECT_NEAR(w.model_max, 0.001, 1e-12);
  const auto summary = links->summary({"f1"});
  EXPECT_EQ(summary["f1"]["down"]["delivered"].get<long>(), n);
  EXPECT_NEAR(summary["f1"]["down"]["model_latency"]["p99"].get<double>(), 0.001, 1e-12);
  EXPECT_GE(summary["f1"]["down"]["measured_latency"]["max"].get<double>(), 0.001);
}

// The uplink is modelled on the leader's receive: a follower's frame reaches
// the leader's application the model's delay after the leader read it.
TEST_F(RealtimeLinkTest, TheUplinkIsDelayedOnTheLeadersReceive) {
  connect(1, {faults(0.040)});
  links_->start();
  const auto sent = Clock::now();
  pairs_[0]->follower->send("state");
  ASSERT_TRUE(run_until([&] { return pairs_[0]->at_leader.size() == 1; }));
  EXPECT_GE(seconds(pairs_[0]->at_leader[0].second - sent), 0.040);
  EXPECT_LE(seconds(pairs_[0]->at_leader[0].second - sent), 0.040 + kMaxExcess);
  EXPECT_EQ(links_->stats(0, link::Way::kUp).delivered, 1);
}

// A disconnect interval loses every frame of both directions in it; the
// session stays open, and frames flow again after it.
TEST_F(RealtimeLinkTest, ADisconnectLosesFramesBothWaysAndLeavesTheSessionOpen) {
  FaultsLinkSpec f;
  f.disconnects = {{0.0, 0.150}};
  connect(1, {f});
  links_->start();
  pairs_[0]->leader->send("down in the gap");
  pairs_[0]->follower->send("up in the gap");
  run_for(200ms);
  EXPECT_TRUE(pairs_[0]->at_follower.empty());
  EXPECT_TRUE(pairs_[0]->at_leader.empty());
  pairs_[0]->leader->send("down after");
  pairs_[0]->follower->send("up after");
  ASSERT_TRUE(run_until(
      [&] { return pairs_[0]->at_follower.size() == 1 && pairs_[0]->at_leader.size() == 1; }));
  EXPECT_EQ(pairs_[0]->at_follower[0].first, "down after");
  EXPECT_EQ(pairs_[0]->at_leader[0].first, "up after");
  EXPECT_FALSE(pairs_[0]->ended);
  EXPECT_EQ(links_->stats(0, link::Way::kDown).lost, 1);
  EXPECT_EQ(links_->stats(0, link::Way::kUp).lost, 1);
}

// Keyed sessions under a lossy model: the model sits before the seal and
// after the check, so a lost frame takes no sequence number and the peer
// never refuses one; the layer counts the 40-byte trailer on both ways.
TEST_F(RealtimeLinkTest, LossUnderAuthenticationKeepsTheSessionAuthenticated) {
  const KeyRing keys = parse_key_file(std::string(64, 'c'), "test");
  auto leader_auth = std::make_shared<SessionAuth>();
  leader_auth->role = SessionAuth::Role::kLeader;
  leader_auth->keys = keys;
  auto follower_auth = std::make_shared<SessionAuth>();
  follower_auth->role = SessionAuth::Role::kFollower;
  follower_auth->keys = keys;
  follower_auth->robot = "f1";
  FaultsLinkSpec f;
  f.loss_down = 0.5;
  f.loss_up = 0.5;
  f.bandwidth = 1e6;  // so busy_time counts the bytes
  connect(1, {f}, true, leader_auth, follower_auth);
  // The handshake, carried ideally (the models have not started).
  pairs_[0]->follower->send("join");
  ASSERT_TRUE(run_until([&] { return pairs_[0]->at_leader.size() == 1; }));
  links_->start();
  for (int j = 0; j < 100; ++j) {
    pairs_[0]->leader->send("down " + std::to_string(j));
    pairs_[0]->follower->send("up " + std::to_string(j));
  }
  run_until([&] { return links_->stats(0, link::Way::kUp).offered == 100; });
  run_for(100ms);
  EXPECT_FALSE(pairs_[0]->ended);
  const auto& down = links_->stats(0, link::Way::kDown);
  const auto& up = links_->stats(0, link::Way::kUp);
  EXPECT_EQ(static_cast<long>(pairs_[0]->at_follower.size()), down.delivered);
  EXPECT_EQ(static_cast<long>(pairs_[0]->at_leader.size()) - 1, up.delivered);
  EXPECT_GT(down.lost, 20);
  EXPECT_GT(up.lost, 20);
  EXPECT_EQ(down.lost + down.delivered, 100);
  // Bytes on the stream: header 4 + body + trailer 40, each way.
  double bytes = 0.0;
  for (int j = 0; j < 100; ++j) {
    bytes += static_cast<double>(4 + ("down " + std::to_string(j)).size() + 40);
    bytes += static_cast<double>(4 + ("up " + std::to_string(j)).size() + 40);
  }
  EXPECT_NEAR(links_->models().stats(0).busy_time, bytes / 1e6, 1e-9);
}

}  // namespace
}  // namespace piconet::net
