#include "acl/frame.hpp"

#include <algorithm>
#include <cassert>
#include <limits>

namespace piconet::acl {
namespace {

std::uint32_t read_be32(const char* p) {
  const auto b = [p](int i) {
    return static_cast<std::uint32_t>(static_cast<unsigned char>(p[i]));
  };
  return (b(0) << 24) | (b(1) << 16) | (b(2) << 8) | b(3);
}

}  // namespace

void append_frame(std::string_view body, std::string& out, std::size_t max_frame_bytes) {
  if (body.size() > max_frame_bytes) {
    throw FrameError("frame body of " + std::to_string(body.size()) +
                     " bytes exceeds the maximum of " + std::to_string(max_frame_bytes) + " bytes");
  }
  assert(body.size() <= std::numeric_limits<std::uint32_t>::max());
  const auto n = static_cast<std::uint32_t>(body.size());
  const char header[kFrameHeaderBytes] = {
      static_cast<char>((n >> 24) & 0xff), static_cast<char>((n >> 16) & 0xff),
      static_cast<char>((n >> 8) & 0xff), static_cast<char>(n & 0xff)};
  out.append(header, kFrameHeaderBytes);
  out.append(body);
}

std::string make_frame(std::string_view body, std::size_t max_frame_bytes) {
  std::string out;
  out.reserve(kFrameHeaderBytes + body.size());
  append_frame(body, out, max_frame_bytes);
  return out;
}

FrameDecoder::FrameDecoder(std::size_t max_frame_bytes) : max_(max_frame_bytes) {}

void FrameDecoder::feed(std::string_view bytes) {
  if (!error_.empty()) throw FrameError(error_);
  // Drop frames already taken once they are at least half the buffer, so a
  // long-lived session neither grows nor copies on every chunk.
  if (read_pos_ > 0 && read_pos_ >= buffer_.size() / 2) {
    buffer_.erase(0, read_pos_);
    complete_end_ -= read_pos_;
    read_pos_ = 0;
  }
  std::size_t pos = 0;
  while (pos < bytes.size()) {
    if (header_have_ < kFrameHeaderBytes) {
      if (header_have_ == 0) frame_start_ = consumed_;
      const std::size_t n = std::min(kFrameHeaderBytes - header_have_, bytes.size() - pos);
      buffer_.append(bytes.data() + pos, n);
      header_have_ += n;
      pos += n;
      consumed_ += n;
      if (header_have_ < kFrameHeaderBytes) break;
      const std::uint32_t length = read_be32(buffer_.data() + complete_end_);
      if (length > max_) {
        buffer_.resize(complete_end_);
        error_ = "frame header at byte " + std::to_string(frame_start_) + " announces " +
                 std::to_string(length) + " bytes, more than the maximum of " +
                 std::to_string(max_) + " bytes";
        throw FrameError(error_);
      }
      body_left_ = length;
    } else {
      const std::size_t n = std::min(body_left_, bytes.size() - pos);
      buffer_.append(bytes.data() + pos, n);
      body_left_ -= n;
      pos += n;
      consumed_ += n;
    }
    if (header_have_ == kFrameHeaderBytes && body_left_ == 0) {  // a whole frame
      complete_end_ = buffer_.size();
      header_have_ = 0;
    }
  }
}

std::optional<std::string> FrameDecoder::next() {
  if (read_pos_ == complete_end_) return std::nullopt;
  const std::uint32_t length = read_be32(buffer_.data() + read_pos_);
  std::string body(buffer_, read_pos_ + kFrameHeaderBytes, length);
  read_pos_ += kFrameHeaderBytes + length;
  if (read_pos_ == buffer_.size()) {  // nothing partial behind it: start afresh
    buffer_.clear();
    read_pos_ = complete_end_ = 0;
  }
  return body;
}

std::size_t FrameDecoder::pending_bytes() const { return buffer_.size() - complete_end_; }

std::uint64_t FrameDecoder::offset() const { return consumed_; }

void FrameDecoder::finish() const {
  if (!error_.empty()) throw FrameError(error_);
  if (header_have_ == 0) return;
  if (header_have_ < kFrameHeaderBytes) {
    throw FrameError("stream ended inside the frame header at byte " +
                     std::to_string(frame_start_) + ": " + std::to_string(header_have_) +
                     " of 4 header bytes arrived");
  }
  const std::uint32_t length = read_be32(buffer_.data() + complete_end_);
  throw FrameError("stream ended inside the frame at byte " + std::to_string(frame_start_) + ": " +
                   std::to_string(length - body_left_) + " of its " + std::to_string(length) +
                   " body bytes arrived");
}

}  // namespace piconet::acl
