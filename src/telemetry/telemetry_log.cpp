#include "ctracc/telemetry/telemetry_log.hpp"

#include <utility>

#include "ctracc/telemetry/telemetry_error.hpp"

namespace ctracc::telemetry {

TelemetryLog::TelemetryLog(std::size_t dof, std::string source)
    : layout_(dof), source_(std::move(source)) {}

void TelemetryLog::append(std::span<const double> record) {
  if (record.size() != layout_.width()) {
    throw TelemetryError(source_ + ": record of " + std::to_string(record.size()) +
                         " values, expected " + std::to_string(layout_.width()) + " for " +
                         std::to_string(layout_.dof()) + " joints");
  }
  if (!row_state_name(record[layout_.state_index()])) {
    throw TelemetryError(source_ + ": record with state " +
                         std::to_string(record[layout_.state_index()]) + ", not a state code");
  }
  values_.insert(values_.end(), record.begin(), record.end());
}

Eigen::VectorXd TelemetryLog::column(Quantity quantity, std::size_t joint) const {
  Eigen::VectorXd out(static_cast<Eigen::Index>(size()));
  for (std::size_t i = 0; i < size(); ++i) {
    out[static_cast<Eigen::Index>(i)] = value(i, quantity, joint);
  }
  return out;
}

Eigen::VectorXd TelemetryLog::time_column() const {
  Eigen::VectorXd out(static_cast<Eigen::Index>(size()));
  for (std::size_t i = 0; i < size(); ++i) {
    out[static_cast<Eigen::Index>(i)] = time_s(i);
  }
  return out;
}

}  // namespace ctracc::telemetry
