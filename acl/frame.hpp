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
std::string make_frame(std::string_view body,
                       std::size_t max_frame_bytes = kDefaultMaxFrameBytes);

/// Streaming decoder: feed arbitrary chunks, take whole frame bodies out.
/// A header announcing more than the maximum is refused (FrameError) as soon
/// as its 4 bytes are in, before any body byte is buffered.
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

 private:
  std::size_t max_;
  std::string buffer_;
  std::size_t read_pos_ = 0;
  std::uint64_t consumed_ = 0;
};

}  // namespace piconet::acl
