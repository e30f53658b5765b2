#include "runlog/rows.h"

namespace railsan::runlog {

std::string to_csv(const EpisodeRow& row) { return format_row(kEpisodeColumns, row); }
std::string to_csv(const StepRow& row) { return format_row(kStepColumns, row); }
std::string to_csv(const TimelineRow& row) { return format_row(kTimelineColumns, row); }
std::string to_csv(const TelemetryRow& row) { return format_row(kTelemetryColumns, row); }

CsvRead<EpisodeRow> read_episodes(const std::filesystem::path& file, LastLine last) {
  return read_table(file, kEpisodeColumns, last);
}
CsvRead<TimelineRow> read_timeline(const std::filesystem::path& file, LastLine last) {
  return read_table(file, kTimelineColumns, last);
}
CsvRead<TelemetryRow> read_telemetry(const std::filesystem::path& file, LastLine last) {
  return read_table(file, kTelemetryColumns, last);
}

}  // namespace railsan::runlog
