#pragma once
// Reads a telemetry CSV log (the daemon's or `ctracc sim --out`) back for `ctracc report`. The
// header must be exactly the one of tick_record_layout.hpp (t, then qd,q,dqd,dq,tau,rho per joint,
// joints numbered 1..n in order, then state); the number of joints is taken from it. Also read:
//   - a post-mortem dump (`ctraccctl dump`): the same columns, then tau_req<J> for J = 1..n
//     (the torque the controller asked for), checked as numbers and not kept;
//   - a log written before the state column existed: every row is taken as `tracking`, and
//     TelemetryLog::warnings() says so.
// Every data row must have as many fields as the header has columns, numbers except the state
// (one of kRowStateNames), and t must increase strictly from row to row.
// Errors name the file and the 1-based line: "run.csv:17: field 4 (dqd1): '1.2.3' is not a number".
// Every line the writer writes ends with a newline, so a last line without one was cut short (a
// crash, a full disk): it is left out, whatever it holds, and TelemetryLog::warnings() says so
// ("run.csv:17: the last row is cut short (no newline at the end of the file); left out"). A
// header cut short is an error.

#include <istream>
#include <string>

#include "ctracc/telemetry/telemetry_log.hpp"

namespace ctracc::telemetry {

/// Reads `path`; throws TelemetryError (file cannot be opened or is not a regular file, e.g.
/// "PATH: is a FIFO, not a regular file" at once instead of waiting for a writer; malformed header
/// or row).
TelemetryLog read_telemetry_csv(const std::string& path);

/// Parses CSV text from `in`; `source` names it in error messages.
TelemetryLog parse_telemetry_csv(std::istream& in, const std::string& source);

}  // namespace ctracc::telemetry
