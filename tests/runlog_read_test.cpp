// Tests of the run files' readers (common/runlog/rows.h, csv_table.h): what RunFolder and
// TelemetryFile write reads back as the same rows, and each way a file can be wrong gives an error
// naming the file, the line and the column. Every expected message and value is written out by
// hand.
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "runlog/run_folder.h"
#include "scratch_dir.h"

namespace railsan::runlog {
namespace {
namespace fs = std::filesystem;
using test::read_file;

const std::string kHeader =
    "episode,seed,robots,policy,steps,reached_goal,clean_fraction,priority_left,total_reward";

class RunFileReadTest : public ::testing::Test {
 protected:
  void SetUp() override { scratch_ = std::make_unique<test::ScratchDir>("railsan_runlog_read_test"); }

  // episodes.csv holding exactly `text`.
  fs::path episodes(const std::string& text) {
    const fs::path file = scratch_->path() / "episodes.csv";
    std::ofstream(file, std::ios::binary | std::ios::trunc) << text;
    return file;
  }
  // The message read_episodes throws for `file`, or "" when it reads it.
  static std::string error_of(const fs::path& file, LastLine last = LastLine::must_be_complete) {
    try {
      (void)read_episodes(file, last);
    } catch (const RunFolderError& e) {
      return e.what();
    }
    return "";
  }

  std::unique_ptr<test::ScratchDir> scratch_;
};

void expect_equal(const EpisodeRow& got, const EpisodeRow& want) {
  EXPECT_EQ(got.episode, want.episode);
  EXPECT_EQ(got.seed, want.seed);
  EXPECT_EQ(got.robots, want.robots);
  EXPECT_EQ(got.policy, want.policy);
  EXPECT_EQ(got.steps, want.steps);
  EXPECT_EQ(got.reached_goal, want.reached_goal);
  EXPECT_EQ(got.clean_fraction, want.clean_fraction);
  EXPECT_EQ(got.priority_left, want.priority_left);
  EXPECT_EQ(got.total_reward, want.total_reward);
}

TEST_F(RunFileReadTest, EpisodesWrittenByTheRunFolderReadBackAsTheSameRows) {
  // Values with at most 6 decimals come back exactly; a policy name that CSV must quote (issue 16)
  // comes back whole.
  const EpisodeRow first{.episode = 1, .seed = std::numeric_limits<std::uint64_t>::max(), .robots = 2,
                         .policy = "greedy", .steps = 174, .reached_goal = true, .clean_fraction = 0.98,
                         .priority_left = 12.75, .total_reward = -0.5};
  const EpisodeRow second{.episode = 2, .seed = 0, .robots = 254, .policy = "a,\"b\"\nc", .steps = 0,
                          .reached_goal = false, .clean_fraction = 0.0, .priority_left = 0.125,
                          .total_reward = 1234.000001};
  const fs::path run = scratch_->path() / "run";
  {
    RunFolder folder(run, false);
    folder.add_episode(first);
    folder.add_episode(second);
  }
  const CsvRead<EpisodeRow> read = read_episodes(run / "episodes.csv");
  ASSERT_EQ(read.rows.size(), 2u);
  expect_equal(read.rows[0], first);
  expect_equal(read.rows[1], second);
  EXPECT_EQ(read.dropped_line, 0u);
}

TEST_F(RunFileReadTest, AFigureComesBackAsWrittenWithSixDecimals) {
  const fs::path run = scratch_->path() / "run";
  {
    RunFolder folder(run, false);
    folder.add_episode({.episode = 3, .policy = "dqn", .clean_fraction = 0.1234567, .total_reward = -2.0000004});
  }
  const auto rows = read_episodes(run / "episodes.csv").rows;
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_EQ(rows[0].clean_fraction, 0.123457);
  EXPECT_EQ(rows[0].total_reward, -2.0);
}

TEST_F(RunFileReadTest, TimelineRowsReadBack) {
  const fs::path run = scratch_->path() / "run";
  {
    RunFolder folder(run, false);
    folder.add_timeline({.episode = 1, .step = 0, .clean_fraction = 0.5, .priority_left = 3.0, .team_reward = 0.0,
                         .clusters_present = 7});
    folder.add_timeline({.episode = 1, .step = 1, .clean_fraction = 0.625, .priority_left = 2.25,
                         .team_reward = -1.5, .clusters_present = 6});
    folder.add_episode({.episode = 1, .policy = "greedy"});
  }
  const auto rows = read_timeline(run / "timeline.csv").rows;
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[1].episode, 1);
  EXPECT_EQ(rows[1].step, 1);
  EXPECT_EQ(rows[1].clean_fraction, 0.625);
  EXPECT_EQ(rows[1].priority_left, 2.25);
  EXPECT_EQ(rows[1].team_reward, -1.5);
  EXPECT_EQ(rows[1].clusters_present, 6);
  EXPECT_EQ(rows[0].clusters_present, 7);
}

// telemetry.csv: 9 significant digits, an empty field for a value that is not finite, and a
// resumed run appends to the rows it has.
TEST_F(RunFileReadTest, TelemetryIsWrittenAsTheServerAlwaysWroteItAndReadsBack) {
  const fs::path file = scratch_->path() / "telemetry.csv";
  {
    TelemetryFile t(file, false);
    ASSERT_TRUE(t.ok());
    t.add({.episode = 1, .agent_id = 3, .steps = 250, .episode_return = -4.0, .epsilon = 0.1, .loss = 0.5,
           .mean_q = 1.5, .env_steps = 100, .train_steps = 10});
  }
  {
    TelemetryFile t(file, true);
    t.add({.episode = 2, .agent_id = 0, .steps = 7, .episode_return = 1.0 / 3.0, .epsilon = 1.0,
           .loss = std::numeric_limits<double>::quiet_NaN(), .mean_q = std::numeric_limits<double>::infinity(),
           .env_steps = 18446744073709551615u, .train_steps = 0});
  }
  EXPECT_EQ(read_file(file),
            "episode,agent_id,steps,episode_return,epsilon,loss,mean_q,env_steps,train_steps\n"
            "1,3,250,-4,0.1,0.5,1.5,100,10\n"
            "2,0,7,0.333333333,1,,,18446744073709551615,0\n");
  const auto rows = read_telemetry(file).rows;
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[0].agent_id, 3u);
  EXPECT_EQ(rows[0].steps, 250u);
  EXPECT_EQ(rows[0].episode_return, -4.0);
  EXPECT_EQ(rows[0].epsilon, 0.1);
  EXPECT_EQ(rows[0].train_steps, 10u);
  EXPECT_EQ(rows[1].episode_return, 0.333333333);
  EXPECT_TRUE(std::isnan(rows[1].loss));
  EXPECT_TRUE(std::isnan(rows[1].mean_q));  // infinity is not finite either: empty, read as NaN
  EXPECT_EQ(rows[1].env_steps, 18446744073709551615u);
}

TEST_F(RunFileReadTest, HeadersComeFromTheColumnLists) {
  EXPECT_EQ(kEpisodesHeader, kHeader);
  EXPECT_EQ(kTimelineHeader, "episode,step,clean_fraction,priority_left,team_reward,clusters_present");
  EXPECT_EQ(kTelemetryHeader, "episode,agent_id,steps,episode_return,epsilon,loss,mean_q,env_steps,train_steps");
}

TEST_F(RunFileReadTest, AHeaderOnlyFileHasNoRows) {
  EXPECT_TRUE(read_episodes(episodes(kHeader + "\n")).rows.empty());
}

TEST_F(RunFileReadTest, AMissingOrEmptyFileIsRefused) {
  const fs::path none = scratch_->path() / "none.csv";
  EXPECT_EQ(error_of(none), none.string() + ": cannot read: No such file or directory");
  const fs::path file = episodes("");
  EXPECT_EQ(error_of(file), file.string() + ":1: the file is empty; expected the header '" + kHeader + "'");
}

TEST_F(RunFileReadTest, AHeaderFromAnotherVersionIsRefusedNamingTheColumn) {
  const std::string expected = "; expected '" + kHeader + "'";
  // Without priority_left (a layout this version does not write).
  fs::path file = episodes("episode,seed,robots,policy,steps,reached_goal,clean_fraction,total_reward\n");
  EXPECT_EQ(error_of(file), file.string() + ":1: not the header this version writes (column 8 is 'total_reward', "
                                            "expected 'priority_left')" + expected);
  file = episodes(kHeader + ",duration_s\n1,2,3,p,4,1,0.5,0.5,0.5,9\n");
  EXPECT_EQ(error_of(file), file.string() + ":1: not the header this version writes (column 10 'duration_s' is not "
                                            "one of this version's)" + expected);
  file = episodes("episode,seed\n");
  EXPECT_EQ(error_of(file), file.string() + ":1: not the header this version writes (column 3 'robots' is "
                                            "missing)" + expected);
}

TEST_F(RunFileReadTest, CrLfLineEndsAreRefused) {
  const fs::path file = episodes(kHeader + "\r\n1,2,3,p,4,1,0.5,0.5,0.5\r\n");
  EXPECT_EQ(error_of(file), file.string() + ":1: the line ends in CR LF; a run file's lines end in LF alone");
}

TEST_F(RunFileReadTest, ARowWithAFieldTooFewOrTooManyIsRefusedNamingTheMissingColumn) {
  fs::path file = episodes(kHeader + "\n1,2,3,p,4,1,0.5,0.5,0.5\n2,2,3,p,4,1,0.5,0.5\n");
  EXPECT_EQ(error_of(file), file.string() + ":3: column 'total_reward' is missing (the line has 8 fields, the header 9)");
  file = episodes(kHeader + "\n1,2,3,p,4,1,0.5,0.5,0.5,6\n");
  EXPECT_EQ(error_of(file), file.string() + ":2: the line has 10 fields, the header 9");
  file = episodes(kHeader + "\n1,2,3,p,4,1,0.5,0.5,0.5\n\n");
  EXPECT_EQ(error_of(file), file.string() + ":3: an empty line");
}

TEST_F(RunFileReadTest, AFieldThatIsNotOfItsColumnsKindIsRefusedNamingTheColumn) {
  auto row_error = [&](const std::string& row) { return error_of(episodes(kHeader + "\n" + row + "\n")); };
  const std::string f = (scratch_->path() / "episodes.csv").string();
  EXPECT_EQ(row_error("1,2,3,p,12x,1,0.5,0.5,0.5"), f + ":2: column 'steps' is '12x', not an integer");
  EXPECT_EQ(row_error("1.5,2,3,p,4,1,0.5,0.5,0.5"), f + ":2: column 'episode' is '1.5', not an integer");
  EXPECT_EQ(row_error("1,-2,3,p,4,1,0.5,0.5,0.5"),
            f + ":2: column 'seed' is '-2', not a whole number from 0 to 18446744073709551615");
  EXPECT_EQ(row_error("1,18446744073709551616,3,p,4,1,0.5,0.5,0.5"),
            f + ":2: column 'seed' is '18446744073709551616', not a whole number from 0 to 18446744073709551615");
  EXPECT_EQ(row_error("1,2,3,p,4,yes,0.5,0.5,0.5"), f + ":2: column 'reached_goal' is 'yes', not 0 or 1");
  EXPECT_EQ(row_error("1,2,3,p,4,1,,0.5,0.5"), f + ":2: column 'clean_fraction' is '', not a number");
  EXPECT_EQ(row_error("1,2,3,p,4,1,0.5, 0.5,0.5"), f + ":2: column 'priority_left' is ' 0.5', not a number");
  EXPECT_EQ(row_error("1,2,3,p,4,1,0.5,0.5,\x01\xff"), f + ":2: column 'total_reward' is '\\x01\\xff', not a number");
}

TEST_F(RunFileReadTest, AFileLargerThanARunFileCanBeIsRefusedUnread) {
  const fs::path file = episodes(kHeader + "\n");
  fs::resize_file(file, kMaxCsvBytes + 1);  // sparse: no gigabyte is written
  EXPECT_EQ(error_of(file), file.string() + ": 1073741825 bytes, more than the 1073741824 a run file may have; not read");
}

// A run killed in the middle of writing a row leaves it without its line end. Where the caller
// allows it (the resume, the episode count of an interrupted train, its plots) that row is left
// out and its line named; elsewhere the file is refused.
TEST_F(RunFileReadTest, ACutOffLastRowIsRefusedOrLeftOutAsTheCallerSays) {
  const fs::path run = scratch_->path() / "run";
  {
    RunFolder folder(run, false);
    folder.add_episode({.episode = 1, .seed = 11, .robots = 2, .policy = "dqn", .steps = 9});
    folder.add_episode({.episode = 2, .seed = 12, .robots = 2, .policy = "dqn", .steps = 8});
  }
  const fs::path file = run / "episodes.csv";
  std::ofstream(file, std::ios::app) << "3,13,2,dqn,7,0,0.25";
  EXPECT_EQ(error_of(file), file.string() + ":4: the line has no line end (or opens a quote it does not close): the "
                                            "file stops in the middle of a row");
  const CsvRead<EpisodeRow> read = read_episodes(file, LastLine::may_be_cut_off);
  ASSERT_EQ(read.rows.size(), 2u);
  EXPECT_EQ(read.rows[1].episode, 2);
  EXPECT_EQ(read.rows[1].steps, 8);
  EXPECT_EQ(read.dropped_line, 4u);

  // Cut inside a quoted policy name: the same.
  const fs::path quoted = episodes(kHeader + "\n1,2,3,\"a,b");
  EXPECT_EQ(read_episodes(quoted, LastLine::may_be_cut_off).dropped_line, 2u);
  EXPECT_THAT(error_of(quoted), ::testing::HasSubstr(":2: the line has no line end"));
}

TEST_F(RunFileReadTest, TheToleranceCoversOnlyACutOffLastRow) {
  // A complete last row that is wrong, a wrong row before it, or a cut-off header are still errors.
  fs::path file = episodes(kHeader + "\n1,2,3,p,4,1,0.5,0.5,x\n");
  EXPECT_EQ(error_of(file, LastLine::may_be_cut_off), file.string() + ":2: column 'total_reward' is 'x', not a number");
  file = episodes(kHeader + "\n1,2,3,p,4,1,0.5,0.5\n2,2,3,p,4,1,0.5,0.5,0.5\n3,2");
  EXPECT_EQ(error_of(file, LastLine::may_be_cut_off),
            file.string() + ":2: column 'total_reward' is missing (the line has 8 fields, the header 9)");
  file = episodes("episode,seed,rob");
  EXPECT_THAT(error_of(file, LastLine::may_be_cut_off), ::testing::HasSubstr(":1: the line has no line end"));
}

TEST_F(RunFileReadTest, ARowSpanningLinesIsNamedByTheLineItStartsOn) {
  const fs::path file = episodes(kHeader + "\n1,2,3,\"two\nlines\",4,1,0.5,0.5,0.5\n2,2,3,p,4,2,0.5,0.5,0.5\n");
  EXPECT_EQ(error_of(file), file.string() + ":4: column 'reached_goal' is '2', not 0 or 1");
}

}  // namespace
}  // namespace railsan::runlog
