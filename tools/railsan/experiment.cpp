// `railsan experiment case1|case2|figure2`: the paper's two case studies and its Figure 2, run over
// the real server and agent processes. Every policy plays the same seeded episodes; each (policy,
// team size, crowd) is one run folder under <out>/runs/, and the experiment folder gathers them:
// episodes.csv, summary.md, PNG plots and experiment.json (the exact plan and configuration).
// Interrupted, it resumes: finished run folders are kept, an unfinished one is played again.
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include "app/process.h"
#include "commands.h"
#include "config/config_io.h"
#include "experiment.h"
#include "launcher.h"
#include "world_options.h"

namespace railsan::cli {
namespace experiment {
namespace {

// Refuses to mix two different experiments in one folder (the resumed one must be the same).
void check_or_write_plan(const fs::path& out, const Plan& plan, const std::string& config_yaml) {
  const fs::path file = out / "experiment.json";
  json j = plan.to_json();
  j["config_yaml"] = config_yaml;
  std::error_code ec;
  if (fs::exists(file, ec)) {
    json old;
    try {
      std::ifstream in(file);
      old = json::parse(in);
    } catch (const std::exception& e) {
      throw std::runtime_error(fmt::format("{}: not an experiment file ({}); choose another --out", file.string(), e.what()));
    }
    for (const auto& [key, value] : j.items()) {
      // A setting added to the format since that folder was made is the same plan at its default.
      if (!old.contains(key) && value.is_array() && value.empty()) continue;
      if (!old.contains(key) || old[key] != value) {
        throw std::runtime_error(fmt::format(
            "{} holds another experiment ({} was {}, is now {}); choose another --out to keep both", out.string(), key,
            old.contains(key) ? old[key].dump() : "missing", value.dump()));
      }
    }
    return;
  }
  fs::create_directories(out);
  const fs::path tmp = file.string() + ".tmp";
  std::ofstream(tmp) << j.dump(2) << "\n";
  fs::rename(tmp, file);
}

// A run folder that holds all the episodes asked for, uninterrupted.
bool cell_finished(const fs::path& dir, int episodes) {
  try {
    std::ifstream in(dir / "summary.json");
    if (!in) return false;
    const json s = json::parse(in);
    return s.at("episodes_completed").get<int>() == episodes && !s.at("interrupted").get<bool>();
  } catch (const std::exception&) {
    return false;  // unreadable: played again
  }
}

// Everything `railsan experiment` is told.
struct ExperimentCommand {
  WorldOptions world;
  BodyOptions body;
  Plan plan;
  std::string out;
  bool no_progress = false;
  DdsOptions dds;
  server::ServerOptions server;  // the options every cell's server shares with the experiment (--seed)

  void add_to(CLI::App& cmd) {
    world.add_to(cmd);
    body.add_to(cmd);
    cmd.add_option("kind", plan.kind, "case1, case2 or figure2")
        ->required()
        ->check(CLI::IsMember({"case1", "case2", "figure2"}));
    cmd.add_option("--episodes", plan.episodes, "episodes per policy and team (default: case1 20, case2 5, figure2 1)")
        ->check(CLI::Range(1, 100'000));
    cmd.add_option("--robots", plan.robots, "team sizes (default: case1/case2 2,4,6,8; figure2 0,2,4,6,8)")
        ->delimiter(',')->check(CLI::Range(0, 254));
    cmd.add_option("--policies", plan.policies,
                   "policies (default: dqn,planner,sweep,greedy,random; figure2: dqn; also: lookahead)")->delimiter(',')
        ->check(CLI::IsMember({"dqn", "planner", "sweep", "greedy", "random", "lookahead"}));
    cmd.add_option("--clusters", plan.clusters,
                   "case2/figure2: moving cluster counts (default: case2 100,400,700; figure2 700)")
        ->delimiter(',')->check(CLI::Range(1, 1'000'000));
    cmd.add_option("--steps", plan.steps, "figure2: steps before the picture")->check(CLI::Range(1, 100'000))->capture_default_str();
    server.seed = kHeldOutSeed;  // training never uses it
    server.add_to(cmd, {"--seed"});
    cmd.add_option("--teams", plan.teams_dir, "dqn: folder with the trained teams <station>-fast-<N>r (default: the shipped teams/)");
    cmd.add_option("--crowd-teams", plan.crowd_teams_dir,
                   "dqn, case2/figure2: teams trained under moving crowds, played where this folder has one for the team "
                   "size (default: the shipped teams/crowd/ when --teams is not given; 'none': only --teams)");
    cmd.add_option("--out", out, "experiment folder (default results/<kind>; the same command again resumes it)");
    dds.add_to(cmd);
    cmd.add_flag("--no-progress", no_progress, "no live progress bar");
  }

  // The plan asked for, with each kind's defaults where nothing was asked, and absolute paths.
  Plan settled_plan() const {
    Plan p = plan;
    p.seed = server.seed;
    const bool fig = p.kind == "figure2";
    if (p.episodes == 0) p.episodes = p.kind == "case1" ? 20 : p.kind == "case2" ? 5 : 1;
    if (p.robots.empty()) p.robots = fig ? std::vector<int>{0, 2, 4, 6, 8} : std::vector<int>{2, 4, 6, 8};
    if (p.policies.empty()) {
      p.policies = fig ? std::vector<std::string>{"dqn"} : std::vector<std::string>{"dqn", "planner", "sweep", "greedy", "random"};
    }
    if (p.kind == "case1") {
      if (!p.clusters.empty()) throw std::invalid_argument("--clusters is for case2 and figure2 (case 1's clusters are static)");
      p.clusters = {0};
    } else if (p.clusters.empty()) {
      p.clusters = fig ? std::vector<int>{700} : std::vector<int>{100, 400, 700};
    }
    if (fig && p.episodes != 1) throw std::invalid_argument("figure2 is one episode per team (--episodes 1)");
    p.map_path = fs::absolute(world.map_path).string();
    p.config_path = world.config_path.empty() ? "" : fs::absolute(world.config_path).string();
    p.overrides = world.overrides;
    p.footprints = body.footprints;
    p.speeds = body.speeds;
    const bool default_teams = p.teams_dir.empty();
    p.teams_dir = fs::absolute(default_teams ? fs::path(data_dir()) / "teams" : fs::path(p.teams_dir)).string();
    if (p.crowd_teams_dir == "none" || p.kind == "case1") {
      p.crowd_teams_dir.clear();
    } else if (p.crowd_teams_dir.empty()) {
      if (default_teams) p.crowd_teams_dir = (fs::path(p.teams_dir) / "crowd").string();
    } else {
      std::error_code ec;
      if (!fs::is_directory(p.crowd_teams_dir, ec)) {
        throw std::invalid_argument(fmt::format("--crowd-teams {}: no such folder", p.crowd_teams_dir));
      }
      p.crowd_teams_dir = fs::absolute(p.crowd_teams_dir).string();
    }
    return p;
  }

  // What every cell is played with, checked before the first process starts: the configs (one
  // per crowd, as YAML), the map, the teams and each cell's bodies.
  struct Checked {
    std::map<std::string, std::string> config_yaml;             // per crowd
    std::map<std::string, std::vector<sim::RobotBody>> bodies;  // per cell
    int max_steps = 0;
  };
  Checked check_cells(const Plan& p, const std::vector<Cell>& cells) const {
    const auto map = world.map();
    Checked checked;
    for (const Cell& c : cells) {
      WorldOptions w = world;
      w.overrides = p.overrides_for(c);
      const sim::SimConfig config = w.config();
      checked.max_steps = std::max(checked.max_steps, config.episode.max_steps);
      checked.config_yaml.try_emplace(std::to_string(c.clusters), config::to_yaml(config));
      if (static_cast<std::size_t>(c.robots) > map->free_cells()) {
        throw std::invalid_argument(fmt::format("{} robots do not fit on the map's {} free cell{}", c.robots, map->free_cells(),
                                                map->free_cells() == 1 ? "" : "s"));
      }
      auto& bodies = checked.bodies[c.name()];
      bodies = body.bodies(c.robots, config);
      if (c.policy == "dqn") {
        require_checkpoints(p.team_of(c), c.robots, preset_for_team(p.team_of(c), "fast", false, false));
        bodies = bodies_for_team(p.team_of(c), bodies, config);
      }
    }
    return checked;
  }

  // One cell over the real processes, into its run folder.
  void play(const Plan& p, const Cell& c, const std::vector<sim::RobotBody>& bodies, const fs::path& run) const {
    LaunchOptions l;
    l.server.map_path = p.map_path;
    l.server.config_path = p.config_path;
    l.server.overrides = p.overrides_for(c);
    l.robots = c.robots;
    l.bodies = bodies;
    l.agent.policy = c.robots == 0 ? "greedy" : c.policy;
    if (c.policy == "dqn") {
      l.agent.load_dir = fs::absolute(p.team_of(c)).string();
      l.agent.dqn_preset = preset_for_team(p.team_of(c), "fast", false, false);
      l.agent.eval = true;  // greedy, no learning: the shipped team is only read
    }
    l.server.episodes = p.episodes;
    l.server.seed = p.seed;
    l.server.out = run.string();
    l.server.force = true;  // an unfinished earlier attempt is played again
    l.server.frame_every_steps = p.kind == "figure2" ? p.steps : 0;
    l.dds = dds;
    l.log_level = app::log_level_name();
    try {
      run_distributed(l, !no_progress);
    } catch (const Exit& e) {
      if (e.code == 130) spdlog::warn("experiment: interrupted; the same command resumes it");
      else spdlog::error("experiment: {} failed (its run folder has the logs); the same command retries it", c.name());
      throw;
    }
  }

  void execute() const {
    const Plan p = settled_plan();
    const fs::path dir = out.empty() ? fs::path("results") / p.kind : fs::path(out);
    const std::vector<Cell> cells = p.cells();
    const Checked checked = check_cells(p, cells);
    std::string yaml;
    for (const auto& [k, y] : checked.config_yaml) yaml += (p.kind == "case1" ? "" : "# clusters " + k + "\n") + y;
    check_or_write_plan(dir, p, yaml);
    std::ofstream(dir / "config.yaml") << yaml;

    spdlog::info("experiment {}: {} run(s) of {} episode(s), seed {} -> {}", p.kind, cells.size(), p.episodes, p.seed,
                 dir.string());
    std::vector<CellResult> results;
    for (std::size_t i = 0; i < cells.size(); ++i) {
      const Cell& c = cells[i];
      const fs::path run = dir / "runs" / c.name();
      if (cell_finished(run, p.episodes)) {
        spdlog::info("experiment: [{}/{}] {}: finished earlier, kept", i + 1, cells.size(), c.name());
      } else {
        spdlog::info("experiment: [{}/{}] {}: {} robot(s), policy {}{}", i + 1, cells.size(), c.name(), c.robots, c.policy,
                     c.clusters ? fmt::format(", {} moving clusters", c.clusters) : "");
        play(p, c, checked.bodies.at(c.name()), run);
      }
      try {
        results.push_back(read_cell(run, c, checked.max_steps));
      } catch (const std::exception& e) {
        throw std::runtime_error(fmt::format("{}: its results cannot be read ({}); remove that folder and run the same "
                                             "command again to play it again",
                                             run.string(), e.what()));
      }
    }
    write_results(dir, p, results, checked.max_steps);
    std::ifstream summary(dir / "summary.md");
    std::string line;
    while (std::getline(summary, line))
      if (line.rfind("|", 0) == 0) std::printf("%s\n", line.c_str());
    spdlog::info("experiment {}: done; {}", p.kind, (dir / "summary.md").string());
  }
};

}  // namespace
}  // namespace experiment

void add_experiment_command(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "experiment",
      "the paper's case studies over the real processes, every baseline on the same seeds: case1 (scaling with "
      "robots), case2 (moving crowds), figure2 (team sizes side by side); resumable");
  auto command = std::make_shared<experiment::ExperimentCommand>();
  command->add_to(*cmd);
  cmd->callback([command] { command->execute(); });
}

}  // namespace railsan::cli
