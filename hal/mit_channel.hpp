#pragma once
// An MIT-protocol actuator (the "mini cheetah" command/reply frames): motor mode entered at
// start, one command with kp = kd = 0 per tick (the torque is the controller's) and its reply
// as feedback, the 16-bit position unwrapped to a continuous angle.

#include <cstdint>
#include <string>

#include "ctracc/hal/protocol/joint_units.hpp"
#include "ctracc/hal/protocol/mit.hpp"
#include "drive_channel.hpp"

namespace ctracc::hal {

class MitChannel final : public DriveChannel {
 public:
  MitChannel(const JointPlan& plan, const SocketCanBusOptions& bus);

  void start(ChannelLink& link) override;
  FrameUse on_frame(const DispatchEntry& entry, const can::CanFrame& frame, std::int64_t stamp,
                    bool started) noexcept override;
  ChannelSample sample(std::int64_t now) noexcept override;
  std::size_t encode_command(double tau, can::CanFrame* out) noexcept override;
  std::size_t encode_shutdown(can::CanFrame* out) noexcept override;
  std::size_t max_command_frames() const noexcept override { return 1; }
  std::string describe() const override;

 private:
  /// Sends a special command and waits for the actuator's reply to it.
  void special(ChannelLink& link, protocol::mit::Special s, const char* what);

  JointPlan plan_;
  const SocketCanBusOptions& bus_;
  protocol::JointScaling scaling_;
  protocol::mit::PositionUnwrapper unwrap_;
  bool fresh_ = false;
  std::int64_t reply_stamp_ns_ = 0;
  double mit_q_ = 0.0, mit_dq_ = 0.0, mit_tau_ = 0.0;  // actuator side, from the last reply
  ChannelSample last_;                                 // joint side, from the last fresh reply
};

}  // namespace ctracc::hal
