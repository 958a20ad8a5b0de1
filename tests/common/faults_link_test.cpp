#include "common/link/faults_link.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace piconet::link {
namespace {

TEST(FaultsLink, LossRateWithinBinomialTolerance) {
  FaultsLinkSpec spec;
  spec.loss_down = 0.2;
  FaultsLink link(spec, 42);
  const int n = 20000;
  int lost = 0;
  for (int i = 0; i < n; ++i) lost += link.send(Way::kDown, i * 0.01, 100).arrival ? 0 : 1;
  const double sigma = std::sqrt(n * 0.2 * 0.8);
  EXPECT_NEAR(lost, n * 0.2, 4 * sigma);
  FaultsLink up(spec, 42);  // loss_up = 0: nothing lost upwards
  for (int i = 0; i < 1000; ++i) EXPECT_TRUE(up.send(Way::kUp, i * 0.01, 100).arrival);
}

TEST(FaultsLink, DelayAndJitterBounds) {
  FaultsLinkSpec spec;
  spec.delay = 0.003;
  spec.jitter = 0.002;
  FaultsLink link(spec, 1);
  double lo = 1, hi = 0;
  for (int i = 0; i < 5000; ++i) {
    const double t = i * 0.01;
    const double a = *link.send(Way::kDown, t, 100).arrival - t;
    lo = std::min(lo, a);
    hi = std::max(hi, a);
  }
  EXPECT_GE(lo, 0.003 - 1e-12);
  EXPECT_LT(hi, 0.005 + 1e-12);
  EXPECT_LT(lo, 0.0031);  // the jitter fills its interval
  EXPECT_GT(hi, 0.0049);
}

TEST(FaultsLink, BandwidthSerializesExactly) {
  FaultsLinkSpec spec;
  spec.bandwidth = 1000.0;  // 100 bytes take 0.1 s
  FaultsLink link(spec, 1);
  EXPECT_DOUBLE_EQ(*link.send(Way::kDown, 0.0, 100).arrival, 0.1);
  EXPECT_DOUBLE_EQ(*link.send(Way::kDown, 0.0, 100).arrival, 0.2);  // queues behind
  EXPECT_DOUBLE_EQ(*link.send(Way::kUp, 0.0, 100).arrival, 0.1);    // the other way is free
  EXPECT_DOUBLE_EQ(*link.send(Way::kDown, 1.0, 50).arrival, 1.05);  // idle again
}

TEST(FaultsLink, DisconnectDropsEverythingInside) {
  FaultsLinkSpec spec;
  spec.delay = 0.01;
  spec.disconnects = {{1.0, 2.0}};
  FaultsLink link(spec, 1);
  for (int i = 0; i < 300; ++i) {
    const double t = i * 0.01;
    const bool arrived = link.send(Way::kDown, t, 10).arrival.has_value();
    const bool touches = t < 2.0 && t + 0.01 >= 1.0;
    EXPECT_EQ(arrived, !touches) << "t = " << t;
  }
}

TEST(FaultsLink, SeedReproducesAndAnotherDiffers) {
  FaultsLinkSpec spec;
  spec.loss_down = 0.3;
  spec.jitter = 0.01;
  FaultsLink a(spec, 7), b(spec, 7), c(spec, 8);
  int differ = 0;
  for (int i = 0; i < 200; ++i) {
    const auto x = a.send(Way::kDown, i, 1).arrival;
    const auto y = b.send(Way::kDown, i, 1).arrival;
    const auto z = c.send(Way::kDown, i, 1).arrival;
    EXPECT_EQ(x, y);
    differ += x != z ? 1 : 0;
  }
  EXPECT_GT(differ, 50);
}

}  // namespace
}  // namespace piconet::link
