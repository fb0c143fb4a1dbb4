#pragma once
// SDO transfers to one drive while the daemon runs (ctraccctl sdo): asked for and collected by a
// control thread, run by the bus's cyclic read()/write() on the loop thread, one request frame
// per tick at most, without allocation or blocking there. One transfer at a time.

#include <cstddef>

#include "ctracc/hal/protocol/sdo_transfer.hpp"

namespace ctracc::hal {

class SdoService {
 public:
  virtual ~SdoService() = default;

  /// Any thread but the loop (one at a time): queues `transfer` (begun) for the CiA 402 drive of
  /// joint `joint`. Each answer must come within `answer_timeout_s` of its request. false when a
  /// transfer is under way, or the joint is not a CiA 402 drive.
  virtual bool submit_sdo(std::size_t joint, const protocol::canopen::SdoClientTransfer& transfer,
                          double answer_timeout_s) noexcept = 0;
  /// Any thread but the loop: true once the transfer has ended, copied into `out` (timed_out:
  /// an answer did not come in time; the transfer was aborted with 05040000h); the service is
  /// then free again.
  virtual bool collect_sdo(protocol::canopen::SdoClientTransfer& out, bool& timed_out) noexcept = 0;
  /// Any thread but the loop: withdraws a transfer the loop has not taken yet (true: it never
  /// ran, the service is free); false once it runs (collect it: it ends within its timeout
  /// while the loop ticks, or at the bus's stop()).
  virtual bool cancel_sdo() noexcept = 0;
};

}  // namespace ctracc::hal
