// base/stats.h against figures worked by hand and the published t table.
#include "base/stats.h"

#include <cmath>

#include <gtest/gtest.h>

namespace {
using railsan::base::spread_of;
using railsan::base::student_t975;

TEST(StudentT, TheTableAndBeyondItAgreeWithThePublishedQuantiles) {
  EXPECT_DOUBLE_EQ(student_t975(1), 12.706);
  EXPECT_DOUBLE_EQ(student_t975(5), 2.571);
  EXPECT_DOUBLE_EQ(student_t975(19), 2.093);
  EXPECT_DOUBLE_EQ(student_t975(30), 2.042);
  // Beyond the table (published: df 40 2.021, 60 2.000, 120 1.980, 1000 1.962).
  EXPECT_NEAR(student_t975(40), 2.021, 0.0005);
  EXPECT_NEAR(student_t975(60), 2.000, 0.0005);
  EXPECT_NEAR(student_t975(120), 1.980, 0.0005);
  EXPECT_NEAR(student_t975(1000), 1.962, 0.0005);
  // Just past the table: t(0.975, 31) = 2.03951 to five decimals.
  EXPECT_NEAR(student_t975(31), 2.03951, 0.00001);
  EXPECT_TRUE(std::isnan(student_t975(0)));
}

TEST(Spread, MeanSdAndIntervalOfFourFigures) {
  // 1, 2, 3, 4: mean 2.5; squares about the mean 2.25 + 0.25 + 0.25 + 2.25 = 5, / 3 -> sd 1.290994;
  // half-width 3.182 * 1.290994 / 2 = 2.053972.
  const auto s = spread_of({1, 2, 3, 4});
  EXPECT_EQ(s.n, 4u);
  EXPECT_DOUBLE_EQ(s.mean, 2.5);
  EXPECT_NEAR(s.sd, 1.290994, 1e-6);
  EXPECT_NEAR(s.ci95, 2.053972, 1e-6);
  EXPECT_NEAR(s.low(), 0.446028, 1e-6);
  EXPECT_NEAR(s.high(), 4.553972, 1e-6);
}

TEST(Spread, OneFigureHasNoIntervalAndNoneHasNoMean) {
  const auto one = spread_of({7});
  EXPECT_EQ(one.n, 1u);
  EXPECT_DOUBLE_EQ(one.mean, 7);
  EXPECT_DOUBLE_EQ(one.sd, 0);
  EXPECT_TRUE(std::isnan(one.ci95));
  const auto none = spread_of({});
  EXPECT_EQ(none.n, 0u);
  EXPECT_TRUE(std::isnan(none.mean));
  // Equal figures: no spread, an interval of width 0.
  const auto same = spread_of({3, 3, 3});
  EXPECT_DOUBLE_EQ(same.sd, 0);
  EXPECT_DOUBLE_EQ(same.ci95, 0);
}

}  // namespace
