// team.json: a team written by write_team reads back the same; a missing file is "no team"; a
// broken one is an error naming the file, including numbers that do not fit (tests/fuzz,
// team_file: json::get<int> turned 1e300 into undefined behaviour and 4294967297 into 1 robot).
#include <fstream>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "scratch_dir.h"
#include "team_file.h"

namespace railsan::cli {
namespace {
using ::testing::AllOf;
using ::testing::HasSubstr;

std::string read_error(const std::filesystem::path& dir, const std::string& json) {
  std::ofstream(team_file(dir)) << json;
  try {
    (void)read_team(dir);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "no error";
}

TEST(TeamFile, RoundTripsAndIsOptional) {
  test::ScratchDir dir("team_file");
  EXPECT_FALSE(read_team(dir.path()).has_value());
  const TeamFile t{"fast", 4, "termini", 18446744073709551615ULL, 542, {{2, 1}, {2, 1}, {1, 2}, {1, 2}}};
  write_team(dir.path(), t);
  const auto back = read_team(dir.path());
  ASSERT_TRUE(back.has_value());
  EXPECT_EQ(back->preset, t.preset);
  EXPECT_EQ(back->robots, t.robots);
  EXPECT_EQ(back->seed, t.seed);
  EXPECT_EQ(back->episodes, t.episodes);
  EXPECT_EQ(back->bodies, t.bodies);
}

TEST(TeamFile, NumbersOfTheWrongKindOrRangeAreErrors) {
  test::ScratchDir dir("team_file");
  const std::string file = team_file(dir.path()).string();
  auto team = [](const std::string& robots, const std::string& seed, const std::string& episodes) {
    return R"({"preset":"fast","station":"termini","robots":)" + robots + R"(,"seed":)" + seed + R"(,"episodes":)" +
           episodes + "}";
  };
  EXPECT_THAT(read_error(dir.path(), team("1e300", "1", "0")), AllOf(HasSubstr(file), HasSubstr("robots must be an integer")));
  EXPECT_THAT(read_error(dir.path(), team("4294967297", "1", "0")), HasSubstr("robots must be an integer"));
  EXPECT_THAT(read_error(dir.path(), team("2.5", "1", "0")), HasSubstr("robots must be an integer"));
  EXPECT_THAT(read_error(dir.path(), team("0", "1", "0")), HasSubstr("robots must be an integer from 1"));
  EXPECT_THAT(read_error(dir.path(), team("2", "-1", "0")), HasSubstr("seed must be a non-negative integer"));
  EXPECT_THAT(read_error(dir.path(), team("2", "1.5", "0")), HasSubstr("seed must be a non-negative integer"));
  EXPECT_THAT(read_error(dir.path(), team("2", "1", "-3")), HasSubstr("episodes must be an integer from 0"));
  EXPECT_THAT(read_error(dir.path(), team("2", "1", "1e3")), HasSubstr("episodes must be an integer"));
  EXPECT_EQ(read_error(dir.path(), team("2", "18446744073709551615", "7")), "no error");
}

TEST(TeamFile, BodiesMustBeIntegersOnePerRobot) {
  test::ScratchDir dir("team_file");
  const std::string head = R"({"preset":"fast","station":"termini","robots":2,"seed":1,"episodes":0,)";
  EXPECT_THAT(read_error(dir.path(), head + R"("footprints":[1,1e99],"speeds":[1,1]})"),
              HasSubstr("footprints must be an integer"));
  EXPECT_THAT(read_error(dir.path(), head + R"("footprints":3,"speeds":[1,1]})"), HasSubstr("footprints must be a list"));
  EXPECT_THAT(read_error(dir.path(), head + R"("footprints":[1],"speeds":[1,1]})"), HasSubstr("must list 2 robots"));
  EXPECT_EQ(read_error(dir.path(), head + R"("footprints":[1,2],"speeds":[1,3]})"), "no error");
  EXPECT_THAT(read_error(dir.path(), "{\"preset\": "), AllOf(HasSubstr("not a valid team file")));
}

}  // namespace
}  // namespace railsan::cli
