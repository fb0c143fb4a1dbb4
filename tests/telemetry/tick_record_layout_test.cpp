#include "ctracc/telemetry/tick_record_layout.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "allocation_counter.hpp"
#include "ctracc/telemetry/telemetry_error.hpp"

namespace ctracc::telemetry {
namespace {

TEST(TickRecordLayout, HeaderOfTwoJointsIsTheDocumentedOne) {
  const TickRecordLayout layout(2);
  EXPECT_EQ(layout.width(), 14u);
  EXPECT_EQ(layout.csv_header(), "t,qd1,q1,dqd1,dq1,tau1,rho1,qd2,q2,dqd2,dq2,tau2,rho2,state");
  EXPECT_EQ(TickRecordLayout(1).csv_header(), "t,qd1,q1,dqd1,dq1,tau1,rho1,state");
  EXPECT_EQ(TickRecordLayout(12).column_names().back(), "state");
  EXPECT_EQ(TickRecordLayout(12).column_names()[72], "rho12");
  EXPECT_EQ(TickRecordLayout(12).width(), 74u);
  EXPECT_EQ(TickRecordLayout(12).state_index(), 73u);
}

TEST(TickRecordLayout, StateWordsAndCodesRoundTripAndNothingElseIsAState) {
  EXPECT_EQ(kRowStateNames[kTrackingRowState], "tracking");
  for (std::size_t code = 0; code < kRowStateNames.size(); ++code) {
    EXPECT_EQ(row_state_name(static_cast<double>(code)), kRowStateNames[code]);
    EXPECT_EQ(parse_row_state(kRowStateNames[code]), code);
  }
  for (const double bad : {-1.0, 10.0, 2.5, std::nan(""), 1e300, -0.5}) {
    EXPECT_FALSE(row_state_name(bad).has_value()) << bad;
  }
  for (const char* bad : {"", "Tracking", "tracking ", "3", "all", "trackin"}) {
    EXPECT_FALSE(parse_row_state(bad).has_value()) << bad;
  }
  EXPECT_EQ(row_state_list(),
            "disabled, holding, moving, tracking, stopping, disabling, faulted, stopped, "
            "streaming, teach");
}

TEST(TickRecordLayout, IndicesMatchTheHeader) {
  const TickRecordLayout layout(3);
  const std::vector<std::string> names = layout.column_names();
  for (std::size_t j = 0; j < 3; ++j) {
    for (std::size_t k = 0; k < 6; ++k) {
      const auto quantity = static_cast<Quantity>(k);
      EXPECT_EQ(names[layout.index(quantity, j)],
                std::string(column_prefix(quantity)) + std::to_string(j + 1));
    }
  }
  EXPECT_EQ(names[TickRecordLayout::kTimeIndex], "t");
}

TEST(TickRecordLayout, ZeroJointsIsRefused) {
  EXPECT_THROW(TickRecordLayout(0), TelemetryError);
}

TEST(TickRecordLayout, PackPlacesEveryValueWithoutAllocating) {
  const TickRecordLayout layout(2);
  const Eigen::VectorXd qd = Eigen::Vector2d(1, 2), q = Eigen::Vector2d(3, 4),
                        dqd = Eigen::Vector2d(5, 6), dq = Eigen::Vector2d(7, 8),
                        tau = Eigen::Vector2d(9, 10), rho = Eigen::Vector2d(11, 12);
  std::vector<double> record(layout.width(), -1.0);
  bool packed = false;
  {
    ctracc::test::NoAllocationScope scope;
    packed = layout.pack(record, 0.5, qd, q, dqd, dq, tau, rho, 6);
    EXPECT_EQ(scope.allocations(), 0u);
  }
  ASSERT_TRUE(packed);
  const std::vector<double> expected{0.5, 1, 3, 5, 7, 9, 11, 2, 4, 6, 8, 10, 12, 6};
  EXPECT_EQ(record, expected);

  const Eigen::VectorXd wrong = Eigen::Vector3d::Zero();
  std::vector<double> untouched(layout.width(), -1.0);
  EXPECT_FALSE(layout.pack(untouched, 0.5, qd, q, dqd, wrong, tau, rho, 3));
  EXPECT_FALSE(layout.pack(untouched, 0.5, qd, q, dqd, dq, tau, rho, kRowStateNames.size()));
  EXPECT_EQ(untouched, std::vector<double>(layout.width(), -1.0));
  std::vector<double> short_record(layout.width() - 1);
  EXPECT_FALSE(layout.pack(short_record, 0.5, qd, q, dqd, dq, tau, rho, 3));
}

}  // namespace
}  // namespace ctracc::telemetry
