#include "net/hub.hpp"

#include <spdlog/spdlog.h>

#include <utility>

namespace piconet::net {

void HubOptions::validate(const Endpoint& listen) const {
  if (max_followers == 0) throw NetError("max_followers = 0: must be at least 1");
  if (listen.is_rfcomm() && max_followers > kMaxRfcommFollowers) {
    throw NetError("max_followers = " + std::to_string(max_followers) +
                   ": an RFCOMM piconet holds at most 7 active followers");
  }
}

std::string_view to_string(JoinResult result) {
  switch (result) {
    case JoinResult::kJoined:
      return "joined";
    case JoinResult::kFull:
      return "piconet full";
    case JoinResult::kDuplicateName:
      return "name already joined";
    case JoinResult::kAlreadyJoined:
      return "session already joined";
    case JoinResult::kUnknownPeer:
      return "no such session";
  }
  return "?";
}

Hub::Hub(const boost::asio::any_io_executor& executor, const Endpoint& listen, HubOptions options)
    : executor_(executor), options_(std::move(options)) {
  options_.validate(listen);
  listener_ = Listener::open(executor_, listen);
}

Hub::~Hub() { stop(); }

void Hub::start(Handlers handlers) {
  handlers_ = std::move(handlers);
  listener_->start([this](Protocol::socket socket) { on_accept(std::move(socket)); },
                   [this](const std::string& what) {
                     if (const auto left_out = accept_log_.allow()) {
                       spdlog::warn("leader: {}{}", what, LogLimit::suffix(*left_out));
                     }
                   });
}

void Hub::stop() {
  if (stopped_) return;
  stopped_ = true;
  listener_->stop();
  auto peers = std::move(peers_);
  peers_.clear();
  by_name_.clear();
  for (auto& [id, entry] : peers) entry.session->stop();
  handlers_ = {};
}

void Hub::on_accept(Protocol::socket socket) {
  if (stopped_) return;
  if (peers_.size() - by_name_.size() >= options_.max_unjoined) {
    ++refused_unjoined_;
    if (const auto left_out = over_cap_log_.allow()) {
      spdlog::warn("leader: {} connections have not joined (the cap); closing a new one{}",
                   options_.max_unjoined, LogLimit::suffix(*left_out));
    }
    boost::system::error_code ignored;
    socket.close(ignored);
    return;
  }
  const PeerId id = next_id_++;
  SessionOptions session_options;
  session_options.max_frame_bytes = options_.max_frame_bytes;
  session_options.read_timeout = options_.read_timeout;
  session_options.auth = options_.auth;
  session_options.max_queued_bytes = options_.max_queued_bytes;
  Peer peer;
  peer.id = id;
  peer.address = "(unknown peer)";
  boost::system::error_code ec;
  const auto remote = socket.remote_endpoint(ec);
  try {
    if (!ec) peer.address = from_socket_endpoint(remote).to_string();
  } catch (const NetError&) {
  }
  if (options_.make_link) session_options.link = options_.make_link(peer);
  auto session = Session::create(std::move(socket), std::move(session_options));
  Entry& entry = peers_[id];
  entry.session = session;
  entry.peer = std::move(peer);
  // The handlers capture the hub: sessions never outlive it (stop() in ~Hub
  // stops them, and a stopped session calls nothing).
  session->start(
      [this, id](std::string body) {
        const auto it = peers_.find(id);
        if (it == peers_.end() || !handlers_.on_frame) return;
        Entry& entry = it->second;
        if (entry.peer.authenticated_as.empty()) {
          entry.peer.authenticated_as = entry.session->authenticated_as();
        }
        const Peer peer = entry.peer;  // the handler may close it
        handlers_.on_frame(peer, std::move(body));
      },
      [this, id](const SessionEnd& why) { on_end(id, why); });
  if (handlers_.on_connect) handlers_.on_connect(entry.peer);
}

void Hub::on_end(PeerId id, const SessionEnd& why) {
  const auto it = peers_.find(id);
  if (it == peers_.end()) return;
  const Peer peer = it->second.peer;
  const auto keep_alive = it->second.session;  // we are inside one of its handlers
  forget(id);
  if (handlers_.on_disconnect) handlers_.on_disconnect(peer, why);
}

void Hub::forget(PeerId id) {
  const auto it = peers_.find(id);
  if (it == peers_.end()) return;
  const auto named = by_name_.find(it->second.peer.name);
  if (named != by_name_.end() && named->second == id) by_name_.erase(named);
  peers_.erase(it);
}

JoinResult Hub::join(PeerId id, const std::string& name) {
  const auto it = peers_.find(id);
  if (it == peers_.end() || !it->second.session->is_open()) return JoinResult::kUnknownPeer;
  if (!it->second.peer.name.empty()) return JoinResult::kAlreadyJoined;
  if (by_name_.count(name)) return JoinResult::kDuplicateName;
  if (full()) return JoinResult::kFull;
  it->second.peer.name = name;
  by_name_[name] = id;
  return JoinResult::kJoined;
}

bool Hub::send(PeerId id, std::string_view body) {
  const auto it = peers_.find(id);
  return it != peers_.end() && it->second.session->send(body);
}

void Hub::send_and_close(PeerId id, std::string_view body) {
  const auto it = peers_.find(id);
  if (it == peers_.end()) return;
  // A closing session keeps its entry (so on_disconnect names it) but gives
  // up its name and its place in the piconet at once.
  const auto named = by_name_.find(it->second.peer.name);
  if (named != by_name_.end() && named->second == id) by_name_.erase(named);
  const auto session = it->second.session;
  session->close_after_send(body);
}

void Hub::close(PeerId id) {
  const auto it = peers_.find(id);
  if (it == peers_.end()) return;
  const auto session = it->second.session;
  forget(id);
  session->stop();
}

std::optional<Peer> Hub::peer(PeerId id) const {
  const auto it = peers_.find(id);
  if (it == peers_.end()) return std::nullopt;
  return it->second.peer;
}

}  // namespace piconet::net
