#include "view/live_view.hpp"

#include <spdlog/spdlog.h>

#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/post.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <chrono>
#include <cmath>
#include <list>
#include <nlohmann/json.hpp>
#include <variant>

#include "common/formation/sbc.hpp"
#include "net/endpoint.hpp"

namespace piconet::view {
namespace {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
using tcp = asio::ip::tcp;
using Clock = std::chrono::steady_clock;

/// Trail points kept per robot; when full, every other point is dropped.
constexpr std::size_t kTrailCap = 4000;

nlohmann::json optional_json(const std::optional<double>& v) {
  return v ? nlohmann::json(*v) : nlohmann::json(nullptr);
}

}  // namespace

ViewScene scene_of(const Scenario& scenario, const std::string& clock, int samples) {
  ViewScene scene;
  scene.scenario = scenario.name;
  scene.clock = clock;
  scene.dt = scenario.dt;
  scene.duration = scenario.duration;
  scene.steps = scenario.steps();
  scene.robots.push_back({scenario.leader.name, controller_name(scenario.leader), {}, 0.0});
  for (const auto& f : scenario.followers) {
    double d = 0.0;
    if (const auto* sbc = std::get_if<SbcLaw>(&f.law)) {
      d = sbc->target.d;
    } else if (const auto* ssc = std::get_if<SscLaw>(&f.law)) {
      d = ssc->target.d;
    }
    scene.robots.push_back({f.name, controller_name(f), leaders_of(f), d});
  }
  if (const auto* tracking = std::get_if<TrackingTask>(&scenario.leader.task)) {
    const int n = std::max(samples, 2);
    for (int i = 0; i < n; ++i) {
      const double t = scenario.duration * static_cast<double>(i) / static_cast<double>(n - 1);
      scene.reference.push_back(tracking->trajectory.at(t).p);
    }
  } else if (const auto* posture = std::get_if<PostureTask>(&scenario.leader.task)) {
    scene.goal = Point{posture->goal.x, posture->goal.y};
  }
  return scene;
}

namespace {

nlohmann::json scene_object(const ViewScene& scene) {
  nlohmann::json robots = nlohmann::json::array();
  for (const auto& r : scene.robots) {
    robots.push_back(
        {{"name", r.name}, {"controller", r.controller}, {"follows", r.follows}, {"d", r.d}});
  }
  nlohmann::json reference = nlohmann::json::array();
  for (const auto& p : scene.reference) reference.push_back({p.x, p.y});
  nlohmann::json j = {{"type", "scene"},  {"scenario", scene.scenario}, {"clock", scene.clock},
                      {"dt", scene.dt},   {"duration", scene.duration}, {"steps", scene.steps},
                      {"robots", robots}, {"reference", reference}};
  j["goal"] = scene.goal ? nlohmann::json{scene.goal->x, scene.goal->y} : nlohmann::json(nullptr);
  return j;
}

nlohmann::json snapshot_object(const ViewSnapshot& s, double steps_per_second) {
  nlohmann::json robots = nlohmann::json::array();
  for (const auto& r : s.robots) {
    robots.push_back({{"name", r.name},
                      {"x", r.pose.x},
                      {"y", r.pose.y},
                      {"theta", r.pose.theta},
                      {"v", r.twist.v},
                      {"omega", r.twist.omega},
                      {"ref", r.ref ? nlohmann::json{r.ref->x, r.ref->y} : nlohmann::json(nullptr)},
                      {"position_error", optional_json(r.position_error)},
                      {"formation_error", optional_json(r.formation_error)},
                      {"link", r.link}});
  }
  return {{"type", "state"},
          {"k", s.k},
          {"t", s.t},
          {"phase", s.phase},
          {"steps_per_second", steps_per_second},
          {"robots", robots}};
}

}  // namespace

std::string scene_json(const ViewScene& scene) { return scene_object(scene).dump(); }

std::string snapshot_json(const ViewSnapshot& snapshot, double steps_per_second) {
  return snapshot_object(snapshot, steps_per_second).dump();
}

// ------------------------------------------------------------------ server

class WsSession;

struct LiveView::Impl {
  Impl(LiveView& owner, ViewScene s) : view(owner), scene(std::move(s)), acceptor(io), timer(io) {
    trails.resize(scene.robots.size());
  }

  LiveView& view;
  ViewScene scene;
  asio::io_context io;
  tcp::acceptor acceptor;
  asio::steady_timer timer;
  bool stopping = false;
  std::list<std::weak_ptr<WsSession>> sessions;
  std::vector<std::vector<Point>> trails;
  std::shared_ptr<const std::string> state_text;  ///< the newest state message
  // steps/s: over windows of at least a second of wall time.
  std::optional<std::pair<Clock::time_point, long>> rate_ref;
  double rate = 0.0;

  void do_accept();
  void do_tick();
  void on_snapshot(const ViewSnapshot& s);
  void broadcast(const std::shared_ptr<const std::string>& text);
  std::string scene_with_trails() const {
    nlohmann::json j = scene_object(scene);
    nlohmann::json all = nlohmann::json::array();
    for (const auto& trail : trails) {
      nlohmann::json points = nlohmann::json::array();
      for (const auto& p : trail) points.push_back({p.x, p.y});
      all.push_back(std::move(points));
    }
    j["trails"] = std::move(all);
    return j.dump();
  }
};

/// One browser's WebSocket: one write in flight, at most one message waiting
/// (the newest state replaces an older waiting one).
class WsSession : public std::enable_shared_from_this<WsSession> {
 public:
  WsSession(tcp::socket socket, LiveView::Impl& impl) : ws_(std::move(socket)), impl_(impl) {}

  void run(http::request<http::string_body> request) {
    ws_.set_option(websocket::stream_base::timeout::suggested(beast::role_type::server));
    ws_.async_accept(request,
                     [self = shared_from_this()](beast::error_code ec) { self->on_accept(ec); });
  }

  /// Queues `text` to be sent; a waiting state that was not sent yet is dropped.
  void send(std::shared_ptr<const std::string> text) {
    if (!open_) return;
    if (writing_) {
      waiting_ = std::move(text);
      return;
    }
    do_write(std::move(text));
  }

  void close() {
    if (!open_) return;
    open_ = false;
    beast::error_code ignored;
    beast::get_lowest_layer(ws_).socket().close(ignored);
  }

 private:
  void on_accept(beast::error_code ec) {
    if (ec) return fail(ec, "accept");
    open_ = true;
    impl_.sessions.push_back(weak_from_this());
    ++impl_.view.clients_;
    ws_.text(true);
    send(std::make_shared<const std::string>(impl_.scene_with_trails()));
    if (impl_.state_text) send(impl_.state_text);
    do_read();
  }

  void do_read() {
    ws_.async_read(
        in_, [self = shared_from_this()](beast::error_code ec, std::size_t) { self->on_read(ec); });
  }
  void on_read(beast::error_code ec) {
    if (ec) return fail(ec, "read");
    in_.consume(in_.size());  // the page sends nothing we use
    do_read();
  }

  void do_write(std::shared_ptr<const std::string> text) {
    writing_ = true;
    current_ = std::move(text);
    ws_.async_write(
        asio::buffer(*current_),
        [self = shared_from_this()](beast::error_code ec, std::size_t) { self->on_write(ec); });
  }
  void on_write(beast::error_code ec) {
    writing_ = false;
    current_.reset();
    if (ec) return fail(ec, "write");
    ++impl_.view.sent_;
    if (waiting_) do_write(std::move(waiting_));
  }

  void fail(beast::error_code ec, const char* what) {
    if (open_) {
      open_ = false;
      --impl_.view.clients_;
    }
    waiting_.reset();
    if (ec != websocket::error::closed && ec != asio::error::operation_aborted) {
      spdlog::debug("view: browser {}: {}", what, ec.message());
    }
  }

  websocket::stream<beast::tcp_stream> ws_;
  LiveView::Impl& impl_;
  beast::flat_buffer in_;
  bool open_ = false;
  bool writing_ = false;
  std::shared_ptr<const std::string> current_, waiting_;
};

/// One HTTP connection: answers GET requests, hands a WebSocket upgrade of
/// /states to a WsSession.
class HttpSession : public std::enable_shared_from_this<HttpSession> {
 public:
  HttpSession(tcp::socket socket, LiveView::Impl& impl) : stream_(std::move(socket)), impl_(impl) {}

  void do_read() {
    request_ = {};
    stream_.expires_after(std::chrono::seconds(30));
    http::async_read(
        stream_, buffer_, request_,
        [self = shared_from_this()](beast::error_code ec, std::size_t) { self->on_read(ec); });
  }

 private:
  void on_read(beast::error_code ec) {
    if (ec) return;  // closed, timed out or not HTTP: nothing to answer
    const std::string target(request_.target());
    if (websocket::is_upgrade(request_)) {
      if (target == "/states") {
        stream_.expires_never();
        std::make_shared<WsSession>(stream_.release_socket(), impl_)->run(std::move(request_));
        return;
      }
    }
    auto response = std::make_shared<http::response<http::string_body>>();
    response->version(request_.version());
    response->keep_alive(request_.keep_alive());
    response->set(http::field::server, "piconet-leader");
    response->set(http::field::cache_control, "no-store");
    if (request_.method() != http::verb::get) {
      response->result(http::status::method_not_allowed);
      response->set(http::field::content_type, "text/plain");
      response->body() = "only GET\n";
    } else if (target == "/" || target == "/index.html") {
      response->set(http::field::content_type, "text/html; charset=utf-8");
      response->body() = live_view_page();
    } else if (target == "/scene.json") {
      response->set(http::field::content_type, "application/json");
      response->body() = impl_.scene_with_trails();
    } else if (target == "/state.json") {
      response->set(http::field::content_type, "application/json");
      response->body() = impl_.state_text ? *impl_.state_text : "null";
    } else {
      response->result(http::status::not_found);
      response->set(http::field::content_type, "text/plain");
      response->body() = "not found: " + target + "\n";
    }
    response->prepare_payload();
    http::async_write(stream_, *response,
                      [self = shared_from_this(), response](beast::error_code e, std::size_t) {
                        if (e) return;
                        if (response->keep_alive()) {
                          self->do_read();
                        } else {
                          beast::error_code ignored;
                          self->stream_.socket().shutdown(tcp::socket::shutdown_send, ignored);
                        }
                      });
  }

  beast::tcp_stream stream_;
  LiveView::Impl& impl_;
  beast::flat_buffer buffer_;
  http::request<http::string_body> request_;
};

void LiveView::Impl::do_accept() {
  acceptor.async_accept([this](beast::error_code ec, tcp::socket socket) {
    if (stopping) return;
    if (!ec) std::make_shared<HttpSession>(std::move(socket), *this)->do_read();
    do_accept();
  });
}

void LiveView::Impl::do_tick() {
  view.wanted_.store(true, std::memory_order_relaxed);
  if (auto snapshot = view.slot_.take()) on_snapshot(*snapshot);
  if (stopping) return;
  timer.expires_after(std::chrono::microseconds(1'000'000 / kRateHz));
  timer.async_wait([this](beast::error_code ec) {
    if (!ec) do_tick();
  });
}

void LiveView::Impl::on_snapshot(const ViewSnapshot& s) {
  const auto now = Clock::now();
  if (!rate_ref || s.k < rate_ref->second) {
    rate_ref = {now, s.k};
  } else if (now - rate_ref->first >= std::chrono::seconds(1)) {
    rate = static_cast<double>(s.k - rate_ref->second) /
           std::chrono::duration<double>(now - rate_ref->first).count();
    rate_ref = {now, s.k};
  }
  if (s.phase == "done" || s.phase == "failed") rate = 0.0;
  for (std::size_t i = 0; i < s.robots.size() && i < trails.size(); ++i) {
    auto& trail = trails[i];
    const Point p{s.robots[i].pose.x, s.robots[i].pose.y};
    if (!trail.empty() && std::hypot(p.x - trail.back().x, p.y - trail.back().y) < 1e-6) continue;
    if (trail.size() >= kTrailCap) {
      std::size_t j = 0;
      for (std::size_t i2 = 0; i2 < trail.size(); i2 += 2) trail[j++] = trail[i2];
      trail.resize(j);
    }
    trail.push_back(p);
  }
  state_text = std::make_shared<const std::string>(snapshot_json(s, rate));
  broadcast(state_text);
}

void LiveView::Impl::broadcast(const std::shared_ptr<const std::string>& text) {
  for (auto it = sessions.begin(); it != sessions.end();) {
    if (auto session = it->lock()) {
      session->send(text);
      ++it;
    } else {
      it = sessions.erase(it);
    }
  }
}

LiveView::LiveView(ViewScene scene, std::uint16_t port)
    : impl_(std::make_unique<Impl>(*this, std::move(scene))) {
  beast::error_code ec;
  const tcp::endpoint where(asio::ip::make_address_v4("127.0.0.1"), port);
  impl_->acceptor.open(where.protocol(), ec);
  if (!ec) impl_->acceptor.set_option(asio::socket_base::reuse_address(true), ec);
  if (!ec) impl_->acceptor.bind(where, ec);
  if (!ec) impl_->acceptor.listen(asio::socket_base::max_listen_connections, ec);
  if (ec) {
    throw net::NetError("view: cannot listen on 127.0.0.1:" + std::to_string(port) + ": " +
                        ec.message());
  }
  port_ = impl_->acceptor.local_endpoint().port();
  impl_->do_accept();
  impl_->do_tick();
  thread_ = std::thread([impl = impl_.get()] { impl->io.run(); });
}

LiveView::~LiveView() { stop(); }

std::string LiveView::url() const { return "http://127.0.0.1:" + std::to_string(port_) + "/"; }

void LiveView::stop() {
  if (!thread_.joinable()) return;
  // Send the last state, give the writes a moment, then close everything.
  asio::post(impl_->io, [impl = impl_.get()] {
    impl->stopping = true;
    impl->timer.cancel();
    if (auto snapshot = impl->view.slot_.take()) impl->on_snapshot(*snapshot);
    impl->timer.expires_after(std::chrono::milliseconds(200));
    impl->timer.async_wait([impl](beast::error_code) {
      beast::error_code ignored;
      impl->acceptor.close(ignored);
      for (auto& w : impl->sessions) {
        if (auto s = w.lock()) s->close();
      }
      impl->io.stop();
    });
  });
  thread_.join();
}

}  // namespace piconet::view
