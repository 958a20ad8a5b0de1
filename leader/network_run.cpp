#include "leader/network_run.hpp"

#include <sys/resource.h>
#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/address.hpp>
#include <boost/asio/signal_set.hpp>

#include <cerrno>
#include <csignal>
#include <cstring>
#include <memory>
#include <utility>

#include "common/link/lockstep_links.hpp"
#include "net/endpoint.hpp"
#include "net/hub.hpp"
#include "net/realtime_link.hpp"

#include <spdlog/spdlog.h>

namespace piconet::leader {

bool is_loopback(const net::Endpoint& endpoint) {
  if (!endpoint.is_tcp()) return false;
  const std::string& host = endpoint.tcp().host;
  if (host == "localhost") return true;
  boost::system::error_code ec;
  const auto address = boost::asio::ip::make_address(host, ec);
  return !ec && address.is_loopback();
}

namespace {

/// Raises the soft limit of open descriptors to the hard one, so that the
/// cap on unjoined connections (net::HubOptions::max_unjoined) stays far
/// below it.
void raise_descriptor_limit() {
  rlimit limit{};
  if (getrlimit(RLIMIT_NOFILE, &limit) != 0) {
    spdlog::warn("leader: getrlimit(RLIMIT_NOFILE): {}", std::strerror(errno));
    return;
  }
  if (limit.rlim_cur >= limit.rlim_max) return;
  const rlim_t was = limit.rlim_cur;
  limit.rlim_cur = limit.rlim_max;
  if (setrlimit(RLIMIT_NOFILE, &limit) != 0) {
    spdlog::warn("leader: setrlimit(RLIMIT_NOFILE, {}): {} (errno {})",
                 static_cast<unsigned long long>(limit.rlim_max), std::strerror(errno), errno);
    return;
  }
  spdlog::debug("leader: descriptor limit raised from {} to {}",
                static_cast<unsigned long long>(was),
                static_cast<unsigned long long>(limit.rlim_max));
}

}  // namespace

int run_network(const Scenario& scenario, const NetworkOptions& options) {
  raise_descriptor_limit();
  boost::asio::io_context io;
  const net::Endpoint listen =
      net::Endpoint::parse(options.listen.value_or(scenario.transport.listen));
  net::HubOptions hub_options;
  hub_options.max_followers = static_cast<std::size_t>(scenario.transport.max_followers);
  NetworkOptions run_options = options;
  hub_options.make_link = options.make_link;
  if (!options.make_link && scenario.clock.mode == ClockSpec::Mode::kRealtime &&
      link::has_link_model(scenario)) {
    // Realtime under link models: this process runs both directions of every
    // link, and the bluetooth-br piconet's one schedule (net/realtime_link.hpp).
    auto links = net::RealtimeLinks::create(io.get_executor(), link::link_specs(scenario));
    hub_options.make_link = [links](const net::Peer& peer) { return links->layer(peer.id); };
    run_options.realtime_links = std::move(links);
  }
  if (!options.keys.empty()) {
    auto auth = std::make_shared<net::SessionAuth>();
    auth->role = net::SessionAuth::Role::kLeader;
    auth->keys = options.keys;
    hub_options.auth = std::move(auth);
  }
  net::Hub hub(io.get_executor(), listen, hub_options);
  if (!options.keys.empty()) {
    spdlog::info("leader: every frame authenticated (HMAC-SHA256; {} robot key(s){})",
                 options.keys.robots.size(), options.keys.piconet ? " and a piconet key" : "");
  } else if (!is_loopback(listen)) {
    spdlog::warn(
        "leader: listening on {} without a key: anyone who can reach it can join as any robot "
        "and cancel the run (--key FILE authenticates every frame)",
        hub.local_endpoint().to_string());
  }
  boost::asio::signal_set signals(io, SIGINT, SIGTERM);
  LeaderRun run(io.get_executor(), scenario, run_options, hub, hub.local_endpoint().to_string(),
                [&] {
                  signals.cancel();
                  hub.stop();
                });
  signals.async_wait([&](const boost::system::error_code& ec, int signo) {
    if (!ec) run.interrupt(signo);
  });
  hub.start(
      {.on_connect = [&](const net::Peer& p) { run.on_connect(p); },
       .on_frame = [&](const net::Peer& p, std::string body) { run.on_frame(p, std::move(body)); },
       .on_disconnect = [&](const net::Peer& p,
                            const net::SessionEnd& why) { run.on_disconnect(p, why); }});
  run.start();
  io.run();
  return run.exit_code();
}

}  // namespace piconet::leader
