#pragma once
// Stream framing (ours; FIPA defines none): a 4-byte big-endian length, then
// that many bytes of one SC00070 message.

#include <cstddef>
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>

namespace piconet::acl {

inline constexpr std::size_t kFrameHeaderBytes = 4;
inline constexpr std::size_t kDefaultMaxFrameBytes = 64 * 1024;

/// A frame that can not be accepted (too large, stream ended inside a frame).
class FrameError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Appends header + body to `out`. Throws FrameError when body exceeds max.
void append_frame(std::string_view body, std::string& out,
                  std::size_t max_frame_bytes = kDefaultMaxFrameBytes);
std::string make_frame(std::string_view body, std::size_t max_frame_bytes = kDefaultMaxFrameBytes);

/// Streaming decoder: feed arbitrary chunks, take whole frame bodies out.
/// A header announcing more than the maximum is refused (FrameError) as soon
/// as its 4 bytes are in, before any body byte is buffered. The error names
/// the announced length, the maximum and the header's byte offset in the
/// stream. Frames completed before the refused header can still be taken
/// with next(); after the refusal every feed() throws the same error again.
class FrameDecoder {
 public:
  explicit FrameDecoder(std::size_t max_frame_bytes = kDefaultMaxFrameBytes);
  void feed(std::string_view bytes);
  /// The next complete body, if any.
  std::optional<std::string> next();
  /// Bytes buffered that do not yet form a whole frame.
  std::size_t pending_bytes() const;
  /// Total bytes consumed so far (for byte offsets in errors).
  std::uint64_t offset() const;
  /// Call when the stream has ended: throws FrameError if it ended inside a
  /// frame (naming the frame's offset and how many of its bytes arrived).
  void finish() const;

 private:
  std::size_t max_;
  std::string buffer_;             ///< whole frames not yet taken, then the partial one
  std::size_t read_pos_ = 0;       ///< start of the first frame not yet taken
  std::size_t complete_end_ = 0;   ///< end of the last whole frame in buffer_
  std::size_t header_have_ = 0;    ///< header bytes of the partial frame received (0..4)
  std::size_t body_left_ = 0;      ///< body bytes of the partial frame still to come
  std::uint64_t consumed_ = 0;     ///< stream bytes accepted by feed()
  std::uint64_t frame_start_ = 0;  ///< stream offset of the partial frame's header
  std::string error_;              ///< non-empty once a header was refused
};

}  // namespace piconet::acl
