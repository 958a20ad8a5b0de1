#include "common/trace_stream.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <sys/stat.h>

#include <bit>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <stdexcept>
#include <system_error>
#include <utility>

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

// The records are the machine's doubles and int64s as they are in memory.
static_assert(std::endian::native == std::endian::little,
              "binary traces are written as little-endian records");
static_assert(std::numeric_limits<double>::is_iec559, "binary traces hold IEEE-754 doubles");

constexpr char kNpyMagic[] = "\x93NUMPY";  // 6 bytes, then the version 1.0
constexpr std::size_t kNpyPreamble = 10;   // magic, version, uint16 header length
constexpr std::size_t kNumberCount = 17;   // t .. omega_cmd
constexpr double kMissing = std::numeric_limits<double>::quiet_NaN();

std::size_t record_bytes(bool link_columns, bool master_column) {
  return 8 + 8 * kNumberCount + (link_columns || master_column ? 8 + kBinaryStaleActionBytes : 0) +
         (master_column ? kBinaryMasterBytes : 0);
}

/// The dict literal of the header, without padding, for `rows` rows.
std::string npy_dict(bool link_columns, std::uint64_t rows, bool master_column) {
  std::string d = "{'descr': [";
  bool first = true;
  for (const auto& column : trace_columns(link_columns, master_column)) {
    if (!first) d += ", ";
    first = false;
    const std::string type = column == "k" ? "<i8"
                             : column == "stale_action"
                                 ? "|S" + std::to_string(kBinaryStaleActionBytes)
                             : column == "master" ? "|S" + std::to_string(kBinaryMasterBytes)
                                                  : "<f8";
    d += "('" + column + "', '" + type + "')";
  }
  d += "], 'fortran_order': False, 'shape': (" + std::to_string(rows) + ",), }";
  return d;
}

/// Length of the whole header (preamble + dict + padding + '\n'): the
/// longest dict (a 20-digit ROWS) rounded up to NumPy's 64-byte alignment.
std::size_t header_bytes(bool link_columns, bool master_column) {
  const std::size_t longest =
      kNpyPreamble +
      npy_dict(link_columns, std::numeric_limits<std::uint64_t>::max(), master_column).size() + 1;
  return (longest + 63) / 64 * 64;
}

void put_double(char*& out, double value) {
  std::memcpy(out, &value, 8);
  out += 8;
}

void put_optional(char*& out, const std::optional<double>& value) {
  put_double(out, value ? *value : kMissing);
}

/// `text` NUL-padded to `width` bytes at `out` (the caller checked its length).
void put_text(char*& out, const std::string& text, std::size_t width) {
  std::memset(out, 0, width);
  std::memcpy(out, text.data(), text.size());
  out += width;
}

double get_double(const char*& in) {
  double v = 0.0;
  std::memcpy(&v, in, 8);
  in += 8;
  return v;
}

std::optional<double> get_optional(const char*& in) {
  const double v = get_double(in);
  if (std::isnan(v)) return std::nullopt;
  return v;
}

[[noreturn]] void bad_trace(const std::filesystem::path& path, const std::string& why) {
  throw std::runtime_error(path.string() + ": " + why);
}

}  // namespace

std::vector<std::string> trace_columns(bool link_columns, bool master_column) {
  std::vector<std::string> columns(1);
  for (const char c : master_column  ? trace_header_with_master()
                      : link_columns ? trace_header_with_link()
                                     : trace_header()) {
    if (c == ',') {
      columns.emplace_back();
    } else {
      columns.back() += c;
    }
  }
  return columns;
}

std::string binary_trace_header(bool link_columns, std::uint64_t rows, bool master_column) {
  const std::size_t total = header_bytes(link_columns, master_column);
  std::string header(kNpyMagic, 6);
  header += '\x01';
  header += '\x00';
  const auto length = static_cast<std::uint16_t>(total - kNpyPreamble);
  header += static_cast<char>(length & 0xff);
  header += static_cast<char>(length >> 8);
  header += npy_dict(link_columns, rows, master_column);
  header.resize(total - 1, ' ');
  header += '\n';
  return header;
}

void append_binary_row(std::string& out, const TraceRow& row, bool link_columns,
                       bool master_column) {
  char record[8 + 8 * kNumberCount + 8 + kBinaryStaleActionBytes + kBinaryMasterBytes];
  char* p = record;
  const std::int64_t k = row.k;
  std::memcpy(p, &k, 8);
  p += 8;
  for (const double v :
       {row.t, row.pose.x, row.pose.y, row.pose.theta, row.twist.v, row.twist.omega}) {
    put_double(p, v);
  }
  put_optional(p, row.xi);
  put_double(p, row.ref ? row.ref->x : kMissing);
  put_double(p, row.ref ? row.ref->y : kMissing);
  put_optional(p, row.position_error);
  put_optional(p, row.formation_error);
  put_optional(p, row.sep_1);
  put_optional(p, row.bearing_1);
  put_optional(p, row.sep_2);
  put_optional(p, row.bearing_2);
  put_double(p, row.commanded ? row.commanded->v : kMissing);
  put_double(p, row.commanded ? row.commanded->omega : kMissing);
  if (link_columns || master_column) {
    if (row.stale_action.size() > kBinaryStaleActionBytes) {
      throw std::logic_error("stale_action '" + row.stale_action + "' is longer than " +
                             std::to_string(kBinaryStaleActionBytes) + " bytes");
    }
    put_optional(p, row.data_age);
    put_text(p, row.stale_action, kBinaryStaleActionBytes);
  }
  if (master_column) {
    // A master is a robot of the scenario (or "-"), whose names are
    // validated to kMaxRobotNameBytes when it is read: a longer or empty
    // one here is a broken invariant, not outside input.
    if (row.master.empty() || row.master.size() > kBinaryMasterBytes) {
      throw std::logic_error("master '" + row.master + "': must be 1 to " +
                             std::to_string(kBinaryMasterBytes) + " bytes");
    }
    put_text(p, row.master, kBinaryMasterBytes);
  }
  out.append(record, p);
}

BinaryTrace read_binary_trace(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) bad_trace(path, std::string("cannot be read: ") + std::strerror(errno));
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) bad_trace(path, "cannot be read");
  if (bytes.size() < 6 || bytes.compare(0, 6, kNpyMagic, 6) != 0) {
    bad_trace(path, "not a binary trace: wrong magic (a .npy file starts with \\x93NUMPY)");
  }
  if (bytes.size() < kNpyPreamble) {
    bad_trace(path, "truncated header: " + std::to_string(bytes.size()) +
                        " bytes, the preamble alone is " + std::to_string(kNpyPreamble));
  }
  if (bytes[6] != 1 || bytes[7] != 0) {
    bad_trace(path, "npy version " + std::to_string(static_cast<unsigned char>(bytes[6])) + "." +
                        std::to_string(static_cast<unsigned char>(bytes[7])) +
                        ": binary traces are version 1.0");
  }
  const std::size_t total = kNpyPreamble + (static_cast<unsigned char>(bytes[8]) |
                                            (static_cast<unsigned char>(bytes[9]) << 8));
  if (bytes.size() < total) {
    bad_trace(path, "truncated header: " + std::to_string(bytes.size()) +
                        " bytes, the header says it has " + std::to_string(total));
  }
  const std::string header = bytes.substr(0, total);
  const std::string shape = "'shape': (";
  const auto at = header.find(shape);
  BinaryTrace trace;
  if (at != std::string::npos) {
    std::size_t i = at + shape.size();
    std::uint64_t rows = 0;
    bool digits = false;
    while (i < header.size() && header[i] >= '0' && header[i] <= '9' && rows < (1ULL << 60)) {
      rows = rows * 10 + static_cast<std::uint64_t>(header[i++] - '0');
      digits = true;
    }
    // The three headers a trace can have: plain, with the link columns,
    // with the link columns and the master column.
    constexpr std::pair<bool, bool> kKinds[] = {{false, false}, {true, false}, {true, true}};
    for (const auto& [link, master] : kKinds) {
      if (digits && header == binary_trace_header(link, rows, master)) {
        trace.link_columns = link;
        trace.master_column = master;
        trace.header_rows = rows;
        trace.columns = trace_columns(link, master);
        break;
      }
    }
  }
  if (trace.columns.empty()) {
    bad_trace(path, "header is not a trace's: expected the fields " + trace_header() +
                        " (or with ,data_age,stale_action, or with ,data_age,stale_action,master)"
                        " as written by a piconet process");
  }
  const std::size_t record = record_bytes(trace.link_columns, trace.master_column);
  const std::size_t whole = (bytes.size() - total) / record;
  trace.partial_row = (bytes.size() - total) % record != 0;
  if (trace.header_rows > whole) {
    bad_trace(path, "the header counts " + std::to_string(trace.header_rows) +
                        " rows, the file holds " + std::to_string(whole) +
                        ": truncated after it was written");
  }
  trace.rows.reserve(whole);
  const char* p = bytes.data() + total;
  for (std::size_t r = 0; r < whole; ++r) {
    TraceRow row;
    std::int64_t k = 0;
    std::memcpy(&k, p, 8);
    p += 8;
    row.k = static_cast<long>(k);
    row.t = get_double(p);
    row.pose.x = get_double(p);
    row.pose.y = get_double(p);
    row.pose.theta = get_double(p);
    row.twist.v = get_double(p);
    row.twist.omega = get_double(p);
    row.xi = get_optional(p);
    const auto ref_x = get_optional(p);
    const auto ref_y = get_optional(p);
    if (ref_x && ref_y) row.ref = Point{*ref_x, *ref_y};
    row.position_error = get_optional(p);
    row.formation_error = get_optional(p);
    row.sep_1 = get_optional(p);
    row.bearing_1 = get_optional(p);
    row.sep_2 = get_optional(p);
    row.bearing_2 = get_optional(p);
    const auto v_cmd = get_optional(p);
    const auto omega_cmd = get_optional(p);
    if (v_cmd && omega_cmd) row.commanded = Twist{*v_cmd, *omega_cmd};
    if (trace.link_columns) {
      row.data_age = get_optional(p);
      row.stale_action.assign(p, strnlen(p, kBinaryStaleActionBytes));
      p += kBinaryStaleActionBytes;
    }
    if (trace.master_column) {
      row.master.assign(p, strnlen(p, kBinaryMasterBytes));
      if (row.master.empty()) {
        bad_trace(path, "record " + std::to_string(r) + " (byte offset " +
                            std::to_string(static_cast<std::size_t>(p - bytes.data())) +
                            "): master is empty: it names the master at t_k, or \"-\"");
      }
      p += kBinaryMasterBytes;
    }
    trace.rows.push_back(std::move(row));
  }
  return trace;
}

const char* trace_format_name(TraceFormat format) {
  return format == TraceFormat::kBinary ? "binary" : "csv";
}

std::optional<TraceFormat> parse_trace_format(std::string_view text) {
  if (text == "csv") return TraceFormat::kCsv;
  if (text == "binary") return TraceFormat::kBinary;
  return std::nullopt;
}

std::filesystem::path trace_file(const std::filesystem::path& dir, const std::string& name,
                                 TraceFormat format) {
  return dir / ("trace_" + name + (format == TraceFormat::kBinary ? ".npy" : ".csv"));
}

TraceStream::TraceStream(const std::filesystem::path& path, bool link_columns, TraceFormat format,
                         bool master_column)
    : path_(path),
      format_(format),
      link_columns_(link_columns || master_column),
      master_column_(master_column) {
  fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd_ < 0) fail(path_, errno);
  if (format_ == TraceFormat::kBinary) {
    buffer_ = binary_trace_header(link_columns_, 0, master_column_);
  } else {
    buffer_ = master_column  ? trace_header_with_master()
              : link_columns ? trace_header_with_link()
                             : trace_header();
    buffer_ += '\n';
  }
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
  if (format_ == TraceFormat::kBinary) {
    append_binary_row(buffer_, row, link_columns_, master_column_);
    ++rows_buffered_;
  } else {
    append_trace_line(buffer_, row);
  }
  if (buffer_.size() >= kFlushBytes) flush();
}

void TraceStream::flush() {
  if (fd_ < 0 || buffer_.empty()) return;
  const int error = write_all(fd_, buffer_);
  buffer_.clear();
  if (error != 0) fail(path_, error);
  if (format_ == TraceFormat::kBinary && rows_buffered_ > 0) {
    // The rows are in the file: now the header may count them. Same length
    // every time, so the rewrite touches the header's bytes only.
    rows_written_ += rows_buffered_;
    rows_buffered_ = 0;
    const std::string header = binary_trace_header(link_columns_, rows_written_, master_column_);
    std::size_t done = 0;
    while (done < header.size()) {
      const ssize_t n =
          ::pwrite(fd_, header.data() + done, header.size() - done, static_cast<off_t>(done));
      if (n < 0) {
        if (errno == EINTR) continue;
        fail(path_, errno);
      }
      done += static_cast<std::size_t>(n);
    }
  }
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
                       bool link_columns, TraceFormat format, bool master_column) {
  for (const auto& name : names) {
    streams_.push_back(std::make_unique<TraceStream>(
        trace_file(dir, name, format), master_column || (link_columns && !streams_.empty()), format,
        master_column));
  }
}

TraceFiles::~TraceFiles() {
  try {
    catch_up();
  } catch (const std::exception&) {
    // A destructor can not report; catch_up() and close() did, where called.
  }
}

void TraceFiles::row(std::size_t robot, const TraceRow& row) {
  if (!hold_) return streams_[robot]->append(row);
  held_.emplace_back(robot, row);
  if (held_.size() >= kMaxHeldRows) catch_up();
}

void TraceFiles::hold_rows(bool hold) {
  if (!hold) catch_up();
  hold_ = hold;
}

void TraceFiles::catch_up() {
  std::size_t done = 0;
  try {
    for (; done < held_.size(); ++done) streams_[held_[done].first]->append(held_[done].second);
  } catch (...) {
    // A write failed (append flushes a full buffer): the rows before it and
    // the one that failed are gone with that buffer, never written twice.
    held_.erase(held_.begin(), held_.begin() + static_cast<std::ptrdiff_t>(done + 1));
    throw;
  }
  held_.clear();
}

void TraceFiles::flush() {
  catch_up();
  for (auto& s : streams_) s->flush();
}

void TraceFiles::close() {
  catch_up();
  for (auto& s : streams_) s->close();
}

}  // namespace piconet
