#include "commands.h"
#include "app/process.h"
#include "launcher.h"
#include "world_options.h"

#include <unistd.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <sstream>

#include <fmt/chrono.h>
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "checkpoint/checkpoint.h"
#include "config/config_io.h"
#include "dqn/dqn_policy.h"
#include "mapio/map_loader.h"
#include "policy/policy.h"
#include "render/heatmap_image.h"
#include "runner/in_process.h"
#include "runner/summary.h"
#include "runlog/run_folder.h"
#include "sim/episode.h"
#include "sim/seeds.h"

namespace railsan::cli {
namespace fs = std::filesystem;

std::string data_dir() {
  if (const char* env = std::getenv("RAILSAN_DATA_DIR"); env && *env) return env;
  return RAILSAN_SOURCE_DATA_DIR;
}

std::string default_map_path() { return (fs::path(data_dir()) / "maps" / "termini" / "termini.yaml").string(); }

namespace {

std::string policy_help() {
  std::string names;
  for (const auto& n : runner::robot_policy_names()) names += (names.empty() ? "" : "|") + n;
  return names + " (dqn: each robot learns online with its own network)";
}

// A one-line live progress bar on a terminal; nothing otherwise (logs say what happened).
class ProgressBar {
 public:
  explicit ProgressBar(bool enabled) : enabled_(enabled && isatty(STDERR_FILENO)) {}
  ~ProgressBar() { finish(); }
  void update(const runner::Progress& p) {
    if (!enabled_) return;
    const auto now = std::chrono::steady_clock::now();
    if (now - last_ < std::chrono::milliseconds(50) && p.step != p.max_steps) return;
    last_ = now;
    const int width = 24;
    const int filled = static_cast<int>(p.clean_fraction * width);
    std::fprintf(stderr, "\r\033[Kepisode %d/%d [%s%s] step %3d/%d  clean %5.1f%%  reward %9.1f", p.episode,
                 p.episodes, std::string(static_cast<std::size_t>(filled), '#').c_str(),
                 std::string(static_cast<std::size_t>(width - filled), '.').c_str(), p.step, p.max_steps,
                 100.0 * p.clean_fraction, p.total_reward);
    drawn_ = true;
  }
  void finish() {
    if (drawn_) std::fprintf(stderr, "\n");
    drawn_ = false;
  }

 private:
  bool enabled_;
  bool drawn_ = false;
  std::chrono::steady_clock::time_point last_{};
};

std::string default_out_dir(const std::string& policy, int robots) {
  const auto now = std::chrono::system_clock::now();
  return fmt::format("runs/{:%Y%m%d-%H%M%S}-{}-{}r", fmt::gmtime(std::chrono::system_clock::to_time_t(now)), policy,
                     robots);
}

}  // namespace

// Checked before any process starts, so that nothing earlier is overwritten by accident.
void refuse_existing_run(const fs::path& dir, bool force) {
  if (!force) runlog::refuse_existing_run(dir);
}

void run_distributed(const LaunchOptions& l, bool progress) {
  ProgressBar bar(progress);
  const int status = launch_distributed(l, app::stop_requested(), [&](const LaunchProgress& p) {
    bar.update({p.episode, p.episodes, p.step, p.max_steps, p.clean_fraction, p.total_reward});
  });
  bar.finish();
  if (status == 0) spdlog::info("run: done; results in {}", l.server.out);
  if (status == 130) spdlog::warn("run: interrupted; finished episodes are in {}", l.server.out);
  if (status != 0) throw Exit{status == 130 ? 130 : 1};
}

namespace {

// Everything `railsan run` is told: the world and team, the runtime, and for the dds runtime what
// its processes run with.
struct RunCommand {
  WorldOptions world;
  BodyOptions body;
  runner::RunOptions run;
  LaunchOptions launch;
  std::string team, out, runtime = "dds", wifi_input = "simulate";
  bool no_progress = false;
  CLI::Option* preset_option_ = nullptr;  // --dqn-preset: whether the user chose a preset

  void add_to(CLI::App& cmd) {
    world.add_to(cmd);
    body.add_to(cmd);
    cmd.add_option("--robots", run.robots, "team size")->check(CLI::Range(0, 254))->capture_default_str();
    run.policy = "auto";
    auto policy_choices = runner::robot_policy_names();
    policy_choices.push_back("auto");
    cmd.add_option("--policy", run.policy,
                   "auto (dqn with the shipped trained team for this station and team size, if there is one; else "
                   "greedy), or " + policy_help())
        ->check(CLI::IsMember(policy_choices))->capture_default_str();
    cmd.add_option("--team", team, "start the learners from this team folder (railsan train) instead of the shipped team "
                                   "(--policy auto) or fresh, untrained learners (--policy dqn)");
    launch.agent.add_to(cmd, {"--dqn-preset"});
    preset_option_ = cmd.get_option("--dqn-preset");
    launch.server.add_to(cmd, {"--episodes", "--seed"});
    cmd.add_option("--out", out, "run folder (default: runs/<UTC time>-<policy>-<robots>r)");
    launch.server.add_to(cmd, {"--force", "--frame-every", "--cell-px"});
    cmd.add_flag("--no-progress", no_progress, "no live progress bar");
    add_dds_options(cmd);
    add_wifi_options(cmd);
  }

  void add_dds_options(CLI::App& cmd) {
    cmd.add_option("--runtime", runtime, "dds: a railsan-server and one railsan-agent process per robot; "
                                         "in-process: the same simulation in this process")
        ->check(CLI::IsMember({"dds", "in-process"}))->capture_default_str();
    launch.dds.add_to(cmd);
    add_dashboard_option(cmd, launch);
    launch.server.add_to(cmd, {"--mode", "--action-timeout-ms", "--tick-ms"});
    launch.server.add_to(cmd, {"--ros2", "--ros-domain"});
  }

  void add_wifi_options(CLI::App& cmd) {
    launch.server.add_to(cmd, {"--crowd"});
    wifi::WifiOptions& w = launch.wifi;
    cmd.add_option("--wifi", wifi_input, "crowd wifi: a recording to replay (CSV or Meraki-style JSON), or simulate")
        ->capture_default_str();
    cmd.add_option("--wifi-station", w.station, "crowd wifi: station file (default: wifi.yaml beside the map)");
    cmd.add_option("--wifi-from-h", w.crowd.from_h, "crowd wifi simulate: start, hours after midnight")
        ->check(CLI::Range(0.0, 24.0))->capture_default_str();
    cmd.add_option("--wifi-to-h", w.crowd.to_h, "crowd wifi simulate: end, hours after midnight")
        ->check(CLI::Range(0.0, 24.0))->capture_default_str();
    cmd.add_option("--wifi-scale", w.crowd.scale, "crowd wifi simulate: visitors per hour, as a share of the profile")
        ->check(CLI::Range(0.0, 100.0))->capture_default_str();
    cmd.add_option("--wifi-speed", w.updates.speed,
                   "crowd wifi: station seconds per wall second (0: as fast as possible; the server folds the newest "
                   "update it has)")
        ->check(CLI::Range(0.0, 1e6))->capture_default_str();
    cmd.add_option("--wifi-update-s", w.updates.update_s, "crowd wifi: station seconds between updates")
        ->check(CLI::Range(0.1, 86400.0))->capture_default_str();
  }

  // --crowd wifi: the recording and the station file, checked and made absolute before anything starts.
  void check_wifi_source() {
    if (launch.server.crowd != server::CrowdKind::wifi) return;
    if (runtime != "dds") throw std::invalid_argument("--crowd wifi needs --runtime dds (railsan-wifi is a DDS process)");
    wifi::WifiOptions& w = launch.wifi;
    if (wifi_input != "simulate") {
      std::error_code ec;
      if (!fs::is_regular_file(wifi_input, ec)) {
        throw std::invalid_argument(fmt::format("--wifi {}: no such recording (give a file, or simulate)", wifi_input));
      }
      w.recording = fs::absolute(wifi_input).string();
    } else if (w.crowd.to_h <= w.crowd.from_h) {
      throw std::invalid_argument("--wifi-to-h must be after --wifi-from-h");
    }
    const fs::path station =
        w.station.empty() ? fs::path(world.map_path).parent_path() / "wifi.yaml" : fs::path(w.station);
    std::error_code ec;
    if (!fs::is_regular_file(station, ec)) {
      throw std::invalid_argument(fmt::format("crowd wifi: no station file {} (give --wifi-station)", station.string()));
    }
    w.station = fs::absolute(station).string();
  }

  // The trained team to start from: the one asked for, or with --policy auto the shipped one for
  // this station and size (empty: none). Settles --policy auto.
  std::string team_to_load() {
    std::string load_dir = team;
    const fs::path shipped = fs::path(data_dir()) / "teams" /
                             fmt::format("{}-{}-{}r", fs::path(world.map_path).stem().string(), run.dqn_preset, run.robots);
    if (run.policy == "auto") {
      std::error_code ec;
      const bool have = load_dir.empty() ? run.robots > 0 && fs::exists(shipped / "team.json", ec) : true;
      run.policy = have ? "dqn" : "greedy";
      if (have && load_dir.empty()) load_dir = shipped.string();
      spdlog::info("run: policy {}{}", run.policy,
                   have ? fmt::format(" (trained team {}; it keeps learning online)", load_dir)
                        : fmt::format(" (no trained team at {})", shipped.string()));
    }
    if (!load_dir.empty() && run.policy != "dqn") throw std::invalid_argument("--team is for --policy dqn (or auto)");
    if (!load_dir.empty()) {
      run.dqn_preset =
          preset_for_team(load_dir, run.dqn_preset, preset_option_ != nullptr && preset_option_->count() > 0, true);
      launch.agent.dqn_preset = run.dqn_preset;
      require_checkpoints(load_dir, run.robots, run.dqn_preset);
      run.bodies = bodies_for_team(load_dir, run.bodies, run.config);
    }
    return load_dir;
  }

  // The in-process runtime plays with the values the server and the agents would be given.
  void take_process_options() {
    run.episodes = launch.server.episodes;
    run.seed = launch.server.seed;
    run.frame_every_steps = launch.server.frame_every_steps;
    run.cell_px = launch.server.cell_px;
    run.dqn_preset = launch.agent.dqn_preset;
  }

  void execute() {
    take_process_options();
    run.config = world.config();
    run.map = world.map();
    run.map_path = world.map_path;
    check_wifi_source();
    run.bodies = body.bodies(run.robots, run.config);
    if (run.robots > 0 && static_cast<std::size_t>(run.robots) > run.map->free_cells()) {
      throw std::invalid_argument(fmt::format("--robots {}: the map has only {} free cell{}", run.robots,
                                              run.map->free_cells(), run.map->free_cells() == 1 ? "" : "s"));
    }
    const std::string load_dir = team_to_load();
    const std::string dir = out.empty() ? default_out_dir(run.policy, run.robots) : out;
    if (runtime == "dds") {
      refuse_existing_run(dir, launch.server.force);
      run_distributed(launch_options(load_dir, dir), !no_progress);
      return;
    }
    if (launch.server.ros2) throw std::invalid_argument("--ros2: only railsan-server publishes to ROS 2 (--runtime dds)");
    run_here(load_dir, dir);
  }

  LaunchOptions launch_options(const std::string& load_dir, const std::string& dir) const {
    LaunchOptions l = launch;
    server::ServerOptions& s = l.server;
    s.map_path = fs::absolute(world.map_path).string();
    s.config_path = world.config_path.empty() ? "" : fs::absolute(world.config_path).string();
    s.overrides = world.overrides;
    s.out = dir;
    l.robots = run.robots;
    l.agent.policy = run.policy;
    if (run.policy == "dqn") {
      // Learning goes on in the run folder's own team; a shipped team is never written to.
      l.agent.load_dir = load_dir.empty() ? "" : fs::absolute(load_dir).string();
      l.agent.save_dir = fs::absolute(fs::path(dir) / "team").string();
    }
    l.bodies = run.bodies;
    l.log_level = app::log_level_name();
    return l;
  }

  // --runtime in-process: the same robots as the agents would be, robot k's learner from
  // agent-<k>.ckpt when a team is given.
  void run_here(const std::string& load_dir, const std::string& dir) {
    runlog::RunFolder folder(dir, launch.server.force);
    spdlog::info("run: {} x {} station '{}' ({} free cells), {} robot(s), policy {}, {} episode(s), seed {} -> {}",
                 run.map->rows(), run.map->cols(), run.map->name, run.map->free_cells(), run.robots, run.policy,
                 run.episodes, run.seed, dir);
    std::vector<std::unique_ptr<policy::Policy>> policies;
    std::vector<std::uint64_t> episodes_before(static_cast<std::size_t>(run.robots), 0);
    for (int k = 0; k < run.robots; ++k) {
      const int footprint = runner::footprint_of(run, k);
      policies.push_back(runner::make_robot_policy(
          run.policy, run.map, footprint,
          sim::learner_seed(sim::episode_seed(run.seed, 1), static_cast<std::uint32_t>(k)), run.dqn_preset));
      if (auto* d = dynamic_cast<dqn::DqnPolicy*>(policies.back().get()); d && !load_dir.empty()) {
        episodes_before[static_cast<std::size_t>(k)] =
            checkpoint::load(checkpoint::agent_checkpoint(load_dir, static_cast<std::uint32_t>(k)), d->learner(), footprint)
                .episodes;
      }
    }
    ProgressBar bar(!no_progress);
    const runner::RunResult result = runner::run_in_process(
        run, &folder, [&](const runner::Progress& p) { bar.update(p); }, &app::stop_requested(), policies);
    bar.finish();
    folder.write_summary(runner::summarize(run, result));
    for (int k = 0; k < run.robots; ++k) {  // learners: what they learnt goes to the run folder's team
      if (auto* d = dynamic_cast<dqn::DqnPolicy*>(policies[static_cast<std::size_t>(k)].get())) {
        const checkpoint::Provenance p = checkpoint::provenance_for(
            static_cast<std::uint32_t>(k), *run.map, episodes_before[static_cast<std::size_t>(k)] + result.episodes.size());
        checkpoint::save(checkpoint::agent_checkpoint(fs::path(dir) / "team", static_cast<std::uint32_t>(k)), d->learner(),
                         runner::footprint_of(run, k), p);
      }
    }
    int reached = 0;
    for (const auto& r : result.episodes) reached += r.reached_goal;
    spdlog::info("run: {} episode(s) done, {} reached {:.0f}% clean; results in {}", result.episodes.size(), reached,
                 100.0 * run.config.episode.goal_clean_fraction, dir);
    if (result.interrupted) {
      spdlog::warn("run: interrupted; the unfinished episode was not recorded");
      throw Exit{130};
    }
  }
};

}  // namespace

void add_run_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("run", "run episodes of the station with a team of robots and write a run folder");
  auto run = std::make_shared<RunCommand>();
  run->add_to(*cmd);
  cmd->callback([run] { run->execute(); });
}

void add_panel_command(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "panel", "a side-by-side picture of several team sizes after the same number of steps (like Figure 2)");
  auto world = std::make_shared<WorldOptions>();
  auto teams = std::make_shared<std::vector<int>>(std::vector<int>{0, 2, 4, 6, 8});
  auto steps = std::make_shared<int>(90);
  auto seed = std::make_shared<std::uint64_t>(1);
  auto policy_name = std::make_shared<std::string>("greedy");
  auto out = std::make_shared<std::string>("panel.png");
  auto cell_px = std::make_shared<int>(3);
  world->add_to(*cmd);
  cmd->add_option("--robots", *teams, "team sizes, one picture each")->delimiter(',')->check(CLI::Range(0, 254))
      ->capture_default_str();
  cmd->add_option("--steps", *steps, "steps before the picture is taken")->check(CLI::Range(0, 1'000'000))->capture_default_str();
  cmd->add_option("--seed", *seed, "episode seed (the same for every team)")->capture_default_str();
  cmd->add_option("--policy", *policy_name, policy_help())->check(CLI::IsMember(policy::policy_names()))->capture_default_str();
  cmd->add_option("--out", *out, "PNG file to write")->capture_default_str();
  cmd->add_option("--cell-px", *cell_px, "pixels per cell")->check(CLI::Range(1, 32))->capture_default_str();
  cmd->callback([=] {
    const sim::SimConfig config = world->config();
    const auto map = world->map();
    std::vector<cv::Mat3b> images;
    std::vector<std::string> captions;
    for (int robots : *teams) {
      sim::Episode episode(map, config, robots, *seed);
      std::vector<std::unique_ptr<policy::Policy>> policies;
      for (int k = 0; k < robots; ++k) {
        policies.push_back(policy::make_policy(*policy_name));
        policies.back()->reset(sim::agent_seed(*seed, k));
      }
      while (!episode.done() && episode.steps_taken() < *steps) episode.step(runner::act_all(episode, policies));
      images.push_back(render::render_frame(episode, *cell_px));
      captions.push_back(fmt::format("{} robots, step {}: {:.1f}% clean", robots, episode.steps_taken(),
                                     100.0 * episode.metrics().clean_fraction));
    }
    render::write_png(*out, render::side_by_side(images, captions));
    spdlog::info("panel: wrote {}", *out);
  });
}

void add_health_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("health", "exit 0 if the process behind a heartbeat file (--heartbeat of "
                                           "railsan-server or railsan-agent) is alive and beat lately; for health checks");
  auto file = std::make_shared<std::string>();
  auto max_age = std::make_shared<double>(10.0);
  cmd->add_option("file", *file, "the heartbeat file")->required();
  cmd->add_option("--max-age", *max_age, "seconds since the last beat that still count as healthy")
      ->check(CLI::Range(0.0, 86400.0))->capture_default_str();
  cmd->callback([=] {
    const std::string problem = app::heartbeat_problem(*file, *max_age);
    if (!problem.empty()) {
      spdlog::error("health: {}", problem);
      throw Exit{1};
    }
    std::ifstream in(*file);
    std::string line;
    std::getline(in, line);
    std::printf("healthy: %s\n", line.c_str());
  });
}

void add_config_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("config", "check a simulation config and print it with every default as YAML");
  auto world = std::make_shared<WorldOptions>();
  world->add_to(*cmd);
  cmd->callback([=] { std::fputs(config::to_yaml(world->config()).c_str(), stdout); });
}

void add_map_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("map", "check a station map and print what it holds");
  auto path = std::make_shared<std::string>(default_map_path());
  cmd->add_option("map", *path, "station map (ROS map_server YAML)")->capture_default_str();
  const CLI::App* generate = add_map_generate_command(*cmd);
  cmd->callback([=] {
    if (generate->parsed()) return;
    const sim::StationMap map = mapio::load_station_map(*path);
    const std::size_t cells = static_cast<std::size_t>(map.rows()) * static_cast<std::size_t>(map.cols());
    std::printf("%s: %d rows x %d cols at %.3f m/cell (%.1f m x %.1f m), %zu free cells (%.1f%%)\n", path->c_str(),
                map.rows(), map.cols(), map.resolution_m, map.rows() * map.resolution_m, map.cols() * map.resolution_m,
                map.free_cells(), 100.0 * static_cast<double>(map.free_cells()) / static_cast<double>(cells));
  });
}

}  // namespace railsan::cli
