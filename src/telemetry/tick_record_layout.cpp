#include "ctracc/telemetry/tick_record_layout.hpp"

#include "ctracc/telemetry/telemetry_error.hpp"

namespace ctracc::telemetry {

const char* column_prefix(Quantity quantity) noexcept {
  switch (quantity) {
    case Quantity::kQd:
      return "qd";
    case Quantity::kQ:
      return "q";
    case Quantity::kDqd:
      return "dqd";
    case Quantity::kDq:
      return "dq";
    case Quantity::kTau:
      return "tau";
    case Quantity::kRho:
      return "rho";
  }
  return "?";
}

std::optional<std::string_view> row_state_name(double code) noexcept {
  if (!(code >= 0.0) || code >= static_cast<double>(kRowStateNames.size()) ||
      code != static_cast<double>(static_cast<std::size_t>(code))) {
    return std::nullopt;  // NaN, negative, too large or not an integer
  }
  return kRowStateNames[static_cast<std::size_t>(code)];
}

std::optional<std::size_t> parse_row_state(std::string_view name) noexcept {
  for (std::size_t i = 0; i < kRowStateNames.size(); ++i) {
    if (kRowStateNames[i] == name) return i;
  }
  return std::nullopt;
}

std::string row_state_list() {
  std::string list;
  for (const std::string_view name : kRowStateNames) {
    if (!list.empty()) list += ", ";
    list += name;
  }
  return list;
}

TickRecordLayout::TickRecordLayout(std::size_t dof) : dof_(dof) {
  if (dof == 0) {
    throw TelemetryError("telemetry record: the number of joints must be at least 1");
  }
}

std::vector<std::string> TickRecordLayout::column_names() const {
  std::vector<std::string> names;
  names.reserve(width());
  names.emplace_back("t");
  for (std::size_t j = 0; j < dof_; ++j) {
    for (std::size_t k = 0; k < kQuantitiesPerJoint; ++k) {
      names.push_back(column_prefix(static_cast<Quantity>(k)) + std::to_string(j + 1));
    }
  }
  names.emplace_back(kStateColumn);
  return names;
}

std::string TickRecordLayout::csv_header() const {
  std::string header;
  for (const std::string& name : column_names()) {
    if (!header.empty()) {
      header += ',';
    }
    header += name;
  }
  return header;
}

bool TickRecordLayout::pack(
    std::span<double> record, double t_s, const Eigen::Ref<const Eigen::VectorXd>& qd,
    const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& dqd,
    const Eigen::Ref<const Eigen::VectorXd>& dq, const Eigen::Ref<const Eigen::VectorXd>& tau,
    const Eigen::Ref<const Eigen::VectorXd>& rho, std::size_t state) const noexcept {
  const auto n = static_cast<Eigen::Index>(dof_);
  if (record.size() != width() || qd.size() != n || q.size() != n || dqd.size() != n ||
      dq.size() != n || tau.size() != n || rho.size() != n || state >= kRowStateNames.size()) {
    return false;
  }
  record[kTimeIndex] = t_s;
  for (std::size_t j = 0; j < dof_; ++j) {
    const auto i = static_cast<Eigen::Index>(j);
    double* joint = record.data() + index(Quantity::kQd, j);
    joint[0] = qd[i];
    joint[1] = q[i];
    joint[2] = dqd[i];
    joint[3] = dq[i];
    joint[4] = tau[i];
    joint[5] = rho[i];
  }
  record[state_index()] = static_cast<double>(state);
  return true;
}

}  // namespace ctracc::telemetry
