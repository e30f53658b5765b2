#pragma once
// The run folder: a stable interface that scripts rely on (docs/run-folder.md).
//   episodes.csv  one row per episode
//   steps.csv     one row per step and agent
//   timeline.csv  one row per step: the map as a whole (also for a team of 0)
//   frames/       PNG pictures of the heatmap
//   summary.json  the configuration and the aggregate figures
// Rows reach the disk at the end of every episode, so an interrupted run keeps what it finished.
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>
#include <string_view>

#include <nlohmann/json.hpp>

namespace railsan::runlog {

class RunFolderError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct EpisodeRow {
  int episode = 0;
  std::uint64_t seed = 0;
  int robots = 0;
  std::string policy;
  int steps = 0;
  bool reached_goal = false;
  double clean_fraction = 0.0;
  double priority_left = 0.0;
  double total_reward = 0.0;
};

struct StepRow {
  int episode = 0;
  int step = 0;
  int agent = 0;
  int action = 0;  // index into N, NE, E, SE, S, SW, W, NW
  int row = 0;     // position after the move
  int col = 0;
  bool moved = false;
  double cp = 0.0;
  double reward = 0.0;
  double clean_fraction = 0.0;  // of the map after this step
  double priority_left = 0.0;
  bool acted = true;  // false: no action arrived (action is -1), the robot idled
};

struct TimelineRow {
  int episode = 0;
  int step = 0;  // 0 is the state before the first move
  double clean_fraction = 0.0;
  double priority_left = 0.0;
  double team_reward = 0.0;  // sum over agents of this step's reward
  int clusters_present = 0;
};

inline constexpr const char* kEpisodesHeader =
    "episode,seed,robots,policy,steps,reached_goal,clean_fraction,priority_left,total_reward";
inline constexpr const char* kStepsHeader =
    "episode,step,agent,action,row,col,moved,cp,reward,clean_fraction,priority_left,acted";

inline constexpr const char* kTimelineHeader =
    "episode,step,clean_fraction,priority_left,team_reward,clusters_present";

// One CSV field (RFC 4180): as it is, or in double quotes (inner quotes doubled) when it holds a
// comma, a quote, a line break or leading/trailing blanks. Every text field of a run file goes
// through here, so that no text can split or forge a row.
std::string csv_field(std::string_view text);
// The fields of one CSV line, quotes undone: the inverse of joining csv_field()s with commas.
// Throws RunFolderError on an unterminated quote.
std::vector<std::string> parse_csv_line(std::string_view line);

std::string to_csv(const EpisodeRow& row);
std::string to_csv(const TimelineRow& row);
std::string to_csv(const StepRow& row);

// How long each CSV file was at a consistent moment (a persisted server state): a resumed run cuts
// the files back to these sizes, so the rows written after that moment are neither lost (they are
// played again) nor doubled.
struct CsvSizes {
  std::uint64_t episodes = 0, steps = 0, timeline = 0;
};

// Throws RunFolderError naming the first run file (a CSV file, summary.json, frames/, the server's
// state) that `dir` already holds: the check RunFolder makes unless told to overwrite, for callers
// that must refuse before they start anything.
void refuse_existing_run(const std::filesystem::path& dir);

class RunFolder {
 public:
  // Creates the folder (and frames/). An existing folder that already holds run files is refused
  // unless `overwrite`, so no earlier result is lost by accident.
  RunFolder(std::filesystem::path dir, bool overwrite);
  // Reopens a run folder to go on with it: each CSV file is cut back to `at` and appended to.
  // Throws RunFolderError naming the file when one is missing or shorter than `at` (the folder is
  // not the one the sizes were taken from).
  RunFolder(std::filesystem::path dir, const CsvSizes& at);

  const std::filesystem::path& dir() const { return dir_; }
  void add_step(const StepRow& row);
  void add_timeline(const TimelineRow& row);
  void add_episode(const EpisodeRow& row);  // also flushes every CSV file
  // Flushes every CSV file and returns their sizes (for a persisted state).
  CsvSizes flush();
  std::filesystem::path frame_path(int episode, int step) const;
  // Written to a temporary file and renamed, so a reader never sees half a summary.
  void write_summary(const nlohmann::json& summary) const;

 private:
  std::filesystem::path dir_;
  std::ofstream episodes_;
  std::ofstream steps_;
  std::ofstream timeline_;
};

}  // namespace railsan::runlog
