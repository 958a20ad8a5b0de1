#include "view/live_view.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <boost/asio/connect.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <chrono>
#include <cmath>
#include <nlohmann/json.hpp>
#include <thread>

#include "common/trajectory.hpp"

namespace piconet::view {
namespace {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
using tcp = asio::ip::tcp;
using Clock = std::chrono::steady_clock;

/// Counts live instances, to show that the slot keeps a bounded number.
struct Counted {
  static inline std::atomic<int> live{0};
  static inline std::atomic<int> peak{0};
  long value = -1;
  Counted() { up(); }
  explicit Counted(long v) : value(v) { up(); }
  Counted(const Counted& o) : value(o.value) { up(); }
  Counted(Counted&& o) noexcept : value(o.value) { up(); }
  Counted& operator=(const Counted&) = default;
  Counted& operator=(Counted&&) noexcept = default;
  ~Counted() { --live; }
  static void up() {
    const int now = ++live;
    int p = peak.load();
    while (now > p && !peak.compare_exchange_weak(p, now)) {
    }
  }
};

TEST(LatestSlot, NewestWinsAndIsTakenOnce) {
  LatestSlot<int> slot;
  EXPECT_FALSE(slot.take().has_value());
  slot.publish(1);
  slot.publish(2);
  slot.publish(3);
  const auto v = slot.take();
  ASSERT_TRUE(v.has_value());
  EXPECT_EQ(*v, 3);
  EXPECT_FALSE(slot.take().has_value());  // taken once
  EXPECT_EQ(slot.published(), 3u);
}

TEST(LatestSlot, WriterNeverWaitsForASlowReaderAndMemoryStaysBounded) {
  Counted::live = 0;
  Counted::peak = 0;
  {
    LatestSlot<Counted> slot;
    std::atomic<bool> done{false};
    std::vector<long> seen;
    std::thread reader([&] {
      while (!done.load()) {
        if (auto v = slot.take()) seen.push_back(v->value);
        std::this_thread::sleep_for(std::chrono::milliseconds(5));  // a slow reader
      }
      if (auto v = slot.take()) seen.push_back(v->value);
    });
    constexpr long kN = 200000;
    const auto start = Clock::now();
    for (long i = 0; i < kN; ++i) slot.publish(Counted(i));
    const double writer_s = std::chrono::duration<double>(Clock::now() - start).count();
    done = true;
    reader.join();
    // The writer ran at its own pace: 200000 publishes while the reader woke
    // every 5 ms; had it waited for the reader it would take 1000 s.
    EXPECT_LT(writer_s, 5.0);
    ASSERT_FALSE(seen.empty());
    EXPECT_EQ(seen.back(), kN - 1);  // the newest always arrives
    for (std::size_t i = 1; i < seen.size(); ++i) EXPECT_LT(seen[i - 1], seen[i]);
    EXPECT_LT(seen.size(), static_cast<std::size_t>(kN));  // intermediate states dropped
    EXPECT_EQ(slot.published(), static_cast<std::uint64_t>(kN));
  }
  // At most: the slot's value, the one being published, the one swapped out,
  // a temporary argument and the reader's copy.
  EXPECT_LE(Counted::peak.load(), 6);
  EXPECT_EQ(Counted::live.load(), 0);
}

Scenario circle_scenario() {
  Scenario s;
  s.name = "view_test";
  s.duration = 10.0;
  s.dt = 0.01;
  TrackingTask task;
  task.trajectory = circle_trajectory({1.0, 2.0}, 3.0, 0.5, 0.0);
  s.leader.task = task;
  FollowerSpec f;
  f.name = "f1";
  f.law = SbcLaw{"leader", {}, {}};
  s.followers.push_back(f);
  return s;
}

TEST(SceneOf, SamplesTheReferencePathOverTheRun) {
  const Scenario s = circle_scenario();
  const ViewScene scene = scene_of(s, "lockstep", 101);
  ASSERT_EQ(scene.reference.size(), 101u);
  ASSERT_EQ(scene.robots.size(), 2u);
  EXPECT_EQ(scene.robots[1].follows, std::vector<std::string>{"leader"});
  EXPECT_NEAR(scene.robots[1].d, 1.0, 1e-12);
  // Every sample lies on the circle of radius 3 about (1, 2); the last at t = 10 s.
  for (const auto& p : scene.reference) EXPECT_NEAR(std::hypot(p.x - 1.0, p.y - 2.0), 3.0, 1e-9);
  EXPECT_NEAR(scene.reference.back().x, 1.0 + 3.0 * std::cos(0.5 * 10.0), 1e-9);
  EXPECT_NEAR(scene.reference.back().y, 2.0 + 3.0 * std::sin(0.5 * 10.0), 1e-9);
  EXPECT_FALSE(scene.goal.has_value());
}

ViewSnapshot snapshot(long k, std::size_t padding = 0) {
  ViewSnapshot s;
  s.k = k;
  s.t = static_cast<double>(k) * 0.01;
  s.robots.push_back(
      {"leader", {0.1 * static_cast<double>(k), 0.0, 0.0}, {}, {}, 0.5, {}, "running"});
  s.robots.push_back({"f1" + std::string(padding, 'x'),
                      {0.0, 1.0, 0.0},
                      {},
                      Point{0.0, 1.0},
                      0.25,
                      0.125,
                      "connected"});
  return s;
}

std::string http_get(std::uint16_t port, const std::string& target, int* status) {
  asio::io_context io;
  beast::tcp_stream stream(io);
  stream.connect(tcp::endpoint(asio::ip::make_address_v4("127.0.0.1"), port));
  http::request<http::empty_body> req{http::verb::get, target, 11};
  req.set(http::field::host, "127.0.0.1");
  http::write(stream, req);
  beast::flat_buffer buffer;
  http::response<http::string_body> res;
  http::read(stream, buffer, res);
  *status = static_cast<int>(res.result_int());
  return res.body();
}

TEST(LiveView, ServesThePageAndTheNewestState) {
  LiveView view(scene_of(circle_scenario(), "lockstep"), 0);
  ASSERT_NE(view.port(), 0);
  EXPECT_EQ(view.url(), "http://127.0.0.1:" + std::to_string(view.port()) + "/");
  int status = 0;
  const std::string page = http_get(view.port(), "/", &status);
  EXPECT_EQ(status, 200);
  EXPECT_NE(page.find("<canvas"), std::string::npos);
  EXPECT_NE(page.find("/states"), std::string::npos);
  http_get(view.port(), "/nothing", &status);
  EXPECT_EQ(status, 404);

  view.publish(snapshot(7));
  const auto deadline = Clock::now() + std::chrono::seconds(5);
  nlohmann::json state;
  while (Clock::now() < deadline) {
    state = nlohmann::json::parse(http_get(view.port(), "/state.json", &status));
    if (!state.is_null()) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ASSERT_FALSE(state.is_null());
  EXPECT_EQ(state["k"], 7);
  EXPECT_EQ(state["robots"][1]["link"], "connected");
  EXPECT_NEAR(state["robots"][1]["formation_error"].get<double>(), 0.125, 1e-15);
  const auto scene = nlohmann::json::parse(http_get(view.port(), "/scene.json", &status));
  EXPECT_EQ(scene["scenario"], "view_test");
  EXPECT_EQ(scene["trails"].size(), 2u);
}

TEST(LiveView, WebSocketGetsTheSceneThenStatesAtMostAtTheViewRate) {
  LiveView view(scene_of(circle_scenario(), "lockstep"), 0);
  asio::io_context io;
  websocket::stream<beast::tcp_stream> ws(io);
  beast::get_lowest_layer(ws).connect(
      tcp::endpoint(asio::ip::make_address_v4("127.0.0.1"), view.port()));
  ws.handshake("127.0.0.1", "/states");
  beast::flat_buffer buffer;
  ws.read(buffer);
  const auto scene = nlohmann::json::parse(beast::buffers_to_string(buffer.data()));
  EXPECT_EQ(scene["type"], "scene");
  buffer.consume(buffer.size());

  // The loop publishes as fast as it can for 0.5 s, asking wants() first.
  long k = 0;
  const auto start = Clock::now();
  while (Clock::now() - start < std::chrono::milliseconds(500)) {
    if (view.wants()) view.publish(snapshot(k));
    ++k;
  }
  const long last = k - 1;
  view.publish(snapshot(last));
  // Read until the newest state arrives.
  long received = 0, newest = -1;
  beast::get_lowest_layer(ws).expires_after(std::chrono::seconds(5));
  while (newest != last) {
    ws.read(buffer);
    const auto m = nlohmann::json::parse(beast::buffers_to_string(buffer.data()));
    buffer.consume(buffer.size());
    ASSERT_EQ(m["type"], "state");
    newest = m["k"].get<long>();
    ++received;
  }
  // 0.5 s at 30 Hz: about 15 states, never one per step of the loop.
  EXPECT_GE(received, 2);
  EXPECT_LE(received, 2 * LiveView::kRateHz);
  EXPECT_LE(view.published(), static_cast<std::uint64_t>(2 * LiveView::kRateHz));
  EXPECT_GT(k, 1000);  // the loop ran free
}

TEST(LiveView, ABrowserThatNeverReadsDoesNotSlowThePublisher) {
  LiveView view(scene_of(circle_scenario(), "lockstep"), 0);
  asio::io_context io;
  websocket::stream<beast::tcp_stream> ws(io);
  beast::get_lowest_layer(ws).connect(
      tcp::endpoint(asio::ip::make_address_v4("127.0.0.1"), view.port()));
  ws.handshake("127.0.0.1", "/states");
  // Never read: the socket buffers fill with 64 kB states.
  double worst = 0.0;
  const auto start = Clock::now();
  long k = 0;
  while (Clock::now() - start < std::chrono::milliseconds(700)) {
    const auto t0 = Clock::now();
    view.publish(snapshot(k++, 64 * 1024));
    worst = std::max(worst, std::chrono::duration<double>(Clock::now() - t0).count());
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  // publish() copies nothing big and waits for no socket; building the
  // snapshot above is outside the measurement. Generous for a loaded machine.
  EXPECT_LT(worst, 0.05);
  EXPECT_GT(k, 50);
}

}  // namespace
}  // namespace piconet::view
