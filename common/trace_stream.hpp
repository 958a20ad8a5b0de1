#pragma once
// A trace file written while the run goes (DESIGN.md section 8): the header
// at open, then whole rows. Rows are buffered and written with one write()
// of whole lines at a time, when the buffer holds 64 KiB, when flush() is
// called (the processes call it at least once a second and at every exit
// path) or when the stream is closed; so a process killed with SIGKILL
// leaves every row up to its last flush and, but for a write cut short by
// the kill itself, no partial row (readers cut a last line without '\n').
// The lines are format_trace_row()'s: a streamed trace equals write_trace()'s
// of the same rows byte for byte.

#include <cstddef>
#include <filesystem>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "common/recorder.hpp"
#include "common/trace.hpp"

namespace piconet {

class TraceStream {
 public:
  /// Creates (truncates) `path` and writes the header (trace_header(), or
  /// trace_header_with_link() for rows with link columns). Throws
  /// std::runtime_error "PATH: cannot be written: <strerror>".
  explicit TraceStream(const std::filesystem::path& path, bool link_columns = false);
  ~TraceStream();
  TraceStream(const TraceStream&) = delete;
  TraceStream& operator=(const TraceStream&) = delete;

  void append(const TraceRow& row);
  /// Writes the buffered rows. Throws std::runtime_error naming the file and
  /// the system error.
  void flush();
  /// Flushes and closes; nothing can be appended afterwards.
  void close();
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
  int fd_ = -1;
  std::string buffer_;
};

/// Checks that `dir` can hold a run's files before the run starts: creates
/// it and a probe file in it (removed at once). Throws std::runtime_error
/// "DIR: cannot be written: <strerror>".
void check_writable_directory(const std::filesystem::path& dir);

/// Writes `text` to `path` through a temporary file and rename(), so that
/// `path` is either the old file or the whole new one. Throws
/// std::runtime_error naming the file and the system error.
void write_file_atomically(const std::filesystem::path& path, const std::string& text);

/// One TraceStream per robot of a run in `dir` (trace_<name>.csv), fed by
/// the Recorder (its TraceSink). Under link models (`link_columns`) the
/// followers' traces (every robot but the first) have the link columns.
class TraceFiles final : public TraceSink {
 public:
  TraceFiles(const std::filesystem::path& dir, std::span<const std::string> names,
             bool link_columns = false);
  void row(std::size_t robot, const TraceRow& row) override { streams_[robot]->append(row); }
  void flush();
  void close();

 private:
  std::vector<std::unique_ptr<TraceStream>> streams_;
};

}  // namespace piconet
