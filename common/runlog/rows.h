#pragma once
// The rows of a run folder's CSV files (docs/run-folder.md) and their columns, each declared once:
// the header, the writer and the reader of a file all use its column list.
#include <array>
#include <cstdint>
#include <filesystem>
#include <string>

#include "runlog/csv_table.h"

namespace railsan::runlog {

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

// What an agent reported at the end of an episode (telemetry.csv; the server writes it). A value
// that is not finite (no loss before the first training step) is an empty field.
struct TelemetryRow {
  std::uint32_t episode = 0;
  std::uint32_t agent_id = 0;
  std::uint32_t steps = 0;
  double episode_return = 0.0;
  double epsilon = 0.0;
  double loss = 0.0;
  double mean_q = 0.0;
  std::uint64_t env_steps = 0;
  std::uint64_t train_steps = 0;
};

inline constexpr std::array<Column<EpisodeRow>, 9> kEpisodeColumns{{
    {"episode", &EpisodeRow::episode},
    {"seed", &EpisodeRow::seed},
    {"robots", &EpisodeRow::robots},
    {"policy", &EpisodeRow::policy},
    {"steps", &EpisodeRow::steps},
    {"reached_goal", &EpisodeRow::reached_goal},
    {"clean_fraction", &EpisodeRow::clean_fraction},
    {"priority_left", &EpisodeRow::priority_left},
    {"total_reward", &EpisodeRow::total_reward},
}};

inline constexpr std::array<Column<StepRow>, 12> kStepColumns{{
    {"episode", &StepRow::episode},
    {"step", &StepRow::step},
    {"agent", &StepRow::agent},
    {"action", &StepRow::action},
    {"row", &StepRow::row},
    {"col", &StepRow::col},
    {"moved", &StepRow::moved},
    {"cp", &StepRow::cp},
    {"reward", &StepRow::reward},
    {"clean_fraction", &StepRow::clean_fraction},
    {"priority_left", &StepRow::priority_left},
    {"acted", &StepRow::acted},
}};

inline constexpr std::array<Column<TimelineRow>, 6> kTimelineColumns{{
    {"episode", &TimelineRow::episode},
    {"step", &TimelineRow::step},
    {"clean_fraction", &TimelineRow::clean_fraction},
    {"priority_left", &TimelineRow::priority_left},
    {"team_reward", &TimelineRow::team_reward},
    {"clusters_present", &TimelineRow::clusters_present},
}};

inline constexpr std::array<Column<TelemetryRow>, 9> kTelemetryColumns{{
    {"episode", &TelemetryRow::episode},
    {"agent_id", &TelemetryRow::agent_id},
    {"steps", &TelemetryRow::steps},
    {"episode_return", &TelemetryRow::episode_return, Decimals::significant9},
    {"epsilon", &TelemetryRow::epsilon, Decimals::significant9},
    {"loss", &TelemetryRow::loss, Decimals::significant9},
    {"mean_q", &TelemetryRow::mean_q, Decimals::significant9},
    {"env_steps", &TelemetryRow::env_steps},
    {"train_steps", &TelemetryRow::train_steps},
}};

inline const std::string kEpisodesHeader = header_of(kEpisodeColumns);
inline const std::string kStepsHeader = header_of(kStepColumns);
inline const std::string kTimelineHeader = header_of(kTimelineColumns);
inline const std::string kTelemetryHeader = header_of(kTelemetryColumns);

std::string to_csv(const EpisodeRow& row);
std::string to_csv(const StepRow& row);
std::string to_csv(const TimelineRow& row);
std::string to_csv(const TelemetryRow& row);

// The readers of the files above; each throws RunFolderError naming the file, line and column
// (read_table). A run that was killed may have left its last row half written: `last` says
// whether that row is left out (CsvRead::dropped_line) or refused.
CsvRead<EpisodeRow> read_episodes(const std::filesystem::path& file, LastLine last = LastLine::must_be_complete);
CsvRead<TimelineRow> read_timeline(const std::filesystem::path& file, LastLine last = LastLine::must_be_complete);
CsvRead<TelemetryRow> read_telemetry(const std::filesystem::path& file, LastLine last = LastLine::must_be_complete);

}  // namespace railsan::runlog
