// `railsan experiment` over real railsan-server / railsan-agent processes: its rows are the plain
// runs' rows (checked against `railsan run --runtime in-process`, an independent route), its table
// and curves are the means of those rows, an interrupted experiment resumes without replaying what
// was finished, and another plan in the same folder or a missing team is refused before any run.
#include <sys/stat.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "process_support.h"

namespace railsan::test {
namespace {
namespace fs = std::filesystem;

// Short episodes on the default station: the rules and the accounting are the same as at 400 steps.
const std::string kShort = " --set episode.max_steps=40 ";

class Experiment : public ::testing::Test {
 protected:
  void SetUp() override {
    scratch_ = std::make_unique<ScratchDir>("railsan_experiment");
    dir_ = scratch_->path();
  }
  int railsan(const std::string& args, const std::string& name) {
    const std::string cmd = bin("railsan") + " " + args + " --no-progress --log-level warn >" +
                            (dir_ / (name + ".out")).string() + " 2>" + (dir_ / (name + ".err")).string();
    const int status = std::system(cmd.c_str());
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }
  std::string err(const std::string& name) { return read_file(dir_ / (name + ".err")); }
  std::string domain() { return " --domain " + std::to_string(domain_) + " "; }

  // A CSV file as rows of header -> field.
  static std::vector<std::map<std::string, std::string>> rows(const fs::path& csv) {
    const auto lines = split_lines(read_file(csv));
    std::vector<std::map<std::string, std::string>> out;
    if (lines.empty()) return out;
    const auto header = split_csv(lines[0]);
    for (std::size_t i = 1; i < lines.size(); ++i) {
      const auto f = split_csv(lines[i]);
      std::map<std::string, std::string> row;
      for (std::size_t k = 0; k < header.size() && k < f.size(); ++k) row[header[k]] = f[k];
      out.push_back(row);
    }
    return out;
  }

  std::unique_ptr<ScratchDir> scratch_;
  fs::path dir_;
  int domain_ = test_domain(70);
};

TEST_F(Experiment, Case1RowsAreThePlainRunsRowsAndTheTableTheirMeans) {
  const fs::path out = dir_ / "case1";
  ASSERT_EQ(railsan("experiment case1 --episodes 2 --robots 2,3 --policies planner,sweep,greedy --seed 77 --out " +
                        out.string() + kShort + domain(),
                    "e1"),
            0)
      << err("e1");
  const auto all = rows(out / "episodes.csv");
  ASSERT_EQ(all.size(), 2u * 2u * 3u);  // team sizes x policies x episodes

  // Every policy and team size, again through the other runtime, one `railsan run` each: the same
  // episodes, step for step (the planners read the team's cells from the frames over DDS).
  for (const char* policy : {"planner", "sweep", "greedy"}) {
    for (int robots : {2, 3}) {
      const std::string name = std::string(policy) + "-" + std::to_string(robots) + "r";
      ASSERT_EQ(railsan("run --runtime in-process --frame-every 0 --episodes 2 --seed 77 --policy " + std::string(policy) +
                            " --robots " + std::to_string(robots) + " --out " + (dir_ / name).string() + kShort,
                        name),
                0)
          << err(name);
      EXPECT_EQ(read_file(dir_ / name / "steps.csv"), read_file(out / "runs" / name / "steps.csv")) << name;
      const auto plain = rows(dir_ / name / "episodes.csv");
      int matched = 0;
      for (const auto& r : all) {
        if (r.at("policy") != policy || r.at("robots") != std::to_string(robots)) continue;
        const auto& p = plain.at(static_cast<std::size_t>(std::stoi(r.at("episode")) - 1));
        EXPECT_EQ(r.at("seed"), p.at("seed"));
        EXPECT_EQ(r.at("steps"), p.at("steps"));
        EXPECT_NEAR(std::stod(r.at("total_reward")), std::stod(p.at("total_reward")), 1e-6);
        ++matched;
      }
      EXPECT_EQ(matched, 2) << name;
    }
  }

  // The table: mean ± sample std of the rows, by hand.
  const std::string summary = read_file(out / "summary.md");
  for (const auto& policy : {"planner", "sweep"}) {
    std::vector<double> steps, early;
    for (const auto& r : all)
      if (r.at("policy") == policy && r.at("robots") == "3") {
        steps.push_back(std::stod(r.at("steps")));
        early.push_back(std::stod(r.at("priority_left_at_90")));
      }
    ASSERT_EQ(steps.size(), 2u);
    const double mean = (steps[0] + steps[1]) / 2, sd = std::abs(steps[0] - steps[1]) / std::sqrt(2.0);
    char cell[64];
    std::snprintf(cell, sizeof cell, "| %.1f ± %.1f |", mean, sd);
    const std::string row = std::string("| 3 | ") + policy + " | 2 |";
    const auto at = summary.find(row);
    ASSERT_NE(at, std::string::npos) << row << "\n" << summary;
    const std::string line = summary.substr(at, summary.find('\n', at) - at);
    EXPECT_NE(line.find(cell), std::string::npos) << line << " lacks " << cell;
    // Beside it, the mean's 95% interval: t(0.975, 1) = 12.706 times sd / sqrt(2).
    const double half = 12.706 * sd / std::sqrt(2.0);
    std::snprintf(cell, sizeof cell, "| %.1f – %.1f |", mean - half, mean + half);
    EXPECT_NE(line.find(cell), std::string::npos) << line << " lacks " << cell;
    // Episodes of 40 steps: "after 90 steps" is the last step's priority, as in episodes.csv.
    for (const auto& r : all)
      if (r.at("policy") == policy) {
        EXPECT_NEAR(std::stod(r.at("priority_left_at_90")), std::stod(r.at("priority_left")), 1e-3);
      }
  }
  for (const char* png : {"steps.png", "clean_over_time.png", "priority_over_time.png"}) {
    const cv::Mat img = cv::imread((out / png).string());
    EXPECT_FALSE(img.empty()) << png;
  }
  const auto plan = nlohmann::json::parse(read_file(out / "experiment.json"));
  EXPECT_EQ(plan["episodes"], 2);
  EXPECT_EQ(plan["seed"], 77);
  EXPECT_NE(plan["config_yaml"].get<std::string>().find("max_steps: 40"), std::string::npos);
}

TEST_F(Experiment, AnInterruptedExperimentResumesAndKeepsWhatWasFinished) {
  const fs::path out = dir_ / "resume";
  const std::string args = "experiment case1 --episodes 2 --robots 2 --policies greedy,random --seed 5 --out " + out.string() +
                           kShort + domain();
  ASSERT_EQ(railsan(args, "first"), 0) << err("first");
  const std::string before = read_file(out / "episodes.csv");
  const auto greedy_time = fs::last_write_time(out / "runs" / "greedy-2r" / "episodes.csv");
  // The random team's run as an interruption leaves it: no summary, a partial file.
  fs::remove(out / "runs" / "random-2r" / "summary.json");
  std::ofstream(out / "runs" / "random-2r" / "episodes.csv", std::ios::trunc) << "episode,seed\n1,";
  fs::remove(out / "episodes.csv");

  ASSERT_EQ(railsan(args, "again"), 0) << err("again");
  EXPECT_EQ(fs::last_write_time(out / "runs" / "greedy-2r" / "episodes.csv"), greedy_time) << "a finished run was replayed";
  EXPECT_TRUE(fs::exists(out / "runs" / "random-2r" / "summary.json"));
  EXPECT_EQ(read_file(out / "episodes.csv"), before);

  // Another plan in the same folder is refused, naming what differs; nothing is touched.
  EXPECT_EQ(railsan("experiment case1 --episodes 3 --robots 2 --policies greedy,random --seed 5 --out " + out.string() +
                        kShort + domain(),
                    "other"),
            1);
  EXPECT_NE(err("other").find("episodes was 2, is now 3"), std::string::npos) << err("other");
  EXPECT_EQ(read_file(out / "episodes.csv"), before);

  // A finished run whose rows were damaged afterwards: named, with the way out; nothing replayed.
  std::ofstream(out / "runs" / "greedy-2r" / "episodes.csv", std::ios::app) << "x,1,2,greedy,40,0,0.5,1,1\n";
  EXPECT_EQ(railsan(args, "damaged"), 1);
  EXPECT_NE(err("damaged").find("greedy-2r: its results cannot be read (" + (out / "runs" / "greedy-2r" / "episodes.csv").string() +
                                 ":4: column 'episode' is 'x', not an integer)"), std::string::npos)
      << err("damaged");
}

TEST_F(Experiment, AMissingTeamOrAWrongOptionIsRefusedBeforeAnyRun) {
  const fs::path out = dir_ / "refused";
  EXPECT_EQ(railsan("experiment case1 --robots 2 --policies dqn --teams " + (dir_ / "nowhere").string() + " --out " +
                        out.string() + domain(),
                    "noteam"),
            1);
  EXPECT_NE(err("noteam").find("nowhere"), std::string::npos) << err("noteam");
  EXPECT_FALSE(fs::exists(out / "runs")) << "a run started before the team was checked";
  EXPECT_EQ(railsan("experiment case1 --clusters 10 --out " + out.string(), "clusters"), 1);
  EXPECT_NE(err("clusters").find("--clusters"), std::string::npos) << err("clusters");
  EXPECT_NE(railsan("experiment case9", "kind"), 0);
}

TEST_F(Experiment, EveryRobotOfEveryRunGetsTheBodyAsked) {
  const fs::path out = dir_ / "bodies";
  ASSERT_EQ(railsan("experiment case1 --episodes 1 --robots 2 --policies greedy --footprints 0 --speeds 3 --out " +
                        out.string() + kShort + domain(),
                    "b"),
            0)
      << err("b");
  // A speed-3 robot moves up to 3 cells a step (consecutive cells of a robot in steps.csv).
  const int longest = std::max(longest_move(read_file(out / "runs" / "greedy-2r" / "steps.csv"), "0"),
                               longest_move(read_file(out / "runs" / "greedy-2r" / "steps.csv"), "1"));
  EXPECT_EQ(longest, 3);
  EXPECT_NE(read_file(out / "summary.md").find("footprint radii 0, speeds 3"), std::string::npos);
  // One value per robot cannot fit two team sizes: refused before anything runs.
  EXPECT_EQ(railsan("experiment case1 --robots 2,4 --policies greedy --speeds 1,2 --out " + (dir_ / "mixed").string() + domain(),
                    "mixed"),
            1);
  EXPECT_NE(err("mixed").find("--speeds has 2 values for 4 robots"), std::string::npos) << err("mixed");
  EXPECT_FALSE(fs::exists(dir_ / "mixed" / "runs"));
}

TEST_F(Experiment, Case2AndFigure2RunMovingCrowds) {
  const fs::path out = dir_ / "case2";
  ASSERT_EQ(railsan("experiment case2 --episodes 1 --robots 2 --policies greedy --clusters 20,60 --seed 9 --out " +
                        out.string() + " --set episode.max_steps=30" + domain(),
                    "c2"),
            0)
      << err("c2");
  const auto all = rows(out / "episodes.csv");
  ASSERT_EQ(all.size(), 2u);
  for (const auto& r : all) {
    EXPECT_EQ(r.at("steps"), "30");  // moving crowds keep coming back: no episode gets to 98% here
    // "mean clean": the clean fraction averaged over the steps 0..30 of the run's timeline.
    const std::string cell = "greedy-2r-" + r.at("clusters") + "c";
    double sum = 0;
    int n = 0;
    for (const auto& t : rows(out / "runs" / cell / "timeline.csv")) sum += std::stod(t.at("clean_fraction")), ++n;
    ASSERT_EQ(n, 31) << cell;
    EXPECT_NEAR(std::stod(r.at("mean_clean_fraction")), sum / n, 1e-5) << cell;
    const auto summary = nlohmann::json::parse(read_file(out / "runs" / cell / "summary.json"));
    EXPECT_NE(summary["config_yaml"].get<std::string>().find("moving: true"), std::string::npos);
    EXPECT_NE(summary["config_yaml"].get<std::string>().find("count: " + r.at("clusters")), std::string::npos);
  }
  EXPECT_FALSE(cv::imread((out / "clean_over_time-greedy.png").string()).empty());

  const fs::path fig = dir_ / "figure2";
  ASSERT_EQ(railsan("experiment figure2 --robots 0,2 --policies greedy --clusters 50 --steps 12 --out " + fig.string() + domain(),
                    "f2"),
            0)
      << err("f2");
  const cv::Mat panel = cv::imread((fig / "figure2.png").string());
  const cv::Mat frame = cv::imread((fig / "runs" / "greedy-2r-50c" / "frames" / "ep0001_step0012.png").string());
  ASSERT_FALSE(panel.empty());
  ASSERT_FALSE(frame.empty());
  EXPECT_GE(panel.cols, 2 * frame.cols);  // two pictures side by side
  const auto f = rows(fig / "episodes.csv");
  ASSERT_EQ(f.size(), 2u);
  for (const auto& r : f) EXPECT_EQ(r.at("steps"), "12");
  EXPECT_EQ(f[0].at("seed"), f[1].at("seed"));  // the same episode for both teams
}

// Moving crowds play the team trained under them where one ships for the team size (here a
// folder holding only a 2-robot one), and the case-1 team otherwise; case 1 never takes them.
TEST_F(Experiment, MovingCrowdsPlayTheCrowdTeamWhereThereIsOne) {
  const fs::path crowd = dir_ / "crowd-teams";
  fs::create_directories(crowd);
  const fs::path shipped = fs::path(RAILSAN_SOURCE_DATA_DIR) / "teams";
  fs::copy(shipped / "termini-fast-2r", crowd / "termini-fast-2r");
  const fs::path out = dir_ / "case2";
  ASSERT_EQ(railsan("experiment case2 --episodes 1 --robots 2,4 --policies dqn --clusters 30 --seed 9 --crowd-teams " +
                        crowd.string() + " --out " + out.string() + " --set episode.max_steps=8" + domain(),
                    "c2"),
            0)
      << err("c2");
  const auto plan = nlohmann::json::parse(read_file(out / "experiment.json"));
  EXPECT_EQ(plan.at("dqn_teams"), (nlohmann::json{fs::absolute(crowd / "termini-fast-2r").string(),
                                                  fs::absolute(shipped / "termini-fast-4r").string()}));
  EXPECT_EQ(rows(out / "episodes.csv").size(), 2u);  // both teams played

  // By default (no --teams), case 2 takes the shipped teams/crowd/ ones where they exist.
  const fs::path plain = dir_ / "case2-default";
  ASSERT_EQ(railsan("experiment case2 --episodes 1 --robots 2 --policies dqn --clusters 30 --seed 9 --out " +
                        plain.string() + " --set episode.max_steps=8" + domain(),
                    "c2d"),
            0)
      << err("c2d");
  const fs::path crowd2 = shipped / "crowd" / "termini-fast-2r";
  const fs::path expected = fs::exists(crowd2 / "team.json") ? crowd2 : shipped / "termini-fast-2r";
  EXPECT_EQ(nlohmann::json::parse(read_file(plain / "experiment.json")).at("dqn_teams"),
            (nlohmann::json{fs::absolute(expected).string()}));

  const fs::path one = dir_ / "case1";
  ASSERT_EQ(railsan("experiment case1 --episodes 1 --robots 2 --policies dqn --seed 9 --crowd-teams " + crowd.string() +
                        " --out " + one.string() + kShort + domain(),
                    "c1"),
            0)
      << err("c1");
  EXPECT_EQ(nlohmann::json::parse(read_file(one / "experiment.json")).at("dqn_teams"),
            (nlohmann::json{fs::absolute(shipped / "termini-fast-2r").string()}));
  // A folder that is not there is refused, naming it.
  EXPECT_EQ(railsan("experiment case2 --robots 2 --policies dqn --crowd-teams " + (dir_ / "nowhere").string() +
                        " --out " + (dir_ / "never").string() + domain(),
                    "bad"),
            1);  // as the other refusals of a plan
  EXPECT_FALSE(fs::exists(dir_ / "never" / "runs"));
  EXPECT_NE(err("bad").find("--crowd-teams " + (dir_ / "nowhere").string() + ": no such folder"), std::string::npos)
      << err("bad");
}

}  // namespace
}  // namespace railsan::test
