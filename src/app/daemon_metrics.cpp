// The `metrics` request of the control socket (docs/OPERATIONS.md, "metrics"): status, and from
// the same snapshot what a Prometheus histogram needs (ctracc-scope's /metrics renders it).

#include <cstdint>
#include <vector>

#include "ctracc/app/daemon.hpp"
#include "ctracc/safety/fault.hpp"

namespace ctracc::app {
namespace {

// ns: the buckets' upper edges, 1-2-5 from 10 µs; those above the histogram's range (2 ms, the
// LatencyHistogramOptions default) or off its bins are left out. +Inf is `count`.
constexpr std::int64_t kBucketEdgesNs[] = {
    10'000,    20'000,    50'000,     100'000,    200'000,    500'000,    1'000'000,
    2'000'000, 5'000'000, 10'000'000, 20'000'000, 50'000'000, 100'000'000};

nlohmann::json histogram_json(const rt::LatencySnapshot& s) {
  nlohmann::json le = nlohmann::json::array();
  nlohmann::json below = nlohmann::json::array();
  for (const std::int64_t edge : kBucketEdgesNs) {
    if (edge > s.range_ns || s.bin_width_ns <= 0 || edge % s.bin_width_ns != 0) continue;
    le.push_back(edge);
    below.push_back(s.count_below(edge));
  }
  return {{"le_ns", le},
          {"cumulative", below},
          {"count", s.count},
          {"sum_ns", s.mean_ns * static_cast<double>(s.count)}};
}

}  // namespace

nlohmann::json Daemon::metrics_json() const {
  const rt::LoopStatisticsSnapshot st = stats_.snapshot();
  nlohmann::json reply = status_reply(snapshot_.read(), st);
  reply["histograms"] = {{"wake", histogram_json(st.wake_latency)},
                         {"compute", histogram_json(st.compute_time)}};
  nlohmann::json faults = nlohmann::json::object();
  const auto counts = events_->faults_by_cause();
  for (std::size_t c = 1; c < counts.size(); ++c)  // 0 is "none"
    faults[safety::to_string(static_cast<safety::FaultCause>(c))] = counts[c];
  reply["faults_by_cause"] = faults;
  reply["events_lost"] = events_->lost();
  return reply;
}

}  // namespace ctracc::app
