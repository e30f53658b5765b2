// `railsan train`, `railsan eval` and `railsan team`: DQN teams over the real server and agent
// processes. A team folder holds one checkpoint per robot (agent-<k>.ckpt), optionally their
// replay buffers, and team.json (preset, robots, station, seed, episodes played so far).
#include <chrono>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>

#include <fmt/chrono.h>
#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include "app/process.h"
#include "checkpoint/checkpoint.h"
#include "commands.h"
#include "learning_curve.h"
#include "launcher.h"
#include "runlog/rows.h"
#include "team_file.h"
#include "world_options.h"

namespace railsan::cli {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;

std::string describe(const std::vector<sim::RobotBody>& bodies) {
  if (bodies.empty()) return "the config's footprint, speed 1";
  std::string s;
  for (const auto& b : bodies) s += fmt::format("{}r{}/s{}", s.empty() ? "" : ", ", b.footprint_radius_cells, b.speed_cells);
  return s;
}

// The bodies a command plays with: the ones asked for (--footprints/--speeds), or the team's. A
// learner's network and checkpoint are for one body, so asking for others is refused.
std::vector<sim::RobotBody> team_bodies(const std::vector<sim::RobotBody>& asked, const std::optional<TeamFile>& team,
                                        const fs::path& dir, const sim::SimConfig& config) {
  if (!team) return asked;
  auto explicit_of = [&](std::vector<sim::RobotBody> b) {
    if (b.empty()) b.assign(static_cast<std::size_t>(team->robots), {config.cleaning.footprint_radius_cells, 1});
    return b;
  };
  if (!asked.empty() && explicit_of(asked) != explicit_of(team->bodies)) {
    throw std::invalid_argument(fmt::format("{} was trained with robots of {}; this command asks for {}", dir.string(),
                                            describe(team->bodies), describe(asked)));
  }
  return team->bodies;
}

// Finished episodes in a run folder (rows of episodes.csv; none when the server never made it). A
// row the server was killed in the middle of writing is not an episode finished.
int count_episodes(const std::string& run_dir) {
  const fs::path file = fs::path(run_dir) / "episodes.csv";
  std::error_code ec;
  if (!fs::exists(file, ec)) return 0;
  return static_cast<int>(runlog::read_episodes(file, runlog::LastLine::may_be_cut_off).rows.size());
}

std::string stamp() {
  return fmt::format("{:%Y%m%d-%H%M%S}", fmt::gmtime(std::chrono::system_clock::to_time_t(std::chrono::system_clock::now())));
}

// Options train and eval share.
struct LearnOptions {
  WorldOptions world;
  BodyOptions body;
  LaunchOptions launch;
  std::string team;
  std::string out;
  bool no_progress = false;

  void add_to(CLI::App& cmd, int default_episodes) {
    world.add_to(cmd);
    body.add_to(cmd);
    launch.server.episodes = default_episodes;
    launch.server.frame_every_steps = 0;
    cmd.add_option("--robots", launch.robots, "team size")->check(CLI::Range(1, 254))->capture_default_str();
    cmd.add_option("--team", team, "team folder (checkpoints); default runs/teams/<station>-<preset>-<robots>r");
    launch.agent.add_to(cmd, {"--dqn-preset"});
    launch.server.add_to(cmd, {"--episodes", "--seed"});
    cmd.add_option("--out", out, "run folder (default runs/<UTC time>-<command>-<robots>r)");
    launch.server.add_to(cmd, {"--force", "--frame-every"});
    launch.dds.add_to(cmd);
    add_dashboard_option(cmd, launch);
    launch.server.add_to(cmd, {"--action-timeout-ms"});
    launch.server.add_to(cmd, {"--ros2", "--ros-domain"});
    cmd.add_flag("--no-progress", no_progress, "no live progress bar");
  }

  // Fills what the launcher needs from the world options; returns the team folder.
  fs::path prepare(const char* command) {
    (void)world.config();  // validates the config before anything starts
    const auto map = world.map();
    if (static_cast<std::size_t>(launch.robots) > map->free_cells()) {
      throw std::invalid_argument(fmt::format("--robots {}: the map has only {} free cell{}", launch.robots, map->free_cells(),
                                              map->free_cells() == 1 ? "" : "s"));
    }
    launch.server.map_path = fs::absolute(world.map_path).string();
    launch.server.config_path = world.config_path.empty() ? "" : fs::absolute(world.config_path).string();
    launch.server.overrides = world.overrides;
    launch.agent.policy = "dqn";
    launch.log_level = app::log_level_name();
    const fs::path dir = team.empty() ? fs::path("runs") / "teams" / fmt::format("{}-{}-{}r", fs::path(world.map_path).stem().string(),
                                                                         launch.agent.dqn_preset, launch.robots)
                                      : fs::path(team);
    launch.server.out = out.empty() ? fmt::format("runs/{}-{}-{}r", stamp(), command, launch.robots) : out;
    refuse_existing_run(launch.server.out, launch.server.force);
    return fs::absolute(dir);
  }
};

// One line on what the episodes of a run folder achieved.
void report(const char* command, const std::string& run_dir) {
  try {
    std::ifstream in(fs::path(run_dir) / "summary.json");
    const json s = json::parse(in);
    const json& a = s.at("aggregate");
    const json& steps = a.at("steps");
    // The 95% confidence interval of the mean (summary.json's ci95), when there are two episodes or more.
    const std::string interval =
        steps.at("ci95").is_number()
            ? fmt::format(" (95% CI of the mean {:.1f} – {:.1f})", steps.at("mean").get<double>() - steps.at("ci95").get<double>(),
                          steps.at("mean").get<double>() + steps.at("ci95").get<double>())
            : "";
    spdlog::info("{}: {} episode(s), {} reached the goal; steps {:.1f} ± {:.1f}{}, final clean fraction {:.3f}", command,
                 s.at("episodes_completed").get<int>(), a.at("reached_goal").get<int>(), steps.at("mean").get<double>(),
                 steps.at("std").get<double>(), interval, a.at("clean_fraction").at("mean").get<double>());
  } catch (const std::exception& e) {
    spdlog::warn("{}: no summary in {}: {}", command, run_dir, e.what());
  }
}

void write_learning_curve_of(const std::string& run_dir) {
  const fs::path png = fs::path(run_dir) / "learning_curve.png";
  try {
    write_learning_curve(run_dir, png.string());
    spdlog::info("learning curve: {}", png.string());
  } catch (const std::exception& e) {
    spdlog::warn("no learning curve: {}", e.what());
  }
}

}  // namespace

std::vector<sim::RobotBody> bodies_for_team(const fs::path& team_dir, const std::vector<sim::RobotBody>& asked,
                                            const sim::SimConfig& config) {
  return team_bodies(asked, read_team(team_dir), team_dir, config);
}

std::string preset_for_team(const fs::path& dir, const std::string& preset, bool asked, bool say) {
  const auto team = read_team(dir);
  if (!team || team->preset == preset || asked) return preset;
  if (say) {
    spdlog::info("{}: its robots are '{}' learners; playing them as such (--dqn-preset chooses otherwise)", dir.string(),
                 team->preset);
  }
  return team->preset;
}

// Checks that every robot of a team has a readable checkpoint of the right preset.
void require_checkpoints(const fs::path& dir, int robots, const std::string& preset) {
  for (int k = 0; k < robots; ++k) {
    const fs::path f = checkpoint::agent_checkpoint(dir, static_cast<std::uint32_t>(k));
    const checkpoint::Info info = checkpoint::inspect(f);  // throws a CheckpointError naming the file
    if (info.preset != preset) {
      throw std::invalid_argument(fmt::format("{} holds a '{}' learner; --dqn-preset is {}", f.string(), info.preset, preset));
    }
  }
}

void add_train_command(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "train", "train a DQN team over the real server and agent processes; resumes a team folder (and its --seed, unless given)");
  auto o = std::make_shared<LearnOptions>();
  o->launch.robots = 4;
  o->add_to(*cmd, 100);
  o->launch.agent.add_to(*cmd, {"--checkpoint-every", "--save-replay"});
  auto* seed_opt = cmd->get_option("--seed");
  cmd->callback([=] {
    const fs::path dir = o->prepare("train");
    const std::string station = fs::path(o->world.map_path).stem().string();
    const sim::SimConfig config = o->world.config();
    const std::vector<sim::RobotBody> asked = o->body.bodies(o->launch.robots, config);
    TeamFile team{o->launch.agent.dqn_preset, o->launch.robots, station, o->launch.server.seed, 0, asked};
    if (auto existing = read_team(dir)) {
      if (existing->robots != o->launch.robots || existing->preset != o->launch.agent.dqn_preset) {
        throw std::invalid_argument(fmt::format("{} is a team of {} '{}' robot(s); this command asks for {} '{}'", dir.string(),
                                                existing->robots, existing->preset, o->launch.robots,
                                                o->launch.agent.dqn_preset));
      }
      require_checkpoints(dir, existing->robots, existing->preset);
      (void)team_bodies(asked, existing, dir, config);
      team = *existing;
      if (seed_opt->count() > 0) team.seed = o->launch.server.seed;
      spdlog::info("train: resuming {} after {} episode(s)", dir.string(), team.episodes);
    } else {
      spdlog::info("train: a new team of {} robot(s) in {}", o->launch.robots, dir.string());
    }
    fs::create_directories(dir);
    o->launch.bodies = team.bodies;
    o->launch.server.seed = team.seed;
    o->launch.server.first_episode = team.episodes + 1;
    o->launch.agent.load_dir = dir.string();
    o->launch.agent.save_dir = dir.string();
    const int before = team.episodes;
    try {
      run_distributed(o->launch, !o->no_progress);
    } catch (const Exit&) {
      // Interrupted or failed: the agents saved what they learnt; count the episodes that finished.
      // A run folder that cannot be read back is said, and the exit status stays the run's.
      try {
        team.episodes = before + count_episodes(o->launch.server.out);
        write_team(dir, team);
        write_learning_curve_of(o->launch.server.out);
      } catch (const std::exception& err) {
        spdlog::error("train: {} keeps {} episode(s) of training: {}", (dir / "team.json").string(), team.episodes, err.what());
      }
      throw;
    }
    team.episodes = before + count_episodes(o->launch.server.out);
    write_team(dir, team);
    write_learning_curve_of(o->launch.server.out);
    report("train", o->launch.server.out);
    spdlog::info("train: {} now has {} episode(s) of training", dir.string(), team.episodes);
  });
}

void add_eval_command(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "eval", "evaluate a trained team (greedy, no learning) over the real processes, on held-out seeds by default");
  auto o = std::make_shared<LearnOptions>();
  o->launch.robots = 4;
  o->launch.server.seed = 1'000'003;  // held-out seeds by default: not the training run's
  o->add_to(*cmd, 20);
  cmd->callback([=] {
    const fs::path dir = o->prepare("eval");
    o->launch.agent.dqn_preset =
        preset_for_team(dir, o->launch.agent.dqn_preset, cmd->get_option("--dqn-preset")->count() > 0, true);
    require_checkpoints(dir, o->launch.robots, o->launch.agent.dqn_preset);
    o->launch.bodies = team_bodies(o->body.bodies(o->launch.robots, o->world.config()), read_team(dir), dir, o->world.config());
    o->launch.agent.load_dir = dir.string();
    o->launch.agent.eval = true;
    run_distributed(o->launch, !o->no_progress);
    write_learning_curve_of(o->launch.server.out);
    report("eval", o->launch.server.out);
  });
}

void add_team_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("team", "describe a team folder, or export it without the training state (to ship it)");
  auto dir = std::make_shared<std::string>();
  auto export_to = std::make_shared<std::string>();
  cmd->add_option("dir", *dir, "team folder")->required();
  cmd->add_option("--export", *export_to, "write a weights-only copy of the team here (a quarter of the size)");
  cmd->callback([=] {
    const auto team = read_team(*dir);
    if (!team) throw std::invalid_argument(fmt::format("{}: no team.json; not a team folder", *dir));
    std::printf("%s: %d '%s' robot(s) trained on %s, %d episode(s), seed %llu\n", dir->c_str(), team->robots,
                team->preset.c_str(), team->station.c_str(), team->episodes, static_cast<unsigned long long>(team->seed));
    std::printf("  bodies (footprint radius r, speed s): %s\n", describe(team->bodies).c_str());
    for (int k = 0; k < team->robots; ++k) {
      const fs::path f = checkpoint::agent_checkpoint(*dir, static_cast<std::uint32_t>(k));
      const checkpoint::Info i = checkpoint::inspect(f);
      std::printf("  %s: %s, %zu parameters, %ld transitions, %ld training steps, %llu episodes, %s, %s\n",
                  f.filename().c_str(), i.weights_only ? "weights only" : "full", i.parameters, i.env_steps,
                  i.train_steps, static_cast<unsigned long long>(i.provenance.episodes), i.provenance.created_at.c_str(),
                  i.architecture.c_str());
    }
    if (export_to->empty()) return;
    fs::create_directories(*export_to);
    for (int k = 0; k < team->robots; ++k) {
      checkpoint::export_weights_only(checkpoint::agent_checkpoint(*dir, static_cast<std::uint32_t>(k)),
                                      checkpoint::agent_checkpoint(*export_to, static_cast<std::uint32_t>(k)));
    }
    write_team(*export_to, *team);
    spdlog::info("team: exported {} weights-only checkpoint(s) to {}", team->robots, *export_to);
  });
}

}  // namespace railsan::cli
