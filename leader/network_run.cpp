#include "leader/network_run.hpp"

#include <boost/asio/io_context.hpp>
#include <boost/asio/signal_set.hpp>
#include <csignal>
#include <memory>
#include <utility>

#include "net/endpoint.hpp"
#include "net/hub.hpp"

namespace piconet::leader {

int run_network(const Scenario& scenario, const NetworkOptions& options) {
  boost::asio::io_context io;
  const net::Endpoint listen =
      net::Endpoint::parse(options.listen.value_or(scenario.transport.listen));
  net::HubOptions hub_options;
  hub_options.max_followers = static_cast<std::size_t>(scenario.transport.max_followers);
  hub_options.make_link = options.make_link;
  net::Hub hub(io.get_executor(), listen, hub_options);
  boost::asio::signal_set signals(io, SIGINT, SIGTERM);
  LeaderRun run(io.get_executor(), scenario, options, hub, hub.local_endpoint().to_string(), [&] {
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
