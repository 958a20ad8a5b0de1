#include "common/trace_stream.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <stdexcept>
#include <system_error>

namespace piconet {
namespace {

constexpr std::size_t kFlushBytes = 64 * 1024;

[[noreturn]] void fail(const std::filesystem::path& path, int error) {
  throw std::runtime_error(path.string() + ": cannot be written: " + std::strerror(error));
}

/// All of `text` to `fd` (a short write is continued); the errno on failure.
int write_all(int fd, const std::string& text) {
  std::size_t done = 0;
  while (done < text.size()) {
    const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      return errno;
    }
    done += static_cast<std::size_t>(n);
  }
  return 0;
}

}  // namespace

TraceStream::TraceStream(const std::filesystem::path& path, bool link_columns) : path_(path) {
  fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd_ < 0) fail(path_, errno);
  buffer_ = link_columns ? trace_header_with_link() : trace_header();
  buffer_ += '\n';
  flush();
}

TraceStream::~TraceStream() {
  try {
    close();
  } catch (const std::exception&) {
    // A destructor can not report; close() did, where it was called.
  }
}

void TraceStream::append(const TraceRow& row) {
  append_trace_line(buffer_, row);
  if (buffer_.size() >= kFlushBytes) flush();
}

void TraceStream::flush() {
  if (fd_ < 0 || buffer_.empty()) return;
  const int error = write_all(fd_, buffer_);
  buffer_.clear();
  if (error != 0) fail(path_, error);
}

void TraceStream::close() {
  if (fd_ < 0) return;
  const int fd = fd_;
  try {
    flush();
  } catch (...) {
    fd_ = -1;
    ::close(fd);
    throw;
  }
  fd_ = -1;
  if (::close(fd) != 0) fail(path_, errno);
}

void check_writable_directory(const std::filesystem::path& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw std::runtime_error(dir.string() + ": cannot be written: " + ec.message());
  const auto probe = dir / (".probe-" + std::to_string(::getpid()));
  const int fd = ::open(probe.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
  if (fd < 0) fail(dir, errno);
  ::close(fd);
  ::unlink(probe.c_str());
}

void write_file_atomically(const std::filesystem::path& path, const std::string& text) {
  auto temporary = path;
  temporary += ".tmp";
  const int fd = ::open(temporary.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) fail(path, errno);
  const int error = write_all(fd, text);
  if (::close(fd) != 0 && error == 0) fail(path, errno);
  if (error != 0) fail(path, error);
  if (std::rename(temporary.c_str(), path.c_str()) != 0) fail(path, errno);
}

TraceFiles::TraceFiles(const std::filesystem::path& dir, std::span<const std::string> names,
                       bool link_columns) {
  for (const auto& name : names) {
    streams_.push_back(std::make_unique<TraceStream>(dir / ("trace_" + name + ".csv"),
                                                     link_columns && !streams_.empty()));
  }
}

void TraceFiles::flush() {
  for (auto& s : streams_) s->flush();
}

void TraceFiles::close() {
  for (auto& s : streams_) s->close();
}

}  // namespace piconet
