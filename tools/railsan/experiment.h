#pragma once
// `railsan experiment`'s pieces: the plan (which runs make up a case study) and, in
// experiment_results.cpp, what is read back from the finished runs and written as its tables and
// plots.
#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <map>
#include <set>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

namespace railsan::cli::experiment {
namespace fs = std::filesystem;
using json = nlohmann::json;

constexpr std::uint64_t kHeldOutSeed = 1000003;  // training never uses it (as in `railsan eval`)
constexpr int kEarlyStep = 90;  // the "priority left after 90 steps", Figure 2's moment

// One run of the experiment: a policy, a team size and a crowd.
struct Cell {
  std::string policy;
  int robots = 0;
  int clusters = 0;  // 0: case 1's static clusters (each free cell with p = clusters.probability)
  std::string name() const {
    return clusters > 0 ? fmt::format("{}-{}r-{}c", policy, robots, clusters) : fmt::format("{}-{}r", policy, robots);
  }
};

struct Plan {
  std::string kind;
  int episodes = 0;
  std::uint64_t seed = kHeldOutSeed;
  std::vector<int> robots;
  std::vector<std::string> policies;
  std::vector<int> clusters;  // case 2 and Figure 2: moving clusters; case 1: {0}
  int steps = kEarlyStep;     // figure2: when the picture is taken
  std::string map_path;
  std::string config_path;
  std::vector<std::string> overrides;  // the user's --set, after the experiment's own
  std::string teams_dir;               // where the trained teams <station>-fast-<N>r are
  // Moving crowds (case 2, Figure 2): teams trained under them, taken before teams_dir's where
  // this folder has one for the station and team size (default teams/crowd; empty: none).
  std::string crowd_teams_dir;
  std::vector<int> footprints, speeds;  // heterogeneous teams (BodyOptions); empty: the paper's robots

  std::vector<Cell> cells() const {
    std::vector<Cell> out;
    for (int c : clusters)
      for (int n : robots)
        for (const auto& p : policies) out.push_back({n == 0 ? "none" : p, n, c});
    // A team of 0 is the same run for every policy: keep one.
    std::vector<Cell> unique;
    std::set<std::string> seen;
    for (const Cell& c : out)
      if (seen.insert(c.name()).second) unique.push_back(c);
    return unique;
  }

  // The case's own settings, then the user's.
  std::vector<std::string> overrides_for(const Cell& c) const {
    std::vector<std::string> o;
    if (c.clusters > 0) {
      o.push_back("crowd.moving=true");
      o.push_back(fmt::format("clusters.count={}", c.clusters));
    }
    if (kind == "figure2") {
      o.push_back(fmt::format("episode.max_steps={}", steps));
      o.push_back("episode.goal_clean_fraction=1");  // the picture is taken at `steps`, whatever the state
    }
    o.insert(o.end(), overrides.begin(), overrides.end());
    return o;
  }

  fs::path team_of(const Cell& c) const {
    const std::string name = fmt::format("{}-fast-{}r", fs::path(map_path).stem().string(), c.robots);
    if (c.clusters > 0 && !crowd_teams_dir.empty()) {
      const fs::path crowd = fs::path(crowd_teams_dir) / name;
      std::error_code ec;
      if (fs::exists(crowd / "team.json", ec)) return crowd;
    }
    return fs::path(teams_dir) / name;
  }

  // The team folder each dqn cell plays, in cell order, once each.
  std::vector<std::string> dqn_teams() const {
    std::vector<std::string> out;
    for (const Cell& c : cells()) {
      if (c.policy != "dqn") continue;
      const std::string t = team_of(c).string();
      if (std::find(out.begin(), out.end(), t) == out.end()) out.push_back(t);
    }
    return out;
  }

  json to_json() const {
    json cells_json = json::array();
    for (const Cell& c : cells()) cells_json.push_back(c.name());
    return {{"railsan_experiment_format", 1}, {"kind", kind},       {"episodes", episodes},
            {"seed", seed},                   {"robots", robots},   {"policies", policies},
            {"clusters", clusters},           {"steps", steps},     {"map", map_path},
            {"config", config_path},          {"set", overrides},   {"teams", teams_dir},
            {"footprints", footprints},       {"speeds", speeds},   {"cells", cells_json},
            {"dqn_teams", dqn_teams()}};
  }
};

// What the experiment keeps of a cell: its episodes and the mean curves over time.
struct EpisodeResult {
  int episode = 0;
  std::uint64_t seed = 0;
  int steps = 0;
  bool reached = false;
  double clean_fraction = 0, priority_left = 0, total_reward = 0;
  double clean_at_early = 0, priority_at_early = 0;  // at step kEarlyStep (or the last step, if earlier)
  double mean_clean = 0;                             // clean fraction averaged over the steps 0..max_steps
};

struct CellResult {
  Cell cell;
  std::vector<EpisodeResult> episodes;
  std::vector<double> clean_curve, priority_curve;  // mean over episodes at steps 0..max_steps
};

// Reads a finished cell's episodes.csv and timeline.csv; throws naming the file, line and column.
CellResult read_cell(const fs::path& dir, const Cell& cell, int max_steps);

// The experiment folder's episodes.csv, and summary.md with the plots of its kind.
void write_results(const fs::path& dir, const Plan& plan, const std::vector<CellResult>& results, int max_steps);

}  // namespace railsan::cli::experiment
