#include "common/trajectory.hpp"

#include <cmath>
#include <numbers>

namespace piconet {

namespace {

struct AxisValue {
  double c = 0.0;
  double dc = 0.0;
  double ddc = 0.0;
};

AxisValue evaluate(const HarmonicAxis& a, double t) {
  const double angle = a.frequency * t + a.phase;
  const double s = std::sin(angle);
  const double c = std::cos(angle);
  return AxisValue{a.offset + a.rate * t + a.amplitude * s, a.rate + a.amplitude * a.frequency * c,
                   -a.amplitude * a.frequency * a.frequency * s};
}

constexpr double kHalfPi = 0.5 * std::numbers::pi;

}  // namespace

FlatOutput Trajectory::at(double t) const {
  const AxisValue ax = evaluate(x, t);
  const AxisValue ay = evaluate(y, t);
  return FlatOutput{Point{ax.c, ay.c}, Point{ax.dc, ay.dc}, Point{ax.ddc, ay.ddc}};
}

Trajectory eight_trajectory() {
  Trajectory tr;
  tr.x = HarmonicAxis{.amplitude = 10.0, .frequency = 1.0 / 20.0};
  tr.y = HarmonicAxis{.amplitude = 10.0, .frequency = 1.0 / 40.0};
  return tr;
}

Trajectory sine_trajectory() {
  Trajectory tr;
  tr.x = HarmonicAxis{.rate = 1.0};
  tr.y = HarmonicAxis{.amplitude = 10.0, .frequency = 1.0};
  return tr;
}

Trajectory paper_circle_trajectory() {
  return circle_trajectory(Point{0.0, 0.0}, 10.0, 1.0 / 20.0, 0.0);
}

Trajectory circle_trajectory(Point center, double radius, double rate, double phase) {
  // cos(a) = sin(a + pi/2).
  Trajectory tr;
  tr.x = HarmonicAxis{
      .offset = center.x, .amplitude = radius, .frequency = rate, .phase = phase + kHalfPi};
  tr.y = HarmonicAxis{.offset = center.y, .amplitude = radius, .frequency = rate, .phase = phase};
  return tr;
}

Trajectory line_trajectory(Point start, Point velocity) {
  Trajectory tr;
  tr.x = HarmonicAxis{.offset = start.x, .rate = velocity.x};
  tr.y = HarmonicAxis{.offset = start.y, .rate = velocity.y};
  return tr;
}

Trajectory lissajous_trajectory(Point center, Point amplitude, Point frequency, Point phase) {
  Trajectory tr;
  tr.x = HarmonicAxis{
      .offset = center.x, .amplitude = amplitude.x, .frequency = frequency.x, .phase = phase.x};
  tr.y = HarmonicAxis{
      .offset = center.y, .amplitude = amplitude.y, .frequency = frequency.y, .phase = phase.y};
  return tr;
}

}  // namespace piconet
