// Pictures: colours by cell kind, robots drawn, panels laid side by side.
#include <filesystem>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "render/heatmap_image.h"
#include "sim_test_support.h"

namespace railsan::render {
namespace {

TEST(PriorityColour, DarkRedToRedToYellowOnASquareRootScale) {
  EXPECT_EQ(priority_colour(1.0f), cv::Vec3b(0, 255, 255));  // yellow (BGR)
  EXPECT_EQ(priority_colour(0.25f), cv::Vec3b(0, 0, 255));   // sqrt = 0.5: pure red
  const cv::Vec3b low = priority_colour(0.0625f);            // sqrt = 0.25: 90 + 330/4 = 172.5
  EXPECT_EQ(low[1], 0);
  EXPECT_EQ(low[2], 172);                                    // saturate_cast rounds half to even
  const cv::Vec3b high = priority_colour(0.5625f);           // sqrt = 0.75: green 510/4 = 127.5
  EXPECT_EQ(high[2], 255);
  EXPECT_EQ(high[1], 128);
}

TEST(RenderFrame, ObstaclesBlackPriorityColouredWakeTintedRobotDrawn) {
  const auto map = test::drawn_map({"#....",
                                    ".....",
                                    "....."});
  cv::Mat1f s(3, 5, 0.0f);
  s(0, 4) = 1.0f;
  cv::Mat1b wake(3, 5, static_cast<unsigned char>(0));
  wake(2, 0) = 1;  // cleaned by robot 0
  const std::vector<sim::Cell> robots{{2, 4}};
  const int px = 8;
  const cv::Mat3b img = render_frame({s, map->free, wake, robots, 0.05}, px);
  ASSERT_EQ(img.rows, 3 * px);
  ASSERT_EQ(img.cols, 5 * px);
  EXPECT_EQ(img(px / 2, px / 2), cv::Vec3b(0, 0, 0));                  // obstacle (0,0)
  EXPECT_EQ(img(px / 2, 4 * px + px / 2), cv::Vec3b(0, 255, 255));     // priority 1 at (0,4)
  EXPECT_EQ(img(px + px / 2, 1 * px + px / 2), cv::Vec3b(48, 48, 48)); // clean floor (1,1)
  EXPECT_NE(img(2 * px + px / 2, px / 2), cv::Vec3b(48, 48, 48));      // wake is tinted
  EXPECT_EQ(img(2 * px + px / 2, 4 * px + px / 2), robot_colour(0));   // robot disc at (2,4)
}

TEST(SideBySide, CaptionedImagesInARow) {
  const cv::Mat3b a(40, 30, cv::Vec3b(10, 10, 10)), b(40, 50, cv::Vec3b(20, 20, 20));
  const cv::Mat3b panel = side_by_side({a, b}, {"0 robots", "8 robots"});
  EXPECT_EQ(panel.cols, 30 + 6 + 50);
  EXPECT_EQ(panel.rows, 40 + 26);
  EXPECT_EQ(panel(26 + 5, 5), cv::Vec3b(10, 10, 10));
  EXPECT_EQ(panel(26 + 5, 36 + 5), cv::Vec3b(20, 20, 20));
  EXPECT_THROW(side_by_side({a}, {}), std::invalid_argument);
}

TEST(WritePng, RoundTripsAndNamesTheFileOnFailure) {
  const auto path = std::filesystem::temp_directory_path() / "railsan_render_test.png";
  const cv::Mat3b img(4, 6, cv::Vec3b(1, 2, 3));
  write_png(path, img);
  const cv::Mat back = cv::imread(path.string());
  ASSERT_FALSE(back.empty());
  EXPECT_EQ(cv::norm(back, img, cv::NORM_INF), 0.0);
  std::filesystem::remove(path);
  try {
    write_png("/nonexistent-dir/x.png", img);
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent-dir/x.png"), std::string::npos);
  }
}

}  // namespace
}  // namespace railsan::render
