#pragma once
// One framed session over a stream socket, the same code for TCP and RFCOMM
// (asio::generic::stream_protocol). Callback style in the manner of Asio's
// chat server: named do_x/on_x handlers, one write in flight with the rest
// queued, one fail(ec, what) path. Single-threaded: every call and every
// handler runs on the io_context's one thread.
//
// Frames are acl's (4-byte big-endian length, then the body); bodies over
// max_frame_bytes are refused as soon as their header is in.
//
// The send/receive path passes through one place, the LinkLayer: between
// the application's frame bodies and the framing (and, with authentication,
// the seal). The default (none) is the ideal link. The wall-clock link models
// (net/realtime_link.hpp: faults, a Bluetooth BR/EDR piconet; DESIGN.md
// section 9) are a LinkLayer.
//
// With SessionOptions::auth the session authenticates its peer (net/auth.hpp,
// acl/PROTOCOL.md section "Authentication"): the follower's side sends its
// hello at start(), the leader's side answers it, and from then on every
// frame is sealed on send() and checked before it is handed up. A frame that
// fails a check (no MAC, a wrong MAC, out of sequence) ends the session with
// the reason; nothing unauthenticated reaches on_frame. Frames sent before
// the handshake completes wait, in order, and go out sealed once it has.

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include <boost/asio/steady_timer.hpp>
#include <boost/system/error_code.hpp>

#include "acl/frame.hpp"
#include "net/auth.hpp"
#include "net/endpoint.hpp"

namespace piconet::net {

/// Between the application and a session's framing. Both calls run on the
/// session's executor. `forward` may be called at once, later (from a timer
/// on the same executor), more than once, or never (the frame is lost);
/// calling it after the session stopped does nothing.
///
/// The layer sees message bodies, never the authentication trailer: on send
/// it sits before the seal (forward() frames the body, seals it with the next
/// sequence number and puts it on the socket), on receive after the MAC check
/// (forward() hands the checked body to the application). So a frame the
/// layer drops or holds back takes no sequence number, and the peer's check
/// of the sequence (net/auth.hpp) never sees a gap. `frame_bytes` is what the
/// frame takes on the stream: the 4-byte header, the body and, when the
/// session is authenticated, the 40-byte trailer (kAuthTrailerBytes). The
/// authentication handshake's hello frames do not pass the layer.
class LinkLayer {
 public:
  using Forward = std::function<void(std::string)>;
  virtual ~LinkLayer() = default;
  /// An outgoing body; forward() frames (seals) it and puts it on the socket.
  virtual void on_send(std::string body, std::size_t frame_bytes, const Forward& forward) = 0;
  /// An incoming body (checked, trailer removed); forward() hands it to the
  /// application.
  virtual void on_receive(std::string body, std::size_t frame_bytes, const Forward& forward) = 0;
};

/// 4 MiB: some 7,000 step messages of PROTOCOL.md's size (559 bytes) that a
/// peer has not read, on top of the kernel's socket buffers.
inline constexpr std::size_t kDefaultMaxQueuedBytes = 4 * 1024 * 1024;

struct SessionOptions {
  std::size_t max_frame_bytes = acl::kDefaultMaxFrameBytes;
  /// Close the session when nothing arrives for this long; zero = never.
  std::chrono::milliseconds read_timeout{0};
  /// Null = the ideal link.
  std::shared_ptr<LinkLayer> link;
  /// Null = no authentication (every frame is a bare message).
  std::shared_ptr<const SessionAuth> auth;
  /// Bytes queued for the socket at most (frames the peer has not read yet,
  /// beyond what the kernel buffers). A peer that does not read is dropped
  /// when its queue would pass this: the session ends with the reason.
  std::size_t max_queued_bytes = kDefaultMaxQueuedBytes;
};

/// Why a session ended. `ec` is empty for an end asked for by this side
/// (close_after_send); `what` is a sentence for logs and error messages.
struct SessionEnd {
  boost::system::error_code ec;
  std::string what;
};

class Session : public std::enable_shared_from_this<Session> {
 public:
  using FrameHandler = std::function<void(std::string body)>;
  using EndHandler = std::function<void(const SessionEnd&)>;

  /// `socket` is open and connected.
  static std::shared_ptr<Session> create(Protocol::socket socket, SessionOptions options = {});

  Session(const Session&) = delete;
  Session& operator=(const Session&) = delete;
  ~Session();

  /// Starts reading. on_frame gets each whole frame body in order; on_end is
  /// called once when the session ends other than by stop().
  void start(FrameHandler on_frame, EndHandler on_end);

  /// Frames `body` and queues it. Throws acl::FrameError when body exceeds
  /// max_frame_bytes (a local error). Returns false when the session has
  /// ended or is closing (the frame is dropped).
  bool send(std::string_view body);

  /// Sends `body` (if not empty), then closes once every queued frame is
  /// written: how a refuse reaches its peer before the session closes. Frames
  /// that arrive meanwhile are discarded.
  void close_after_send(std::string_view body = {});

  /// Closes socket and timers at once. No handler is called after stop().
  void stop();

  bool is_open() const { return !ended_; }
  /// Frames queued or being written (0 once ended).
  std::size_t pending_writes() const {
    return ended_ ? 0 : held_.size() + write_queue_.size() + in_flight_.size();
  }
  /// With auth: the robot named in the peer's hello (leader side) or this
  /// side's robot (follower side), once the handshake is done; frames handed
  /// up are authenticated under that robot's key. Empty otherwise.
  const std::string& authenticated_as() const { return authenticated_as_; }
  /// The peer's address as a URI ("tcp://127.0.0.1:40312"), fixed at creation.
  const std::string& peer() const { return peer_; }
  std::uint64_t frames_sent() const { return frames_sent_; }
  std::uint64_t frames_received() const { return frames_received_; }
  Protocol::socket::executor_type get_executor() { return socket_.get_executor(); }

 private:
  Session(Protocol::socket socket, SessionOptions options);

  // The one place between the application and the framing (see LinkLayer).
  void transmit_body(std::string_view body);
  void deliver(std::string body, std::size_t frame_bytes);
  // A whole frame to the socket.
  void transmit(std::string frame);
  // Authentication: every received body passes here first.
  void receive(std::string body);
  void on_hello(std::string_view body);
  void frame_and_put(std::string_view body);

  void do_read();
  void on_read(const boost::system::error_code& ec, std::size_t n);
  void do_write();
  void on_write(const boost::system::error_code& ec);
  void arm_read_timer();
  void on_read_timer(const boost::system::error_code& ec);
  void drain();
  void fail(const boost::system::error_code& ec, std::string what);
  void end(const SessionEnd& why);
  void close_now();
  void overflow();

  Protocol::socket socket_;
  boost::asio::steady_timer read_timer_;
  SessionOptions options_;
  acl::FrameDecoder decoder_;
  std::string peer_;
  std::vector<char> read_buffer_;
  std::deque<std::string> write_queue_;
  std::vector<std::string> in_flight_;  // the frames of the one write in flight
  std::unique_ptr<FrameMac> mac_;       // auth: set once the handshake is done
  Nonce nonce_{};                       // auth: this side's nonce
  std::vector<std::string> held_;       // auth: bodies sent before the handshake completed
  std::string sealed_;                  // auth: the body being sealed
  std::string authenticated_as_;
  std::size_t queued_bytes_ = 0;     // in write_queue_ and in_flight_
  std::size_t in_flight_bytes_ = 0;  // in in_flight_
  bool overflowed_ = false;          // the queue bound was passed: ending
  std::chrono::steady_clock::time_point last_read_;
  FrameHandler on_frame_;
  EndHandler on_end_;
  bool started_ = false;
  bool closing_ = false;   // close_after_send: no more sends, end when written
  bool draining_ = false;  // closing_ and all written: FIN sent, awaiting the peer's
  bool ended_ = false;
  std::uint64_t frames_sent_ = 0;
  std::uint64_t frames_received_ = 0;
};

}  // namespace piconet::net
