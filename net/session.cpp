#include "net/session.hpp"

#include <sys/socket.h>

#include <utility>

#include <boost/asio/buffer.hpp>
#include <boost/asio/error.hpp>
#include <boost/asio/post.hpp>
#include <boost/asio/write.hpp>

namespace piconet::net {
namespace {

constexpr std::size_t kReadChunkBytes = 16 * 1024;
constexpr std::chrono::milliseconds kDrainTime{1000};
constexpr const char* kClosedAfterSend = "closed after the last write";

std::string peer_of(Protocol::socket& socket) {
  boost::system::error_code ec;
  const auto remote = socket.remote_endpoint(ec);
  if (ec) return "(unknown peer)";
  try {
    return from_socket_endpoint(remote).to_string();
  } catch (const NetError&) {
    return "(unknown peer)";
  }
}

}  // namespace

std::shared_ptr<Session> Session::create(Protocol::socket socket, SessionOptions options) {
  return std::shared_ptr<Session>(new Session(std::move(socket), std::move(options)));
}

Session::Session(Protocol::socket socket, SessionOptions options)
    : socket_(std::move(socket)),
      read_timer_(socket_.get_executor()),
      options_(std::move(options)),
      decoder_(options_.max_frame_bytes),
      peer_(peer_of(socket_)),
      read_buffer_(kReadChunkBytes) {}

Session::~Session() { close_now(); }

void Session::start(FrameHandler on_frame, EndHandler on_end) {
  if (started_ || ended_) return;
  started_ = true;
  // Non-blocking, so that a write on an idle socket can be done at once
  // (see transmit).
  boost::system::error_code ignored;
  socket_.non_blocking(true, ignored);
  on_frame_ = std::move(on_frame);
  on_end_ = std::move(on_end);
  last_read_ = std::chrono::steady_clock::now();
  arm_read_timer();
  if (options_.auth && options_.auth->role == SessionAuth::Role::kFollower) {
    nonce_ = random_nonce();
    std::string frame;
    acl::append_frame(follower_hello(options_.auth->robot, nonce_), frame,
                      options_.max_frame_bytes);
    transmit(std::move(frame));
  }
  do_read();
}

bool Session::send(std::string_view body) {
  if (ended_ || closing_ || overflowed_) return false;
  if (options_.auth && !mac_) {
    if (body.size() + kAuthTrailerBytes > options_.max_frame_bytes) {
      acl::append_frame(std::string(body.size() + kAuthTrailerBytes, ' '), sealed_,
                        options_.max_frame_bytes);  // throws the FrameError
    }
    held_.emplace_back(body);  // sealed once the handshake is done
    return true;
  }
  transmit_body(body);
  return true;
}

void Session::transmit_body(std::string_view body) {
  const std::size_t trailer = mac_ ? kAuthTrailerBytes : 0;
  if (!options_.link) return frame_and_put(body);
  if (body.size() + trailer > options_.max_frame_bytes) {
    // A local error, thrown here as without a link layer (not from a timer).
    std::string ignored;
    acl::append_frame(std::string(body.size() + trailer, ' '), ignored, options_.max_frame_bytes);
  }
  std::weak_ptr<Session> weak = weak_from_this();
  options_.link->on_send(std::string(body), acl::kFrameHeaderBytes + body.size() + trailer,
                         [weak](std::string b) {
                           if (auto self = weak.lock()) self->frame_and_put(b);
                         });
}

void Session::frame_and_put(std::string_view body) {
  if (ended_ || overflowed_) return;
  std::string frame;
  if (mac_) {
    sealed_.assign(body);
    mac_->seal(sealed_);
    frame.reserve(acl::kFrameHeaderBytes + sealed_.size());
    acl::append_frame(sealed_, frame, options_.max_frame_bytes);
  } else {
    frame.reserve(acl::kFrameHeaderBytes + body.size());
    acl::append_frame(body, frame, options_.max_frame_bytes);
  }
  transmit(std::move(frame));
}

// --- authentication ---------------------------------------------------------

void Session::receive(std::string body) {
  const std::size_t frame_bytes = acl::kFrameHeaderBytes + body.size();  // trailer included
  if (!options_.auth) return deliver(std::move(body), frame_bytes);
  if (!mac_) return on_hello(body);
  if (const std::string bad = mac_->open(body); !bad.empty()) {
    return fail(boost::system::errc::make_error_code(boost::system::errc::permission_denied),
                "not authenticated: frame " + std::to_string(mac_->received() + 1) +
                    " after the hello: " + bad);
  }
  deliver(std::move(body), frame_bytes);
}

void Session::on_hello(std::string_view body) {
  const auto refuse = [this](const std::string& why) {
    fail(boost::system::errc::make_error_code(boost::system::errc::permission_denied),
         "not authenticated: " + why);
  };
  const SessionAuth& auth = *options_.auth;
  try {
    if (auth.role == SessionAuth::Role::kLeader) {
      const FollowerHello hello = parse_follower_hello(body);
      const Key* key = auth.keys.find(hello.robot);
      if (!key) return refuse("no key for robot '" + hello.robot + "' and no piconet key");
      nonce_ = random_nonce();
      std::string frame;
      acl::append_frame(leader_hello(nonce_), frame, options_.max_frame_bytes);
      transmit(std::move(frame));
      mac_ = std::make_unique<FrameMac>(session_key(*key, nonce_, hello.nonce, hello.robot),
                                        Direction::kToFollower);
      authenticated_as_ = hello.robot;
      return;
    }
    const Nonce leader_nonce = parse_leader_hello(body);
    const Key* key = auth.keys.find(auth.robot);
    if (!key) return refuse("no key for robot '" + auth.robot + "' and no piconet key");
    mac_ = std::make_unique<FrameMac>(session_key(*key, leader_nonce, nonce_, auth.robot),
                                      Direction::kToLeader);
    authenticated_as_ = auth.robot;
  } catch (const AuthError& e) {
    return refuse(e.what());
  }
  auto held = std::move(held_);
  held_.clear();
  for (const auto& b : held) transmit_body(b);
  if (closing_ && pending_writes() == 0) drain();
}

void Session::close_after_send(std::string_view body) {
  if (ended_ || closing_) return;
  if (!body.empty()) send(body);
  closing_ = true;
  if (pending_writes() == 0) drain();
}

void Session::stop() {
  on_frame_ = nullptr;
  on_end_ = nullptr;
  ended_ = true;
  close_now();
}

// --- the socket and the link-layer seam ------------------------------------

void Session::transmit(std::string f) {
  if (ended_ || overflowed_) return;
  if (in_flight_.empty() && write_queue_.empty() && socket_.non_blocking()) {
    // Idle socket: write at once. A completed async_write would post its
    // handler, one more trip through the scheduler per frame. What does not
    // fit (or an error) goes the queued way, so errors are still reported
    // from a handler, never from inside send().
    boost::system::error_code ec;
    const std::size_t n = socket_.write_some(boost::asio::buffer(f), ec);
    if (!ec && n == f.size()) {
      ++frames_sent_;
      return;
    }
    if (!ec && n > 0) f.erase(0, n);
  }
  if (queued_bytes_ + f.size() > options_.max_queued_bytes) return overflow();
  queued_bytes_ += f.size();
  write_queue_.push_back(std::move(f));
  if (in_flight_.empty()) do_write();
}

void Session::deliver(std::string body, std::size_t frame_bytes) {
  const auto up = [this](std::string b) {
    if (ended_ || closing_ || !on_frame_) return;
    ++frames_received_;
    on_frame_(std::move(b));
  };
  if (!options_.link) return up(std::move(body));
  std::weak_ptr<Session> weak = weak_from_this();
  options_.link->on_receive(std::move(body), frame_bytes, [weak, up](std::string b) {
    if (auto self = weak.lock()) up(std::move(b));
  });
}

// --- reading ----------------------------------------------------------------

void Session::do_read() {
  socket_.async_read_some(boost::asio::buffer(read_buffer_),
                          [self = shared_from_this()](const boost::system::error_code& ec,
                                                      std::size_t n) { self->on_read(ec, n); });
}

void Session::on_read(const boost::system::error_code& ec, std::size_t n) {
  if (ended_) return;
  if (draining_) {
    if (ec) return end({{}, kClosedAfterSend});
    return do_read();  // discard
  }
  if (ec) {
    if (ec != boost::asio::error::eof) return fail(ec, "read failed: " + ec.message());
    try {
      decoder_.finish();
    } catch (const acl::FrameError& e) {
      return fail(ec, std::string("peer closed the connection inside a frame: ") + e.what());
    }
    return fail(ec, "peer closed the connection");
  }
  last_read_ = std::chrono::steady_clock::now();
  std::string frame_error;
  try {
    decoder_.feed(std::string_view(read_buffer_.data(), n));
  } catch (const acl::FrameError& e) {
    frame_error = e.what();  // the frames before the refused header still count
  }
  while (auto body = decoder_.next()) {
    receive(std::move(*body));
    if (ended_) return;  // the application stopped us from its handler
  }
  if (!frame_error.empty()) {
    return fail(boost::system::errc::make_error_code(boost::system::errc::bad_message),
                "bad frame: " + frame_error);
  }
  do_read();
}

void Session::arm_read_timer() {
  if (options_.read_timeout.count() <= 0 || ended_) return;
  read_timer_.expires_at(last_read_ + options_.read_timeout);
  read_timer_.async_wait([self = shared_from_this()](const boost::system::error_code& ec) {
    self->on_read_timer(ec);
  });
}

void Session::on_read_timer(const boost::system::error_code& ec) {
  if (ended_ || draining_ || ec == boost::asio::error::operation_aborted) return;
  // One timer for the whole session: when data came meanwhile, wait again
  // until the new deadline instead of re-arming on every read.
  if (std::chrono::steady_clock::now() < last_read_ + options_.read_timeout)
    return arm_read_timer();
  fail(boost::system::errc::make_error_code(boost::system::errc::timed_out),
       "nothing received for " + std::to_string(options_.read_timeout.count()) + " ms");
}

// --- writing: one async_write in flight, carrying every frame queued --------

void Session::do_write() {
  in_flight_.assign(std::make_move_iterator(write_queue_.begin()),
                    std::make_move_iterator(write_queue_.end()));
  write_queue_.clear();
  std::vector<boost::asio::const_buffer> buffers;
  buffers.reserve(in_flight_.size());
  in_flight_bytes_ = 0;
  for (const auto& f : in_flight_) {
    buffers.emplace_back(boost::asio::buffer(f));
    in_flight_bytes_ += f.size();
  }
  boost::asio::async_write(socket_, buffers,
                           [self = shared_from_this()](const boost::system::error_code& ec,
                                                       std::size_t) { self->on_write(ec); });
}

void Session::on_write(const boost::system::error_code& ec) {
  if (ended_) return;
  if (ec) return fail(ec, "write failed: " + ec.message());
  frames_sent_ += in_flight_.size();
  queued_bytes_ -= in_flight_bytes_;
  in_flight_bytes_ = 0;
  in_flight_.clear();
  if (!write_queue_.empty()) return do_write();
  if (closing_) drain();
}

// Everything is written: send FIN and read (discarding) until the peer closes
// too, so that unread input does not turn our close into a reset that could
// destroy the last frame before the peer has read it. Bounded by kDrainTime.
// RFCOMM has no half-close: shutdown(SHUT_WR) closes the channel both ways
// (DISC), and a peer that is still writing a reply then fails with "not
// connected" before it has read our last frame. There we only wait for the
// peer to close.
void Session::drain() {
  if (draining_ || ended_) return;
  draining_ = true;
  boost::system::error_code ignored;
  const auto local = socket_.local_endpoint(ignored);
  if (ignored || local.protocol().family() != AF_BLUETOOTH) {
    socket_.shutdown(Protocol::socket::shutdown_send, ignored);
  }
  read_timer_.expires_after(kDrainTime);
  read_timer_.async_wait([self = shared_from_this()](const boost::system::error_code& ec) {
    if (ec != boost::asio::error::operation_aborted) self->end({{}, kClosedAfterSend});
  });
  if (!started_) end({{}, kClosedAfterSend});
}

// --- ending -----------------------------------------------------------------

// The peer does not read: drop what is queued and end from a handler (never
// from inside send(), whose caller may be iterating over its peers).
void Session::overflow() {
  overflowed_ = true;
  write_queue_.clear();
  boost::asio::post(socket_.get_executor(), [self = shared_from_this()] {
    self->fail(boost::system::errc::make_error_code(boost::system::errc::no_buffer_space),
               "send queue over " + std::to_string(self->options_.max_queued_bytes) +
                   " bytes: the peer does not read its frames");
  });
}

void Session::fail(const boost::system::error_code& ec, std::string what) {
  if (options_.auth && !mac_ && ec != boost::system::errc::permission_denied) {
    what += options_.auth->role == SessionAuth::Role::kFollower
                ? " (before the leader's hello: does the leader have the key?)"
                : " (before the follower's hello)";
  }
  end({ec, peer_ + ": " + what});
}

void Session::end(const SessionEnd& why) {
  if (ended_) return;
  ended_ = true;
  close_now();
  auto handler = std::move(on_end_);
  on_end_ = nullptr;
  on_frame_ = nullptr;  // breaks cycles through handlers that hold this session
  if (handler) handler(why);
}

void Session::close_now() {
  boost::system::error_code ignored;
  read_timer_.cancel();
  if (socket_.is_open()) {
    socket_.shutdown(Protocol::socket::shutdown_both, ignored);
    socket_.close(ignored);
  }
  write_queue_.clear();
  held_.clear();
}

}  // namespace piconet::net
