// Tests of the run folder writer (common/runlog): file layout, CSV rows, overwrite protection and
// the atomic summary.
#include <unistd.h>

#include <cstdint>
#include <filesystem>
#include <memory>
#include <fstream>
#include <iterator>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "runlog/run_folder.h"
#include "scratch_dir.h"

namespace railsan::runlog {
namespace {
namespace fs = std::filesystem;
using ::testing::AllOf;
using ::testing::ElementsAre;
using ::testing::HasSubstr;

using test::read_file;
using test::split_csv;
std::vector<std::string> lines_of(const fs::path& path) { return test::split_lines(read_file(path)); }
std::vector<std::string> split(const std::string& line) { return split_csv(line); }

class RunFolderTest : public ::testing::Test {
 protected:
  void SetUp() override {
    scratch_ = std::make_unique<test::ScratchDir>("railsan_runlog_test");
    base_ = scratch_->path();
    run_ = base_ / "runs" / "run1";  // two levels that do not exist yet
  }
  void TearDown() override { scratch_.reset(); }

  std::unique_ptr<test::ScratchDir> scratch_;
  fs::path base_;
  fs::path run_;
};

TEST_F(RunFolderTest, CreatesFilesWithHeadersAndFrames) {
  ASSERT_FALSE(fs::exists(run_));
  {
    RunFolder folder(run_, false);
    EXPECT_EQ(folder.dir(), run_);
    EXPECT_TRUE(fs::is_regular_file(run_ / "episodes.csv"));
    EXPECT_TRUE(fs::is_regular_file(run_ / "steps.csv"));
    EXPECT_TRUE(fs::is_regular_file(run_ / "timeline.csv"));
    EXPECT_TRUE(fs::is_directory(run_ / "frames"));
    EXPECT_TRUE(fs::is_empty(run_ / "frames"));
    EXPECT_FALSE(fs::exists(run_ / "summary.json"));
  }
  EXPECT_EQ(read_file(run_ / "episodes.csv"), std::string(kEpisodesHeader) + "\n");
  EXPECT_EQ(read_file(run_ / "steps.csv"), std::string(kStepsHeader) + "\n");
  EXPECT_EQ(read_file(run_ / "timeline.csv"), std::string(kTimelineHeader) + "\n");
}

TEST_F(RunFolderTest, HeadersNameTheDocumentedColumns) {
  EXPECT_THAT(split(kEpisodesHeader), ElementsAre("episode", "seed", "robots", "policy", "steps", "reached_goal",
                                                  "clean_fraction", "priority_left", "total_reward"));
  EXPECT_THAT(split(kStepsHeader), ElementsAre("episode", "step", "agent", "action", "row", "col", "moved", "cp",
                                               "reward", "clean_fraction", "priority_left", "acted"));
  EXPECT_THAT(split(kTimelineHeader),
              ElementsAre("episode", "step", "clean_fraction", "priority_left", "team_reward", "clusters_present"));
}

TEST_F(RunFolderTest, RowsReachTheDiskAtTheEndOfAnEpisode) {
  RunFolder folder(run_, false);
  StepRow s1{.episode = 0, .step = 1, .agent = 0, .action = 2, .row = 10, .col = 20, .moved = true,
             .cp = 0.125, .reward = 1.5, .clean_fraction = 0.25, .priority_left = 12.75};
  StepRow s2{.episode = 0, .step = 1, .agent = 1, .action = 7, .row = 3, .col = 4, .moved = false,
             .cp = 0.0, .reward = -2.0, .clean_fraction = 0.25, .priority_left = 12.75};
  StepRow idle{.episode = 0, .step = 1, .agent = 2, .action = -1, .row = 5, .col = 6, .moved = false, .cp = 0.0,
               .reward = 0.0, .clean_fraction = 0.25, .priority_left = 12.75, .acted = false};
  TimelineRow t0{.episode = 0, .step = 0, .clean_fraction = 0.1, .priority_left = 14.0, .team_reward = 0.0,
                 .clusters_present = 5};
  TimelineRow t1{.episode = 0, .step = 1, .clean_fraction = 0.25, .priority_left = 12.75, .team_reward = -0.5,
                 .clusters_present = 4};
  EpisodeRow e{.episode = 0, .seed = std::numeric_limits<std::uint64_t>::max(), .robots = 2, .policy = "greedy",
               .steps = 1, .reached_goal = true, .clean_fraction = 0.25, .priority_left = 12.75,
               .total_reward = -0.5};
  folder.add_step(s1);
  folder.add_step(s2);
  folder.add_step(idle);
  folder.add_timeline(t0);
  folder.add_timeline(t1);
  folder.add_episode(e);

  // Read while the folder is still open: add_episode has flushed everything.
  const auto steps = lines_of(run_ / "steps.csv");
  ASSERT_EQ(steps.size(), 4u);
  EXPECT_EQ(steps[0], kStepsHeader);
  EXPECT_THAT(split(steps[1]), ElementsAre("0", "1", "0", "2", "10", "20", "1", "0.125000", "1.500000", "0.250000",
                                           "12.750000", "1"));
  EXPECT_THAT(split(steps[2]), ElementsAre("0", "1", "1", "7", "3", "4", "0", "0.000000", "-2.000000", "0.250000",
                                           "12.750000", "1"));
  EXPECT_THAT(split(steps[3]), ElementsAre("0", "1", "2", "-1", "5", "6", "0", "0.000000", "0.000000", "0.250000",
                                           "12.750000", "0"));

  const auto timeline = lines_of(run_ / "timeline.csv");
  ASSERT_EQ(timeline.size(), 3u);
  EXPECT_EQ(timeline[0], kTimelineHeader);
  EXPECT_THAT(split(timeline[1]), ElementsAre("0", "0", "0.100000", "14.000000", "0.000000", "5"));
  EXPECT_THAT(split(timeline[2]), ElementsAre("0", "1", "0.250000", "12.750000", "-0.500000", "4"));

  const auto episodes = lines_of(run_ / "episodes.csv");
  ASSERT_EQ(episodes.size(), 2u);
  EXPECT_EQ(episodes[0], kEpisodesHeader);
  EXPECT_THAT(split(episodes[1]), ElementsAre("0", "18446744073709551615", "2", "greedy", "1", "1", "0.250000",
                                              "12.750000", "-0.500000"));

  // A second episode appends; reached_goal false is written as 0.
  EpisodeRow e2 = e;
  e2.episode = 1;
  e2.seed = 42;
  e2.reached_goal = false;
  e2.steps = 400;
  folder.add_episode(e2);
  const auto episodes2 = lines_of(run_ / "episodes.csv");
  ASSERT_EQ(episodes2.size(), 3u);
  EXPECT_EQ(episodes2[1], episodes[1]);
  EXPECT_THAT(split(episodes2[2]), ElementsAre("1", "42", "2", "greedy", "400", "0", "0.250000", "12.750000",
                                               "-0.500000"));
}

TEST_F(RunFolderTest, EveryRowHasAsManyFieldsAsItsHeader) {
  EXPECT_EQ(split(to_csv(EpisodeRow{})).size(), split(kEpisodesHeader).size());
  EXPECT_EQ(split(to_csv(StepRow{})).size(), split(kStepsHeader).size());
  EXPECT_EQ(split(to_csv(TimelineRow{})).size(), split(kTimelineHeader).size());
}

// A resumed run cuts each file back to the sizes of its persisted state and appends from there:
// the rows written after the snapshot are gone (they are played again), the ones before stay.
TEST_F(RunFolderTest, AResumedFolderCutsBackToTheSnapshotAndAppends) {
  TimelineRow t{.episode = 1, .step = 0, .clean_fraction = 0.5, .priority_left = 3.0, .team_reward = 0.0,
                .clusters_present = 0};
  CsvSizes at;
  {
    RunFolder folder(run_, false);
    folder.add_timeline(t);
    at = folder.flush();
    EXPECT_EQ(at.timeline, fs::file_size(run_ / "timeline.csv"));
    EXPECT_EQ(at.episodes, std::string(kEpisodesHeader).size() + 1);  // the header line only
    t.step = 1;
    folder.add_timeline(t);  // after the snapshot: to be dropped
    t.step = 2;
    folder.add_timeline(t);
    folder.flush();
  }
  ASSERT_EQ(lines_of(run_ / "timeline.csv").size(), 4u);
  {
    RunFolder resumed(run_, at);
    t.step = 1;
    t.team_reward = 7.0;  // played again, differently
    resumed.add_timeline(t);
    resumed.add_episode(EpisodeRow{.episode = 1, .seed = 9, .robots = 1, .policy = "greedy", .steps = 1});
  }
  const auto timeline = lines_of(run_ / "timeline.csv");
  ASSERT_EQ(timeline.size(), 3u);
  EXPECT_EQ(timeline[0], kTimelineHeader);
  EXPECT_EQ(split(timeline[1])[1], "0");
  EXPECT_EQ(split(timeline[2])[1], "1");
  EXPECT_EQ(split(timeline[2])[4], "7.000000");
  const auto episodes = lines_of(run_ / "episodes.csv");
  ASSERT_EQ(episodes.size(), 2u);
  EXPECT_EQ(split(episodes[1])[0], "1");
  EXPECT_EQ(lines_of(run_ / "steps.csv").size(), 1u);  // the header, untouched
}

TEST_F(RunFolderTest, ResumingAFolderThatIsNotTheSnapshotsIsRefused) {
  { RunFolder folder(run_, false); }
  try {
    RunFolder resumed(run_, CsvSizes{.episodes = 1'000'000, .steps = 10, .timeline = 10});
    FAIL() << "resumed a folder shorter than its snapshot";
  } catch (const RunFolderError& e) {
    EXPECT_THAT(e.what(), AllOf(HasSubstr("episodes.csv"), HasSubstr("1000000")));
  }
  fs::remove(run_ / "steps.csv");
  try {
    RunFolder resumed(run_, CsvSizes{.episodes = 10, .steps = 10, .timeline = 10});
    FAIL() << "resumed a folder without steps.csv";
  } catch (const RunFolderError& e) {
    EXPECT_THAT(e.what(), HasSubstr("steps.csv"));
  }
}

TEST_F(RunFolderTest, FramePath) {
  const RunFolder folder(run_, false);
  EXPECT_EQ(folder.frame_path(3, 12), run_ / "frames" / "ep0003_step0012.png");
  EXPECT_EQ(folder.frame_path(0, 0), run_ / "frames" / "ep0000_step0000.png");
}

TEST_F(RunFolderTest, ExistingRunIsRefusedWithoutForce) {
  { RunFolder first(run_, false); }
  try {
    RunFolder second(run_, false);
    ADD_FAILURE() << "a second run into the same folder was accepted";
  } catch (const RunFolderError& e) {
    EXPECT_THAT(std::string(e.what()), AllOf(HasSubstr(run_.string()), HasSubstr("--force")));
  }
}

TEST_F(RunFolderTest, EachRunFileAloneIsEnoughToRefuse) {
  for (const char* name : {"episodes.csv", "steps.csv", "timeline.csv", "summary.json"}) {
    fs::remove_all(run_);
    fs::create_directories(run_);
    std::ofstream(run_ / name) << "x\n";
    EXPECT_THROW(RunFolder(run_, false), RunFolderError) << name;
  }
  fs::remove_all(run_);
  fs::create_directories(run_ / "frames");
  EXPECT_THROW(RunFolder(run_, false), RunFolderError) << "frames";
}

TEST_F(RunFolderTest, OverwriteReplacesTheOldRun) {
  const fs::path frame = run_ / "frames" / "ep0000_step0001.png";
  {
    RunFolder first(run_, false);
    first.add_step(StepRow{.episode = 0, .step = 1});
    first.add_timeline(TimelineRow{.episode = 0, .step = 1});
    first.add_episode(EpisodeRow{.episode = 0, .policy = "random"});
    first.write_summary(nlohmann::json{{"old", true}});
  }
  std::ofstream(frame) << "png";
  ASSERT_EQ(lines_of(run_ / "episodes.csv").size(), 2u);
  ASSERT_TRUE(fs::exists(run_ / "summary.json"));
  ASSERT_TRUE(fs::exists(frame));

  {
    RunFolder second(run_, true);
    second.add_episode(EpisodeRow{.episode = 0, .policy = "greedy"});
  }
  const auto episodes = lines_of(run_ / "episodes.csv");
  ASSERT_EQ(episodes.size(), 2u);
  EXPECT_EQ(split(episodes[1])[3], "greedy");
  EXPECT_EQ(lines_of(run_ / "steps.csv"), std::vector<std::string>{kStepsHeader});
  EXPECT_EQ(lines_of(run_ / "timeline.csv"), std::vector<std::string>{kTimelineHeader});
  EXPECT_FALSE(fs::exists(run_ / "summary.json"));
  EXPECT_TRUE(fs::is_directory(run_ / "frames"));
  EXPECT_FALSE(fs::exists(frame));
}

TEST_F(RunFolderTest, ExistingFolderWithoutRunFilesIsAccepted) {
  fs::create_directories(run_);
  std::ofstream(run_ / "notes.txt") << "keep me\n";
  EXPECT_NO_THROW(RunFolder(run_, false));
  EXPECT_EQ(read_file(run_ / "notes.txt"), "keep me\n");
  // --force removes only run files, never the user's own.
  EXPECT_NO_THROW(RunFolder(run_, true));
  EXPECT_EQ(read_file(run_ / "notes.txt"), "keep me\n");
}

TEST_F(RunFolderTest, WriteSummaryIsValidJsonAndAtomic) {
  const nlohmann::json summary = {
      {"policy", "greedy"},
      {"robots", 3},
      {"seed", std::numeric_limits<std::uint64_t>::max()},
      {"mean_clean_fraction", 0.9876543210123},
      {"episodes", nlohmann::json::array({1, 2, 3})},
      {"config", {{"spreading", {{"sigma_cells", 0.9}, {"period_steps", 2}}}, {"moving", false}}},
      {"map", "termini \"quoted\" ünïcode"},
  };
  const RunFolder folder(run_, false);
  folder.write_summary(summary);
  EXPECT_FALSE(fs::exists(run_ / "summary.json.tmp"));
  ASSERT_TRUE(fs::is_regular_file(run_ / "summary.json"));
  const nlohmann::json back = nlohmann::json::parse(read_file(run_ / "summary.json"));
  EXPECT_EQ(back, summary);

  // A second summary replaces the first.
  folder.write_summary(nlohmann::json{{"final", 1}});
  EXPECT_EQ(nlohmann::json::parse(read_file(run_ / "summary.json")), (nlohmann::json{{"final", 1}}));
  EXPECT_FALSE(fs::exists(run_ / "summary.json.tmp"));
}

TEST_F(RunFolderTest, RegularFileIsRefused) {
  const fs::path file = base_ / "a_file";
  std::ofstream(file) << "not a folder\n";
  for (const bool overwrite : {false, true}) {
    try {
      RunFolder folder(file, overwrite);
      ADD_FAILURE() << "a regular file was accepted as a run folder (overwrite " << overwrite << ")";
    } catch (const RunFolderError& e) {
      EXPECT_THAT(std::string(e.what()), AllOf(HasSubstr(file.string()), HasSubstr("not a folder")));
    }
  }
  EXPECT_EQ(read_file(file), "not a folder\n");  // and left untouched
}

TEST_F(RunFolderTest, FolderInsideARegularFileCannotBeCreated) {
  const fs::path file = base_ / "a_file";
  std::ofstream(file) << "x";
  EXPECT_THROW(RunFolder(file / "run", false), RunFolderError);
}

}  // namespace
}  // namespace railsan::runlog

namespace railsan::runlog {
namespace {
// Issue 16: a policy name with commas and a newline forged whole rows of episodes.csv.
TEST(CsvField, QuotesWhatWouldSplitARowAndParsesBackToTheSameText) {
  EXPECT_EQ(csv_field("greedy"), "greedy");
  EXPECT_EQ(csv_field(""), "");
  EXPECT_EQ(csv_field("a,b"), "\"a,b\"");
  EXPECT_EQ(csv_field("say \"hi\""), "\"say \"\"hi\"\"\"");
  EXPECT_EQ(csv_field("x\ny"), "\"x\ny\"");
  EXPECT_EQ(csv_field(" pad"), "\" pad\"");
  const std::string forged = "greedy,1,1,2,999,1,0.99,0,0\n2,3,4";
  EpisodeRow r;
  r.episode = 1;
  r.seed = 2;
  r.robots = 3;
  r.policy = forged;
  r.steps = 40;
  const std::string line = to_csv(r);
  const auto f = parse_csv_line(line);
  ASSERT_EQ(f.size(), 9u);
  EXPECT_EQ(f[3], forged);
  EXPECT_EQ(f[4], "40");
  EXPECT_EQ(parse_csv_line("1,,\"\"\"\",x"), (std::vector<std::string>{"1", "", "\"", "x"}));
  EXPECT_THROW(parse_csv_line("1,\"open"), RunFolderError);
}
}  // namespace
}  // namespace railsan::runlog
