// The ROS 2 bridge's mapping of railsan's grid to ROS messages (common/ros2/grid.h), and the cells
// as Nav2's map_server loads an image (mapio::map_server_occupancy), without DDS: hand-computed
// values on small maps, and the CDR bytes of one message as rmw_fastrtps writes them (XCDR1).
#include <cmath>
#include <cstring>
#include <numbers>
#include <vector>

#include <fastdds/rtps/common/SerializedPayload.h>
#include <gtest/gtest.h>

#include "mapio/map_loader.h"
#include "ros2/grid.h"

namespace railsan::ros2 {
namespace {

// 3 rows x 4 cols, 0.5 m cells, origin (-1, 2): the top-right cell (0, 3) is an obstacle.
sim::StationMap small_map(double yaw = 0.0) {
  sim::StationMap m;
  m.free = cv::Mat1b(3, 4, static_cast<unsigned char>(1));
  m.free(0, 3) = 0;
  m.resolution_m = 0.5;
  m.origin_x_m = -1.0;
  m.origin_y_m = 2.0;
  m.origin_yaw_rad = yaw;
  return m;
}

TEST(Ros2Grid, OccupancyGridDataStartAtTheBottomRowOfTheImage) {
  cv::Mat_<signed char> image = (cv::Mat_<signed char>(2, 3) << 1, 2, 3, 4, 5, 6);
  EXPECT_EQ(bottom_up(image), (std::vector<std::int8_t>{4, 5, 6, 1, 2, 3}));
}

TEST(Ros2Grid, ACellCentreIsInMetresFromTheOriginWithRowZeroAtTheTop) {
  const sim::StationMap m = small_map();
  Pose top_left = cell_centre(m, {0, 0});
  EXPECT_DOUBLE_EQ(top_left.position().x(), -0.75);  // -1 + 0.5 * 0.5
  EXPECT_DOUBLE_EQ(top_left.position().y(), 3.25);   // 2 + (3 - 1 - 0 + 0.5) * 0.5
  Pose bottom_right = cell_centre(m, {2, 3});
  EXPECT_DOUBLE_EQ(bottom_right.position().x(), 0.75);
  EXPECT_DOUBLE_EQ(bottom_right.position().y(), 2.25);
  EXPECT_DOUBLE_EQ(bottom_right.orientation().w(), 1.0);
  EXPECT_DOUBLE_EQ(bottom_right.orientation().z(), 0.0);
}

TEST(Ros2Grid, AMapWithAYawRotatesTheCellOffsetsAboutTheOrigin) {
  const sim::StationMap m = small_map(std::numbers::pi / 2);
  // Offsets (0.25, 1.25) along the map's axes: rotated by 90 degrees, (-1.25, 0.25).
  Pose p = cell_centre(m, {0, 0});
  EXPECT_NEAR(p.position().x(), -2.25, 1e-12);
  EXPECT_NEAR(p.position().y(), 2.25, 1e-12);
}

TEST(Ros2Grid, HeatmapCellsAreHundredTimesThePriorityRoundedAndObstaclesAreOccupied) {
  const sim::StationMap m = small_map();
  std::vector<std::uint16_t> q(12, 0);
  q[0] = 65535;   // 1.0 -> 100
  q[1] = 32768;   // 0.500008 -> 50
  q[2] = 32767;   // 0.499992 -> 50
  q[3] = 40000;   // the obstacle: 100 whatever its priority
  q[4] = 2949;    // 0.044999 -> 4
  q[5] = 3277;    // 0.050004 -> 5
  q[6] = 328;     // 0.005005 -> 1 (0.5005 rounds up)
  q[7] = 327;     // 0.004990 -> 0
  const cv::Mat_<signed char> cells = heatmap_cells(m, q);
  const std::vector<int> expected{100, 50, 50, 100, 4, 5, 1, 0, 0, 0, 0, 0};
  for (int i = 0; i < 12; ++i) EXPECT_EQ(cells(i / 4, i % 4), expected[static_cast<std::size_t>(i)]) << "cell " << i;
  EXPECT_THROW(heatmap_cells(m, std::vector<std::uint16_t>(11, 0)), std::invalid_argument);
}

TEST(Ros2Grid, AnOccupancyGridCarriesTheMapsSizeResolutionOriginAndFrame) {
  const sim::StationMap m = small_map(0.3);
  Time stamp;
  stamp.sec(7);
  stamp.nanosec(9);
  Time loaded;
  loaded.sec(5);
  cv::Mat_<signed char> cells(3, 4, static_cast<signed char>(0));
  cells(0, 3) = 100;
  const OccupancyGrid g = occupancy_grid(m, cells, stamp, loaded);
  EXPECT_EQ(g.header().frame_id(), "map");
  EXPECT_EQ(g.header().stamp().sec(), 7);
  EXPECT_EQ(g.header().stamp().nanosec(), 9u);
  EXPECT_EQ(g.info().map_load_time().sec(), 5);
  EXPECT_FLOAT_EQ(g.info().resolution(), 0.5f);
  EXPECT_EQ(g.info().width(), 4u);
  EXPECT_EQ(g.info().height(), 3u);
  EXPECT_DOUBLE_EQ(g.info().origin().position().x(), -1.0);
  EXPECT_DOUBLE_EQ(g.info().origin().position().y(), 2.0);
  EXPECT_DOUBLE_EQ(g.info().origin().orientation().z(), std::sin(0.15));
  EXPECT_DOUBLE_EQ(g.info().origin().orientation().w(), std::cos(0.15));
  ASSERT_EQ(g.data().size(), 12u);
  EXPECT_EQ(g.data()[11], 100);  // the image's top-right cell is the grid's last
  EXPECT_EQ(g.data()[3], 0);
  EXPECT_THROW(occupancy_grid(m, cv::Mat_<signed char>(4, 3), stamp, loaded), std::invalid_argument);
}

TEST(Ros2Grid, RobotPosesKeepTheOrderGivenAndGoalsStandAtTheCellCentre) {
  const sim::StationMap m = small_map();
  const std::vector<sim::Cell> robots{{2, 3}, {0, 0}};
  const PoseArray poses = robot_poses(m, robots, Time{});
  ASSERT_EQ(poses.poses().size(), 2u);
  EXPECT_EQ(poses.header().frame_id(), "map");
  EXPECT_DOUBLE_EQ(poses.poses()[0].position().x(), 0.75);
  EXPECT_DOUBLE_EQ(poses.poses()[1].position().y(), 3.25);
  const PoseStamped goal = goal_pose(m, {1, 2}, Time{});
  EXPECT_DOUBLE_EQ(goal.pose().position().x(), 0.25);  // -1 + 2.5 * 0.5
  EXPECT_DOUBLE_EQ(goal.pose().position().y(), 2.75);  // 2 + 1.5 * 0.5
}

TEST(Ros2Grid, AGoalIsWhereTheMoveRuleTakesTheRobotAtItsSpeed) {
  const sim::StationMap m = small_map();  // (0, 3) is an obstacle
  EXPECT_EQ(goal_cell(m, {2, 0}, sim::Action::E, 1), (sim::Cell{2, 1}));
  EXPECT_EQ(goal_cell(m, {2, 0}, sim::Action::E, 2), (sim::Cell{2, 2}));
  EXPECT_EQ(goal_cell(m, {2, 0}, sim::Action::E, 5), (sim::Cell{2, 3}));   // the map's edge ends the move
  EXPECT_EQ(goal_cell(m, {0, 1}, sim::Action::E, 3), (sim::Cell{0, 2}));   // the obstacle ends it
  EXPECT_EQ(goal_cell(m, {0, 0}, sim::Action::N, 1), (sim::Cell{0, 0}));   // blocked: it stays
}

TEST(Ros2Grid, WallClockTimeSplitsIntoSecondsAndNanoseconds) {
  const Time t = time_of(std::chrono::system_clock::time_point(std::chrono::milliseconds(1'500)));
  EXPECT_EQ(t.sec(), 1);
  EXPECT_EQ(t.nanosec(), 500'000'000u);
}

// XCDR1, little endian, as rmw_fastrtps writes a PoseStamped: the encapsulation (CDR_LE), the
// stamp's two 4-byte integers, frame_id as length 4 (with its NUL) and "map\0", then seven doubles
// aligned to 8 from the start of the body: 4 + 8 + 8 + 56 = 76 bytes.
TEST(Ros2Grid, APoseStampedSerializesAsPlainCdr) {
  PoseStamped goal = goal_pose(small_map(), {1, 2}, time_of(std::chrono::system_clock::time_point(std::chrono::seconds(3))));
  geometry_msgs::msg::dds_::PoseStamped_PubSubType type;
  EXPECT_EQ(std::string(type.getName()), "geometry_msgs::msg::dds_::PoseStamped_");
  eprosima::fastrtps::rtps::SerializedPayload_t payload(type.getSerializedSizeProvider(&goal)());
  ASSERT_TRUE(type.serialize(&goal, &payload));
  ASSERT_EQ(payload.length, 76u);
  const std::vector<unsigned char> head(payload.data, payload.data + 20);
  EXPECT_EQ(head, (std::vector<unsigned char>{0, 1, 0, 0, 3, 0, 0, 0, 0, 0, 0, 0, 4, 0, 0, 0, 'm', 'a', 'p', 0}));
  double x = 0.0;
  std::memcpy(&x, payload.data + 20, sizeof x);
  EXPECT_DOUBLE_EQ(x, 0.25);
}

}  // namespace
}  // namespace railsan::ros2

namespace railsan::mapio {
namespace {

TEST(MapServerOccupancy, TrinaryGivesFreeOccupiedAndUnknownAsMapServerDoes) {
  MapMetadata meta;  // occupied_thresh 0.65, free_thresh 0.196, trinary
  const cv::Mat1b image = (cv::Mat1b(1, 5) << 254, 0, 205, 128, 100);
  const cv::Mat_<signed char> cells = map_server_occupancy(image, meta);
  // p = (255 - v) / 255: 0.004 free; 1.0 occupied; 0.196078 and 0.498 neither; 0.608 neither.
  EXPECT_EQ(cells(0, 0), 0);
  EXPECT_EQ(cells(0, 1), 100);
  EXPECT_EQ(cells(0, 2), -1);
  EXPECT_EQ(cells(0, 3), -1);
  EXPECT_EQ(cells(0, 4), -1);
  meta.negate = true;  // p = v / 255
  EXPECT_EQ(map_server_occupancy(image, meta)(0, 0), 100);
  EXPECT_EQ(map_server_occupancy(image, meta)(0, 1), 0);
}

TEST(MapServerOccupancy, ScaleMapsTheBandBetweenTheThresholdsOntoZeroToHundred) {
  MapMetadata meta;
  meta.mode = "scale";
  const cv::Mat1b image = (cv::Mat1b(1, 3) << 128, 254, 0);
  const cv::Mat_<signed char> cells = map_server_occupancy(image, meta);
  EXPECT_EQ(cells(0, 0), 67);  // rint((127/255 - 0.196) / 0.454 * 100) = rint(66.53)
  EXPECT_EQ(cells(0, 1), 0);
  EXPECT_EQ(cells(0, 2), 100);
}

TEST(MapServerOccupancy, RawTakesThePixelAsTheValueAndAboveHundredAsUnknown) {
  MapMetadata meta;
  meta.mode = "raw";
  const cv::Mat1b image = (cv::Mat1b(1, 3) << 0, 50, 255);
  const cv::Mat_<signed char> cells = map_server_occupancy(image, meta);
  EXPECT_EQ(cells(0, 0), 0);
  EXPECT_EQ(cells(0, 1), 50);
  EXPECT_EQ(cells(0, 2), -1);
}

TEST(MapServerOccupancy, TheShippedStationLoadsWithItsObstaclesWhereTheStationMapHasThem) {
  const std::string yaml = std::string(RAILSAN_SOURCE_DATA_DIR) + "/maps/termini/termini.yaml";
  const cv::Mat_<signed char> cells = load_map_server_occupancy(yaml);
  const sim::StationMap map = load_station_map(yaml);
  ASSERT_EQ(cells.rows, map.rows());
  ASSERT_EQ(cells.cols, map.cols());
  for (int r = 0; r < map.rows(); ++r) {
    for (int c = 0; c < map.cols(); ++c) ASSERT_EQ(cells(r, c) == 0, map.free(r, c) != 0) << r << "," << c;
  }
}

}  // namespace
}  // namespace railsan::mapio
