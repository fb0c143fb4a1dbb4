// Bus-load estimate: worst-case stuffed frame lengths against the figures of the CAN
// schedulability literature (135 bits for 8 data bytes with an 11-bit identifier, 160 with a
// 29-bit one; 47 + 8 s bits before stuffing) and the fit check for a loop rate.
#include "ctracc/hal/bus_load.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <vector>

namespace ctracc::hal {
namespace {

using ::testing::HasSubstr;

TEST(FrameBits, LiteratureFigures) {
  EXPECT_EQ(classic_frame_bits_worst_case(8), 135u);
  EXPECT_EQ(classic_frame_bits_worst_case(8, true), 160u);
  EXPECT_EQ(classic_frame_bits_unstuffed(8), 111u);  // 64 + 47
  EXPECT_EQ(classic_frame_bits_unstuffed(0), 47u);   // 44-bit minimum frame + 3 intermission
  // 47 + 8 s + floor((34 + 8 s - 1) / 4), written out per length.
  const unsigned expected[9] = {55, 65, 75, 85, 95, 105, 115, 125, 135};
  for (unsigned s = 0; s <= 8; ++s) EXPECT_EQ(classic_frame_bits_worst_case(s), expected[s]) << s;
}

std::vector<ScheduledFrame> cia402_full_layout(int joints) {
  std::vector<ScheduledFrame> f;
  for (int j = 0; j < joints; ++j) {
    f.push_back({4});  // RPDO1 controlword + target torque
    f.push_back({6});  // TPDO1 statusword + position
    f.push_back({6});  // TPDO2 velocity + torque
  }
  f.push_back({0});  // SYNC
  return f;
}

TEST(BusLoad, TwoJointsFitAtOneKilohertz) {
  const auto frames = cia402_full_layout(2);
  const BusLoadCheck c = check_bus_load("can0", frames, 1e6, 1000, 0.8);
  EXPECT_TRUE(c.ok) << c.message;
  EXPECT_DOUBLE_EQ(c.load.frames_per_tick, 7.0);
  EXPECT_DOUBLE_EQ(c.load.bits_per_tick, 2 * (95 + 115 + 115) + 55.0);  // 705
  EXPECT_NEAR(c.load.bus_time_s, 705e-6, 1e-12);
  EXPECT_NEAR(c.load.utilization, 0.705, 1e-12);
  EXPECT_NEAR(c.load.max_rate_hz, 0.8e6 / 705, 1e-9);
  EXPECT_THAT(c.message, HasSubstr("can0"));
}

TEST(BusLoad, SixJointsDoNotFitAndTheCheckSaysSo) {
  const auto frames = cia402_full_layout(6);  // 2005 bits: 2.005 ms per tick
  const BusLoadCheck c = check_bus_load("can1", frames, 1e6, 1000, 0.8);
  EXPECT_FALSE(c.ok);
  EXPECT_NEAR(c.load.utilization, 2.005, 1e-12);
  EXPECT_THAT(c.message, HasSubstr("does not fit"));
  EXPECT_THAT(c.message, HasSubstr("can1"));
  // At 250 Hz the same schedule fits (50 %).
  EXPECT_TRUE(check_bus_load("can1", frames, 1e6, 250, 0.8).ok);
}

TEST(BusLoad, FractionalFramesAndBadArguments) {
  const std::vector<ScheduledFrame> f = {{8, false, 1.0}, {1, false, 0.01}};  // + 10 Hz heartbeat
  const BusLoad l = estimate_bus_load(f, 500e3, 1000);
  EXPECT_DOUBLE_EQ(l.bits_per_tick, 135 + 0.65);
  EXPECT_NEAR(l.bus_time_s, 135.65 / 500e3, 1e-15);
  EXPECT_FALSE(check_bus_load("x", f, 0, 1000, 0.8).ok);
  EXPECT_FALSE(check_bus_load("x", f, 1e6, -1, 0.8).ok);
  EXPECT_FALSE(check_bus_load("x", f, 1e6, 1000, 1.5).ok);
  EXPECT_THAT(check_bus_load("x", f, 1e6, 1000, 1.5).message, HasSubstr("utilization"));
}

}  // namespace
}  // namespace ctracc::hal
