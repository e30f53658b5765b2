#pragma once
// The run folder: a stable interface that scripts rely on (docs/run-folder.md).
//   episodes.csv  one row per episode
//   steps.csv     one row per step and agent
//   timeline.csv  one row per step: the map as a whole (also for a team of 0)
//   frames/       PNG pictures of the heatmap
//   summary.json  the configuration and the aggregate figures
//   telemetry.csv one row per agent and episode of a learning run (TelemetryFile)
// Rows reach the disk at the end of every episode, so an interrupted run keeps what it finished.
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>

#include <nlohmann/json.hpp>

#include "runlog/rows.h"

namespace railsan::runlog {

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

// telemetry.csv: one row per agent and finished episode, each on the disk as soon as it is added.
class TelemetryFile {
 public:
  // Creates the file with its header, or with `append` goes on with the rows it holds (a resumed
  // run). ok() says whether it could be opened.
  TelemetryFile(const std::filesystem::path& file, bool append);
  bool ok() const { return static_cast<bool>(out_); }
  void add(const TelemetryRow& row);

 private:
  std::ofstream out_;
};

}  // namespace railsan::runlog
