#pragma once
// A telemetry log held in memory: rows of the record of tick_record_layout.hpp. Filled by
// read_telemetry_csv() (`ctracc report`) or appended to directly by an offline run (`ctracc sim`),
// and the input of the eq. (24) metrics. Not for the tick (append allocates).

#include <Eigen/Core>
#include <cstddef>
#include <span>
#include <string>
#include <vector>

#include "ctracc/telemetry/tick_record_layout.hpp"

namespace ctracc::telemetry {

/// Rows of tick records, in time order.
class TelemetryLog {
 public:
  /// `source` names the log in error messages (a file name, or e.g. "sim case ct").
  explicit TelemetryLog(std::size_t dof, std::string source = "telemetry log");

  const TickRecordLayout& layout() const noexcept { return layout_; }
  std::size_t dof() const noexcept { return layout_.dof(); }
  std::size_t size() const noexcept { return values_.size() / layout_.width(); }
  bool empty() const noexcept { return values_.empty(); }
  const std::string& source() const noexcept { return source_; }

  void reserve(std::size_t rows) { values_.reserve(rows * layout_.width()); }
  /// Appends one record (layout().width() doubles); throws TelemetryError for a wrong size.
  void append(std::span<const double> record);

  std::span<const double> row(std::size_t i) const noexcept {
    return {values_.data() + i * layout_.width(), layout_.width()};
  }
  double time_s(std::size_t i) const noexcept {
    return values_[i * layout_.width() + TickRecordLayout::kTimeIndex];
  }
  double value(std::size_t i, Quantity quantity, std::size_t joint) const noexcept {
    return values_[i * layout_.width() + layout_.index(quantity, joint)];
  }
  /// The state code of row i (kRowStateNames).
  std::size_t state(std::size_t i) const noexcept {
    return static_cast<std::size_t>(values_[i * layout_.width() + layout_.state_index()]);
  }
  /// One quantity of one joint (0-based) over all rows; time_column() for t.
  Eigen::VectorXd column(Quantity quantity, std::size_t joint) const;
  Eigen::VectorXd time_column() const;

  /// What the reader left out, one line each ("run.csv:9: the last row is cut short ..."): a
  /// report must show these beside its figures.
  const std::vector<std::string>& warnings() const noexcept { return warnings_; }
  void add_warning(std::string warning) { warnings_.push_back(std::move(warning)); }

 private:
  TickRecordLayout layout_;
  std::string source_;
  std::vector<double> values_;  // row-major, width() per row
  std::vector<std::string> warnings_;
};

}  // namespace ctracc::telemetry
