// The telemetry CSV reader `ctracc report` uses: read_telemetry_csv() on a file the harness
// writes, then the eq. (24) metrics over it (one trajectory period, 2π s, as the report's
// default, and a period of 1 ms so that short logs reach the metrics too). TelemetryError is the
// documented refusal ("FILE:LINE: reason"); any other exception escapes and is a finding.
// Properties of an accepted log: t strictly increasing and finite, every row of the header's
// width with a state code, warnings name the file; the metrics over the tracking rows (the
// report's default) and over every row, refusing a short window or taking it.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>

#include "ctracc/telemetry/telemetry_csv_reader.hpp"
#include "ctracc/telemetry/telemetry_error.hpp"
#include "ctracc/telemetry/tracking_metrics.hpp"
#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::filesystem::path path =
      std::filesystem::path(ctracc::fuzz::scratch_directory()) / "run.csv";
  ctracc::fuzz::write_file(path, std::string_view(reinterpret_cast<const char*>(data), size));
  try {
    const ctracc::telemetry::TelemetryLog log = ctracc::telemetry::read_telemetry_csv(path);
    CTRACC_FUZZ_CHECK(log.dof() >= 1);
    for (std::size_t i = 0; i < log.size(); ++i) {
      CTRACC_FUZZ_CHECK(log.row(i).size() == log.layout().width());
      CTRACC_FUZZ_CHECK(std::isfinite(log.time_s(i)));
      if (i > 0) CTRACC_FUZZ_CHECK(log.time_s(i) > log.time_s(i - 1));
      CTRACC_FUZZ_CHECK(log.state(i) < ctracc::telemetry::kRowStateNames.size());
    }
    for (const std::string& w : log.warnings()) {
      CTRACC_FUZZ_CHECK(std::string_view(w).starts_with(path.string()));
    }
    for (const double period_s : {2.0 * 3.141592653589793, 1e-3}) {
      for (const bool every_row : {false, true}) {
        for (const bool allow_short : {false, true}) {
          ctracc::telemetry::TrackingMetricsOptions options;
          options.period_s = period_s;
          if (every_row) options.state.reset();
          options.allow_short_window = allow_short;
          try {
            const auto m = ctracc::telemetry::compute_tracking_metrics(log, options);
            CTRACC_FUZZ_CHECK(m.joints.size() == log.dof());
            CTRACC_FUZZ_CHECK(m.window_samples >= 1 && m.window_samples <= m.rows_counted);
            CTRACC_FUZZ_CHECK(m.rows_counted <= m.rows_total && m.rows_total == log.size());
            CTRACC_FUZZ_CHECK(!every_row || m.rows_counted == log.size());
            CTRACC_FUZZ_CHECK(allow_short || !m.short_window);
            CTRACC_FUZZ_CHECK(!m.short_window || m.window_samples == m.rows_counted);
          } catch (const ctracc::telemetry::TelemetryError& e) {
            // too short for the period, empty, or no row in the state: documented
            CTRACC_FUZZ_CHECK(std::string_view(e.what()).starts_with(path.string()));
          }
        }
      }
    }
  } catch (const ctracc::telemetry::TelemetryError& e) {
    CTRACC_FUZZ_CHECK(std::string_view(e.what()).starts_with(path.string()));
  }
  return 0;
}
