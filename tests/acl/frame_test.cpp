// Stream framing: bodies come back whole and in order whatever the split of
// the byte stream; oversize headers are refused before their body is read.
#include "acl/frame.hpp"
#include "random_count.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdlib>
#include <random>
#include <string>
#include <vector>

namespace piconet::acl {
namespace {

using ::testing::HasSubstr;

using test::random_count;

std::vector<std::string> random_bodies(std::mt19937_64& rng, int count, std::size_t max_len) {
  std::uniform_int_distribution<std::size_t> len(0, max_len);
  std::uniform_int_distribution<int> byte(0, 255);
  std::vector<std::string> bodies;
  for (int i = 0; i < count; ++i) {
    std::string b(len(rng), '\0');
    for (char& c : b) c = static_cast<char>(byte(rng));
    bodies.push_back(std::move(b));
  }
  return bodies;
}

std::string stream_of(const std::vector<std::string>& bodies) {
  std::string s;
  for (const auto& b : bodies) append_frame(b, s);
  return s;
}

std::vector<std::string> drain(FrameDecoder& d) {
  std::vector<std::string> out;
  while (auto body = d.next()) out.push_back(std::move(*body));
  return out;
}

TEST(Frame, HeaderBytes) {
  const std::string body(300, 'x');  // 300 = 0x0000012c
  const std::string f = make_frame(body);
  ASSERT_EQ(f.size(), 304u);
  EXPECT_EQ(static_cast<unsigned char>(f[0]), 0x00);
  EXPECT_EQ(static_cast<unsigned char>(f[1]), 0x00);
  EXPECT_EQ(static_cast<unsigned char>(f[2]), 0x01);
  EXPECT_EQ(static_cast<unsigned char>(f[3]), 0x2c);
  EXPECT_EQ(f.substr(4), body);
}

TEST(Frame, MakeFrameRefusesOversizeBody) {
  const std::string body(kDefaultMaxFrameBytes + 1, 'x');
  try {
    (void)make_frame(body);
    FAIL() << "expected FrameError";
  } catch (const FrameError& e) {
    EXPECT_THAT(e.what(), HasSubstr("65537 bytes exceeds the maximum of 65536"));
  }
  EXPECT_EQ(make_frame(std::string(kDefaultMaxFrameBytes, 'x')).size(), kDefaultMaxFrameBytes + 4);
}

TEST(FrameDecoder, OneByteAtATime) {
  std::mt19937_64 rng(1);
  const auto bodies = random_bodies(rng, 50, 300);
  const std::string s = stream_of(bodies);
  FrameDecoder d;
  std::vector<std::string> out;
  for (std::size_t i = 0; i < s.size(); ++i) {
    d.feed(std::string_view(s).substr(i, 1));
    EXPECT_EQ(d.offset(), i + 1);
    for (auto& b : drain(d)) out.push_back(std::move(b));
  }
  EXPECT_EQ(out, bodies);
  EXPECT_EQ(d.pending_bytes(), 0u);
  EXPECT_NO_THROW(d.finish());
}

TEST(FrameDecoder, RandomChunkSizes) {
  std::mt19937_64 rng(2);
  const int cases = random_count(20);
  for (int c = 0; c < cases; ++c) {
    const auto bodies = random_bodies(rng, 40, 2000);
    const std::string s = stream_of(bodies);
    FrameDecoder d;
    std::vector<std::string> out;
    std::uniform_int_distribution<std::size_t> chunk(0, 3000);
    std::size_t pos = 0;
    while (pos < s.size()) {
      const std::size_t n = std::min(chunk(rng), s.size() - pos);
      d.feed(std::string_view(s).substr(pos, n));
      pos += n;
      // Take frames out only now and then, so whole frames pile up too.
      if (chunk(rng) % 3 == 0)
        for (auto& b : drain(d)) out.push_back(std::move(b));
    }
    for (auto& b : drain(d)) out.push_back(std::move(b));
    ASSERT_EQ(out, bodies) << "case " << c;
    EXPECT_EQ(d.offset(), s.size());
  }
}

TEST(FrameDecoder, ManyFramesInOneChunk) {
  std::mt19937_64 rng(3);
  const auto bodies = random_bodies(rng, 500, 40);
  FrameDecoder d;
  d.feed(stream_of(bodies));
  EXPECT_EQ(drain(d), bodies);
  EXPECT_EQ(d.pending_bytes(), 0u);
}

TEST(FrameDecoder, ZeroLengthFrames) {
  const std::vector<std::string> bodies = {"", "", "a", "", "bc", ""};
  FrameDecoder d;
  d.feed(stream_of(bodies));
  EXPECT_EQ(drain(d), bodies);
  // A zero-length frame is whole once its header is in.
  d.feed(std::string("\0\0\0", 3));
  EXPECT_FALSE(d.next().has_value());
  EXPECT_EQ(d.pending_bytes(), 3u);
  d.feed(std::string("\0", 1));
  auto body = d.next();
  ASSERT_TRUE(body.has_value());
  EXPECT_EQ(*body, "");
}

TEST(FrameDecoder, PendingBytesCountsThePartialFrame) {
  FrameDecoder d;
  const std::string f = make_frame("hello");
  d.feed(f.substr(0, 6));
  EXPECT_EQ(d.pending_bytes(), 6u);
  EXPECT_FALSE(d.next().has_value());
  d.feed(f.substr(6));
  EXPECT_EQ(d.pending_bytes(), 0u);
  EXPECT_EQ(d.next(), std::optional<std::string>("hello"));
}

TEST(FrameDecoder, RefusesOversizeHeaderBeforeItsBody) {
  // Two good frames, then a header announcing max + 1 bytes at byte 4+3+4+2 = 13.
  const std::size_t max = 100;
  std::string s = make_frame("abc", max) + make_frame("de", max);
  const std::size_t header_at = s.size();
  s += std::string("\0\0\0\x65", 4);  // 101
  s += std::string(50, 'z');          // body bytes that must never be buffered
  FrameDecoder d(max);
  try {
    d.feed(s);
    FAIL() << "expected FrameError";
  } catch (const FrameError& e) {
    EXPECT_STREQ(e.what(),
                 "frame header at byte 13 announces 101 bytes, more than the maximum of 100 bytes");
  }
  EXPECT_EQ(header_at, 13u);
  EXPECT_EQ(d.pending_bytes(), 0u);  // neither the bad header nor its body is kept
  // The frames before it are still there, in order.
  EXPECT_EQ(drain(d), (std::vector<std::string>{"abc", "de"}));
  // The decoder is dead: it refuses every later chunk with the same error.
  EXPECT_THROW(d.feed("x"), FrameError);
  EXPECT_THROW(d.finish(), FrameError);
}

TEST(FrameDecoder, RefusesOversizeHeaderSplitAcrossChunks) {
  // 0x7fffffff announced one byte at a time, after 1000 bytes of good frames.
  std::string s;
  while (s.size() < 1000) append_frame(std::string(96, 'q'), s);
  const std::uint64_t header_at = s.size();
  FrameDecoder d;
  d.feed(s);
  d.feed(std::string(1, '\x7f'));
  d.feed(std::string(1, '\xff'));
  d.feed(std::string(1, '\xff'));
  try {
    d.feed(std::string(1, '\xff'));
    FAIL() << "expected FrameError";
  } catch (const FrameError& e) {
    EXPECT_EQ(std::string(e.what()), "frame header at byte " + std::to_string(header_at) +
                                         " announces 2147483647 bytes, more than the maximum "
                                         "of 65536 bytes");
  }
}

TEST(FrameDecoder, AcceptsExactlyTheMaximum) {
  FrameDecoder d(10);
  d.feed(make_frame("0123456789", 10));
  EXPECT_EQ(d.next(), std::optional<std::string>("0123456789"));
}

TEST(FrameDecoder, FinishNamesWhereTheStreamEnded) {
  {
    FrameDecoder d;
    d.feed(make_frame("abc"));
    d.feed(std::string("\0\0", 2));
    try {
      d.finish();
      FAIL() << "expected FrameError";
    } catch (const FrameError& e) {
      EXPECT_STREQ(e.what(),
                   "stream ended inside the frame header at byte 7: 2 of 4 header bytes arrived");
    }
  }
  {
    FrameDecoder d;
    d.feed(make_frame("abcdef").substr(0, 6));
    try {
      d.finish();
      FAIL() << "expected FrameError";
    } catch (const FrameError& e) {
      EXPECT_STREQ(e.what(),
                   "stream ended inside the frame at byte 0: 2 of its 6 body bytes arrived");
    }
  }
}

TEST(FrameDecoder, LongStreamWithFramesSplitAtTheSamePlace) {
  // Chunks alternate "f f f[0..100)" and "f[100..)": 3 frames per two chunks,
  // the partial one always the same 100 bytes.
  FrameDecoder d;
  const std::string f = make_frame(std::string(200, 'm'));
  const std::string chunk = f + f + f.substr(0, 100);
  std::size_t frames = 0;
  for (int i = 0; i < 2000; ++i) {
    d.feed(i % 2 == 0 ? std::string_view(chunk) : std::string_view(f).substr(100));
    for (const auto& b : drain(d)) {
      ASSERT_EQ(b, std::string(200, 'm'));
      ++frames;
    }
    EXPECT_EQ(d.pending_bytes(), i % 2 == 0 ? 100u : 0u);
  }
  EXPECT_EQ(frames, 3000u);
}

}  // namespace
}  // namespace piconet::acl
