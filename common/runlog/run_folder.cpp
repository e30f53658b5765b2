#include "runlog/run_folder.h"

#include <utility>

#include <fmt/format.h>

namespace railsan::runlog {
namespace fs = std::filesystem;

namespace {
const char* const kRunFiles[] = {"episodes.csv", "steps.csv",  "timeline.csv",    "summary.json",
                                 "frames",       "telemetry.csv", "server-state.bin"};

std::ofstream open_with_header(const fs::path& path, const std::string& header) {
  std::ofstream out(path, std::ios::trunc);
  if (!out) throw RunFolderError(fmt::format("{}: cannot create file", path.string()));
  out << header << '\n' << std::flush;  // a run that dies before its first episode still has headers
  return out;
}
}  // namespace

void refuse_existing_run(const fs::path& dir) {
  for (const char* name : kRunFiles) {
    std::error_code ec;
    if (fs::exists(dir / name, ec)) {
      throw RunFolderError(fmt::format("{}: already holds a run ({}); choose another --out or pass --force",
                                       dir.string(), name));
    }
  }
}

RunFolder::RunFolder(fs::path dir, bool overwrite) : dir_(std::move(dir)) {
  std::error_code ec;
  if (fs::exists(dir_, ec) && !fs::is_directory(dir_, ec)) {
    throw RunFolderError(fmt::format("{}: exists and is not a folder", dir_.string()));
  }
  if (!overwrite) refuse_existing_run(dir_);
  for (const char* name : kRunFiles) {
    if (!fs::exists(dir_ / name, ec)) continue;
    fs::remove_all(dir_ / name, ec);
    if (ec) throw RunFolderError(fmt::format("{}: cannot remove ({})", (dir_ / name).string(), ec.message()));
  }
  fs::create_directories(dir_ / "frames", ec);
  if (ec) throw RunFolderError(fmt::format("{}: cannot create folder ({})", dir_.string(), ec.message()));
  episodes_ = open_with_header(dir_ / "episodes.csv", kEpisodesHeader);
  steps_ = open_with_header(dir_ / "steps.csv", kStepsHeader);
  timeline_ = open_with_header(dir_ / "timeline.csv", kTimelineHeader);
}

RunFolder::RunFolder(fs::path dir, const CsvSizes& at) : dir_(std::move(dir)) {
  const std::pair<const char*, std::uint64_t> files[] = {
      {"episodes.csv", at.episodes}, {"steps.csv", at.steps}, {"timeline.csv", at.timeline}};
  for (const auto& [name, size] : files) {
    const fs::path path = dir_ / name;
    std::error_code ec;
    const std::uintmax_t now = fs::file_size(path, ec);
    if (ec) throw RunFolderError(fmt::format("{}: cannot resume the run: {}", path.string(), ec.message()));
    if (now < size) {
      throw RunFolderError(fmt::format("{}: cannot resume the run: {} bytes, shorter than the {} the saved state "
                                       "recorded", path.string(), now, size));
    }
    fs::resize_file(path, size, ec);
    if (ec) throw RunFolderError(fmt::format("{}: cannot resume the run: {}", path.string(), ec.message()));
  }
  std::error_code ec;
  fs::create_directories(dir_ / "frames", ec);
  auto reopen = [&](const char* name) {
    std::ofstream out(dir_ / name, std::ios::app);
    if (!out) throw RunFolderError(fmt::format("{}: cannot open to resume the run", (dir_ / name).string()));
    return out;
  };
  episodes_ = reopen("episodes.csv");
  steps_ = reopen("steps.csv");
  timeline_ = reopen("timeline.csv");
}

CsvSizes RunFolder::flush() {
  episodes_.flush();
  steps_.flush();
  timeline_.flush();
  if (!episodes_ || !steps_ || !timeline_) throw RunFolderError(fmt::format("{}: writing the CSV files failed (disk full?)", dir_.string()));
  auto size = [&](const char* name) {
    std::error_code ec;
    const std::uintmax_t n = fs::file_size(dir_ / name, ec);
    if (ec) throw RunFolderError(fmt::format("{}: {}", (dir_ / name).string(), ec.message()));
    return static_cast<std::uint64_t>(n);
  };
  return {size("episodes.csv"), size("steps.csv"), size("timeline.csv")};
}

void RunFolder::add_step(const StepRow& row) { steps_ << to_csv(row) << '\n'; }

void RunFolder::add_timeline(const TimelineRow& row) { timeline_ << to_csv(row) << '\n'; }

void RunFolder::add_episode(const EpisodeRow& row) {
  episodes_ << to_csv(row) << '\n';
  episodes_.flush();
  steps_.flush();
  timeline_.flush();
  if (!episodes_ || !steps_ || !timeline_) throw RunFolderError(fmt::format("{}: writing the CSV files failed (disk full?)", dir_.string()));
}

fs::path RunFolder::frame_path(int episode, int step) const {
  return dir_ / "frames" / fmt::format("ep{:04d}_step{:04d}.png", episode, step);
}

void RunFolder::write_summary(const nlohmann::json& summary) const {
  const fs::path tmp = dir_ / "summary.json.tmp";
  bool written = false;
  {
    std::ofstream out(tmp, std::ios::trunc);
    out << summary.dump(2) << '\n' << std::flush;
    written = static_cast<bool>(out);
  }
  std::error_code ec;
  if (!written) {
    fs::remove(tmp, ec);
    throw RunFolderError(fmt::format("{}: cannot write", tmp.string()));
  }
  fs::rename(tmp, dir_ / "summary.json", ec);
  if (ec) throw RunFolderError(fmt::format("{}: cannot write ({})", (dir_ / "summary.json").string(), ec.message()));
}

TelemetryFile::TelemetryFile(const fs::path& file, bool append)
    : out_(file, append ? std::ios::app : std::ios::trunc) {
  if (!append) out_ << kTelemetryHeader << '\n';
}

void TelemetryFile::add(const TelemetryRow& row) { out_ << to_csv(row) << '\n' << std::flush; }

}  // namespace railsan::runlog
