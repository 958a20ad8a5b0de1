#include "net/follower_link.hpp"

#include <utility>

namespace piconet::net {

FollowerLink::FollowerLink(SessionOptions options) : options_(std::move(options)) {}

FollowerLink::~FollowerLink() { close(); }

void FollowerLink::connect(const Endpoint& leader, std::chrono::milliseconds timeout,
                           std::optional<Endpoint> local) {
  close();
  io_.restart();
  std::optional<ConnectResult> result;
  async_connect(io_.get_executor(), leader, ConnectOptions{timeout, std::move(local)},
                [&result](ConnectResult r) { result = std::move(r); });
  while (!result && io_.run_one() > 0) {
  }
  if (!result) throw NetError(leader.to_string() + ": connect did not complete");
  if (result->ec) throw NetError(result->error);
  ended_ = false;
  end_reason_.clear();
  inbox_.clear();
  session_ = Session::create(std::move(result->socket), options_);
  session_->start([this](std::string body) { inbox_.push_back(std::move(body)); },
                  [this](const SessionEnd& why) {
                    ended_ = true;
                    end_reason_ = why.what;
                  });
}

void FollowerLink::throw_ended() const {
  throw NetError(end_reason_.empty() ? std::string("link to the leader is not open")
                                     : "link to the leader ended: " + end_reason_);
}

void FollowerLink::send(std::string_view body) {
  if (!session_ || ended_) throw_ended();
  session_->send(body);
  while (!ended_ && session_->pending_writes() > 0) {
    if (io_.run_one() == 0) break;
  }
  if (ended_) throw_ended();
}

std::optional<std::string> FollowerLink::receive(std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (inbox_.empty() && !ended_ && session_) {
    if (timeout.count() <= 0) {
      io_.poll();
      break;
    }
    if (io_.run_one_until(deadline) == 0) {
      if (std::chrono::steady_clock::now() >= deadline) break;
      if (io_.stopped()) io_.restart();
    }
  }
  if (!inbox_.empty()) {
    std::string body = std::move(inbox_.front());
    inbox_.pop_front();
    return body;
  }
  if (ended_ || !session_) throw_ended();
  return std::nullopt;
}

void FollowerLink::close() {
  if (session_) session_->stop();
  session_.reset();
  // Let the stopped session's aborted handlers run so that nothing is left
  // holding the socket.
  io_.restart();
  io_.poll();
}

}  // namespace piconet::net
