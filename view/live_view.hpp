#pragma once
// The live view: a small HTTP server on loopback that serves one
// self-contained page (inline JavaScript and a canvas) and streams the run's
// states to it over a WebSocket (Boost.Beast).
//
//   GET /            the page
//   GET /scene.json  the scene (robots, reference path, goal) and the trails so far
//   GET /state.json  the newest state
//   GET /states      WebSocket: first {"type":"scene",...}, then {"type":"state",...}
//
// Cost to the control loop: the loop asks wants() (one relaxed atomic load)
// and, only when it is true (at most kRateHz times a second), builds a
// ViewSnapshot and hands it to publish(), which swaps it into a one-value
// slot under a mutex held for a pointer swap. Everything else (JSON, trails,
// steps/s, sockets) runs on the view's own thread and io_context. Each
// browser has at most one write in flight and one message waiting (the
// newest; older ones are dropped), so a slow or vanished browser neither
// blocks the loop nor grows memory.

#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "common/pose.hpp"
#include "common/scenario.hpp"

namespace piconet::view {

/// A one-value mailbox between one writer that must never wait and one
/// reader: publish() replaces the value (newest wins), take() returns it once.
/// The value given back by publish()'s swap is destroyed outside the lock.
template <typename T>
class LatestSlot {
 public:
  void publish(T value) {
    {
      std::lock_guard lock(mutex_);
      std::swap(value_, value);
      fresh_ = true;
      ++published_;
    }
    // `value` (the replaced one, if any) is destroyed here, outside the lock.
  }
  /// The newest value if one was published since the last take().
  std::optional<T> take() {
    std::optional<T> out;
    std::lock_guard lock(mutex_);
    if (!fresh_) return out;
    fresh_ = false;
    out.emplace(std::move(value_));
    return out;
  }
  /// Values published so far (the ones take() never saw included).
  std::uint64_t published() const {
    std::lock_guard lock(mutex_);
    return published_;
  }

 private:
  mutable std::mutex mutex_;
  T value_{};
  bool fresh_ = false;
  std::uint64_t published_ = 0;
};

/// One robot as the view draws it.
struct ViewRobot {
  std::string name;
  Pose pose;
  Twist twist;
  std::optional<Point> ref;               ///< leader: desired position; follower: formation point
  std::optional<double> position_error;   ///< [m]
  std::optional<double> formation_error;  ///< [m], followers
  /// "running" (the leader, a local follower), "waiting" (not joined yet),
  /// "connected", "lost".
  std::string link = "running";
};

/// The run at one step.
struct ViewSnapshot {
  long k = 0;
  double t = 0.0;  ///< t_k [s]
  /// "waiting" (followers joining), "running", "replay", "done", "failed".
  std::string phase = "running";
  std::vector<ViewRobot> robots;  ///< the leader first, then the followers in scenario order
};

/// What does not change during a run: drawn once.
struct ViewScene {
  std::string scenario;
  std::string clock;  ///< "lockstep", "realtime", "local"
  double dt = 0.0;
  double duration = 0.0;
  long steps = 0;
  struct Robot {
    std::string name;
    std::string controller;
    std::vector<std::string> follows;  ///< names of the robots it follows
    double d = 0.0;                    ///< castor offset [m] (followers)
  };
  std::vector<Robot> robots;     ///< the leader first
  std::vector<Point> reference;  ///< the leader's reference path (tracking), sampled
  std::optional<Point> goal;     ///< posture: the goal
};

/// The scene of a scenario: robots, links, the reference path sampled at
/// `samples` points over [0, duration] (tracking) or the goal (posture).
ViewScene scene_of(const Scenario& scenario, const std::string& clock, int samples = 800);

/// JSON texts of the scene and of a snapshot (as sent to the page).
std::string scene_json(const ViewScene& scene);
std::string snapshot_json(const ViewSnapshot& snapshot, double steps_per_second);

/// The page served at "/" (self-contained HTML).
const std::string& live_view_page();

class LiveView {
 public:
  /// Messages sent to each browser per second, at most.
  static constexpr int kRateHz = 30;

  /// Binds 127.0.0.1:port (0: the OS chooses) and starts the view's thread.
  /// Throws net::NetError when it cannot bind.
  LiveView(ViewScene scene, std::uint16_t port);
  ~LiveView();
  LiveView(const LiveView&) = delete;
  LiveView& operator=(const LiveView&) = delete;

  /// The bound port.
  std::uint16_t port() const { return port_; }
  /// "http://127.0.0.1:PORT/".
  std::string url() const;

  /// True when the view would take a new snapshot (set kRateHz times a
  /// second by the view's timer, cleared by publish()). One relaxed load.
  bool wants() const { return wanted_.load(std::memory_order_relaxed); }
  /// Hands the newest state to the view; never waits for the view or a browser.
  void publish(ViewSnapshot snapshot) {
    wanted_.store(false, std::memory_order_relaxed);
    slot_.publish(std::move(snapshot));
  }

  /// Snapshots published so far, and sent (to all browsers) so far.
  std::uint64_t published() const { return slot_.published(); }
  std::uint64_t sent() const { return sent_.load(); }
  std::size_t clients() const { return clients_.load(); }

  /// Stops the thread (also done by the destructor).
  void stop();

  struct Impl;

 private:
  friend class WsSession;
  std::uint16_t port_ = 0;
  std::atomic<bool> wanted_{true};
  LatestSlot<ViewSnapshot> slot_;
  std::atomic<std::uint64_t> sent_{0};
  std::atomic<std::size_t> clients_{0};
  std::unique_ptr<Impl> impl_;
  std::thread thread_;
};

}  // namespace piconet::view
