#include "net/timestamp.hpp"

namespace piconet::net {

std::int64_t wall_clock_us() {
  using namespace std::chrono;
  return duration_cast<microseconds>(system_clock::now().time_since_epoch()).count();
}

std::int64_t steady_clock_us() {
  using namespace std::chrono;
  return duration_cast<microseconds>(steady_clock::now().time_since_epoch()).count();
}

double wall_clock_seconds() { return static_cast<double>(wall_clock_us()) * 1e-6; }

std::chrono::steady_clock::duration steady_duration(double s) {
  using namespace std::chrono;
  return duration_cast<steady_clock::duration>(duration<double>(s));
}

double elapsed_seconds(std::int64_t earlier_us, std::int64_t later_us) {
  return static_cast<double>(later_us - earlier_us) * 1e-6;
}

}  // namespace piconet::net
