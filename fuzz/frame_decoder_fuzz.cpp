// libFuzzer target: the streaming frame decoder on arbitrary byte streams.
//
// The first input byte picks the maximum frame size (so that both accepted
// and refused headers are reached); the next bytes pick how the rest of the
// stream is split into chunks. Checked on every input: the decoder never
// crashes; re-framing the bodies it returns gives back exactly the bytes of
// the stream up to the last whole frame; a refusal happens only for a header
// that announces more than the maximum; finish() throws only when the stream
// ends inside a frame.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <string_view>

#include "acl/frame.hpp"

namespace {

void check(bool ok) {
  if (!ok) std::abort();
}

std::uint32_t be32(std::string_view s, std::size_t at) {
  auto b = [&](std::size_t i) {
    return static_cast<std::uint32_t>(static_cast<unsigned char>(s[at + i]));
  };
  return (b(0) << 24) | (b(1) << 16) | (b(2) << 8) | b(3);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using piconet::acl::FrameDecoder;
  using piconet::acl::FrameError;
  if (size < 2) return 0;
  const std::size_t max = static_cast<std::size_t>(data[0]) * 16;  // 0 .. 4080 bytes
  const std::size_t split_seed = data[1];
  const std::string_view stream(reinterpret_cast<const char*>(data + 2), size - 2);

  // Where the frames of the stream are, computed independently of the decoder.
  std::size_t whole_end = 0;  // end of the last whole frame before any refusal
  bool refused = false;
  for (std::size_t at = 0; at + 4 <= stream.size();) {
    const std::uint32_t length = be32(stream, at);
    if (length > max) {
      refused = true;
      break;
    }
    if (stream.size() - at - 4 < length) break;
    at += 4 + length;
    whole_end = at;
  }

  FrameDecoder decoder(max);
  std::string reframed;
  bool threw = false;
  std::size_t pos = 0;
  std::size_t chunk = split_seed % 7 + 1;
  while (pos < stream.size()) {
    const std::size_t n = std::min(chunk, stream.size() - pos);
    try {
      decoder.feed(stream.substr(pos, n));
    } catch (const FrameError&) {
      threw = true;
    }
    while (auto body = decoder.next()) piconet::acl::append_frame(*body, reframed, max);
    if (threw) break;
    pos += n;
    chunk = (chunk * 31 + split_seed) % 61 + 1;
  }
  check(threw == refused);
  check(reframed == stream.substr(0, whole_end));
  if (!threw) {
    check(decoder.offset() == stream.size());
    check(decoder.pending_bytes() == stream.size() - whole_end);
    bool incomplete = false;
    try {
      decoder.finish();
    } catch (const FrameError&) {
      incomplete = true;
    }
    check(incomplete == (whole_end != stream.size()));
  }
  return 0;
}
