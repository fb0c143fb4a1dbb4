#pragma once
// What `ctraccctl watch` shows (docs/OPERATIONS.md, "Watching the loop"): one screen drawn from a
// status reply (the same object as `ctraccctl status --json`), redrawn about ten times a second.
// Pure functions of the reply, so that the screen is tested line by line without a daemon:
//
//   ctraccd  TRACKING   t = 12.301 s, 1000 Hz, up 12.3 s, config /etc/ctracc/ctracc.yaml
//   fault: none
//   joint        q rad     qd rad      e rad  tau N·m  -- effort --    %   rho rad/s²
//   joint1    0.400978   0.401000   2.20e-05    -9.91  [   ###|     ]  -32       9.39
//   latency: wake p99 80.0 us (max 4.55 ms), compute p99 34.5 us (max 120.0 us)
//   overruns: 1 late tick, 4 periods missed
//   bus: 10020 frames sent, 10022 received, 0 malformed, 0 errors
//
// The effort bar is centred on zero torque: a negative τ fills to the left, a positive one to
// the right, a full half is the effort limit in force (status "limits.effort_limit_Nm"); a
// torque at the limit (saturated) ends in '!' instead of '#'.

#include <cstddef>
#include <nlohmann/json.hpp>
#include <string>

namespace ctracc::app {

struct WatchViewOptions {
  std::size_t width = 100;     ///< columns of the terminal: longer lines are cut to fit
  bool color = false;          ///< ANSI colours (a red fault banner, the state in bold)
  std::size_t bar_cells = 10;  ///< cells of each half of the effort bar
};

/// The effort bar of one joint: "[" + left half + "|" + right half + "]", each half
/// `cells` wide. `limit_Nm` not positive or not finite: the bar is blank with "?" at the centre.
std::string effort_bar(double tau_Nm, double limit_Nm, std::size_t cells);

/// The screen for a status reply, lines separated by '\n' (no cursor movement: the caller
/// draws it). Fields the reply lacks are shown as "-"; it never throws on a reply's shape.
std::string render_watch(const nlohmann::json& status, const WatchViewOptions& options);

/// The screen while the daemon cannot be reached: what is wrong and that watch keeps trying.
std::string render_watch_unreachable(const std::string& reason, const WatchViewOptions& options);

}  // namespace ctracc::app
