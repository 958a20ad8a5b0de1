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
//
// The binary format (TraceFormat::kBinary, trace_<name>.npy) is NumPy's .npy
// format, version 1.0 (documented and stable since NumPy 1.0; numpy.load reads
// it as it is): the magic "\x93NUMPY", the version bytes 1 0, a little-endian
// uint16 header length, then an ASCII header, a Python dict literal padded
// with spaces to a multiple of 64 bytes and ending in '\n':
//   {'descr': [('k', '<i8'), ('t', '<f8'), ..., ('omega_cmd', '<f8')],
//    'fortran_order': False, 'shape': (ROWS,), }
// then ROWS packed records of those fields: k an int64, every number an
// IEEE-754 float64 (little-endian, the same bits as the run's double; NaN
// where the CSV leaves the field empty) and, for a follower under a link
// model, data_age (float64) and stale_action ('|S11', the text NUL-padded).
// A run with leadership that moves has the link columns on every robot's
// trace (a master's data_age NaN, its stale_action all NUL) and then master
// ('|S32': the robot that is master at t_k, or "-" while none is,
// NUL-padded). 32 bytes is the longest robot name a scenario allows
// (kMaxRobotNameBytes, common/scenario.hpp); a fixed width rather than one
// computed from the run's names keeps the header a function of the columns
// alone, so every process of a run (each master writes the traces of its
// period) writes the same header and the reader knows a trace's header by
// its columns.
// The columns and their order are the CSV header's. A row is written as
// its bytes: no formatting, so writing costs a copy.
//   The header's ROWS is rewritten in place (pwrite, the header's length
// fixed) after every write of rows: after a SIGKILL it counts the rows of the
// last flush or fewer (the header is rewritten after the rows), so
// numpy.load reads every row up to it. read_binary_trace() and the Python
// readers derive the count from the file size instead (a partial last
// record, a write cut by the kill, is cut) and check that the header's ROWS
// is not more than the file holds.

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "common/recorder.hpp"
#include "common/scenario.hpp"
#include "common/trace.hpp"

namespace piconet {

/// The column names of a trace (the CSV header's, split at the commas).
/// `master_column` (a run with leadership) implies the link columns.
std::vector<std::string> trace_columns(bool link_columns, bool master_column = false);
/// The .npy header of a binary trace of `rows` rows, magic to '\n' (its
/// length is the same for every `rows`).
std::string binary_trace_header(bool link_columns, std::uint64_t rows, bool master_column = false);
/// Appends one row's record (binary_trace_header()'s fields) to `out`.
/// Throws std::logic_error for a stale_action or master longer than its field.
void append_binary_row(std::string& out, const TraceRow& row, bool link_columns,
                       bool master_column = false);
/// The longest stale_action a binary trace holds ("extrapolate").
inline constexpr std::size_t kBinaryStaleActionBytes = 11;
/// The width of the master field: the longest robot name a scenario allows.
inline constexpr std::size_t kBinaryMasterBytes = kMaxRobotNameBytes;

/// A binary trace read back.
struct BinaryTrace {
  std::vector<std::string> columns;
  bool link_columns = false;
  bool master_column = false;     ///< a run with leadership (link_columns too)
  std::uint64_t header_rows = 0;  ///< the header's ROWS
  std::vector<TraceRow> rows;     ///< every whole record in the file
  bool partial_row = false;       ///< a partial last record was cut
};
/// Reads a binary trace written by TraceStream. Throws std::runtime_error
/// "PATH: ..." naming what is wrong: not a .npy file (wrong magic), a
/// version or header this writer does not write, a truncated header,
/// fields other than a trace's, more rows in the header than in the file,
/// an empty master field (a master row always names one, or "-").
BinaryTrace read_binary_trace(const std::filesystem::path& path);

class TraceStream {
 public:
  /// Creates (truncates) `path` and writes the header (trace_header(), or
  /// trace_header_with_link() for rows with link columns; in kBinary the
  /// .npy header of 0 rows; trace_header_with_master() for the rows of a
  /// run with leadership, `master_column`, which implies the link columns;
  /// in kBinary the master field after them). Throws std::runtime_error
  /// "PATH: cannot be written: <strerror>".
  explicit TraceStream(const std::filesystem::path& path, bool link_columns = false,
                       TraceFormat format = TraceFormat::kCsv, bool master_column = false);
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
  TraceFormat format_ = TraceFormat::kCsv;
  bool link_columns_ = false;
  bool master_column_ = false;
  std::uint64_t rows_buffered_ = 0;  ///< binary: rows in buffer_
  std::uint64_t rows_written_ = 0;   ///< binary: rows in the file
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

/// One TraceStream per robot of a run in `dir` (trace_<name>.csv or .npy),
/// fed by the Recorder (its TraceSink). Under link models (`link_columns`)
/// the followers' traces (every robot but the first) have the link columns;
/// with `master_column` (a run with leadership) every robot's trace has the
/// link columns and the master column.
class TraceFiles final : public TraceSink {
 public:
  TraceFiles(const std::filesystem::path& dir, std::span<const std::string> names,
             bool link_columns = false, TraceFormat format = TraceFormat::kCsv,
             bool master_column = false);
  /// Writes what is still held (as TraceStream's destructor writes its
  /// buffer), so that a run unwound without close() keeps its rows.
  ~TraceFiles() override;
  TraceFiles(const TraceFiles&) = delete;
  TraceFiles& operator=(const TraceFiles&) = delete;
  void row(std::size_t robot, const TraceRow& row) override;
  /// Holding, row() keeps a copy of each row and formats it at the next
  /// catch_up(), flush() or close() (or once kMaxHeldRows are held), in the
  /// order recorded: the files are byte for byte what they are without it.
  /// A lockstep leader holds its rows so that formatting a step's rows
  /// (a CSV line of a dozen numbers a robot) is done after the next step is
  /// sent, while the followers compute, not between their replies and it.
  void hold_rows(bool hold);
  void catch_up() override;
  /// Rows held, not yet formatted.
  std::size_t held_rows() const { return held_.size(); }
  void flush();
  void close();

  static constexpr std::size_t kMaxHeldRows = 4096;

 private:
  std::vector<std::unique_ptr<TraceStream>> streams_;
  bool hold_ = false;
  std::vector<std::pair<std::size_t, TraceRow>> held_;
};

}  // namespace piconet
