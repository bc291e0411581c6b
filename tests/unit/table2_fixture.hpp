// The Table 2 problem (twelve noise-free schedule poses, the data-sheet nominal) as a fixture.
#pragma once

#include "test_support.hpp"

#include <gtest/gtest.h>

namespace psocal::test {

class Table2Fixture : public ::testing::Test {
 protected:
  void SetUp() override {
    counts_ = table2_counts<double>();
    ASSERT_EQ(problem_.set(span_of(counts_), sim::table2_nominal()), Status::kOk);
  }
  std::array<Vec3<double>, kSchedulePoses> counts_{};
  CalibrationProblem<double> problem_;
};

}  // namespace psocal::test
