// `railsan experiment case1|case2|figure2`: the paper's two case studies and its Figure 2, run over
// the real server and agent processes. Every policy plays the same seeded episodes; each (policy,
// team size, crowd) is one run folder under <out>/runs/, and the experiment folder gathers them:
// episodes.csv, summary.md, PNG plots and experiment.json (the exact plan and configuration).
// Interrupted, it resumes: finished run folders are kept, an unfinished one is played again.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <spdlog/spdlog.h>

#include "app/process.h"
#include "commands.h"
#include "config/config_io.h"
#include "launcher.h"
#include "plot.h"
#include "render/heatmap_image.h"
#include "world_options.h"

namespace railsan::cli {
namespace {
namespace fs = std::filesystem;
using json = nlohmann::json;

constexpr std::uint64_t kHeldOutSeed = 1000003;  // training never uses it (as in `railsan eval`)
constexpr int kEarlyStep = 90;  // the "priority left after 90 steps", Figure 2's moment
constexpr int kDocsPng = 9;     // PNG compression for pictures that end up in docs/

// The paper's case study 1 (steps to clean 98% with its DQN teams).
const std::map<int, double> kPaperSteps{{2, 174.0}, {4, 127.0}, {6, 112.0}, {8, 94.0}};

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
    return fs::path(teams_dir) / fmt::format("{}-fast-{}r", fs::path(map_path).stem().string(), c.robots);
  }

  json to_json() const {
    json cells_json = json::array();
    for (const Cell& c : cells()) cells_json.push_back(c.name());
    return {{"railsan_experiment_format", 1}, {"kind", kind},       {"episodes", episodes},
            {"seed", seed},                   {"robots", robots},   {"policies", policies},
            {"clusters", clusters},           {"steps", steps},     {"map", map_path},
            {"config", config_path},          {"set", overrides},   {"teams", teams_dir},
            {"footprints", footprints},       {"speeds", speeds},   {"cells", cells_json}};
  }
};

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

struct Stat {
  double mean = 0, sd = 0;
  int n = 0;
};
template <typename F>
Stat stat_of(const std::vector<EpisodeResult>& eps, F value) {
  Stat s;
  s.n = static_cast<int>(eps.size());
  if (s.n == 0) return s;
  for (const auto& e : eps) s.mean += value(e);
  s.mean /= s.n;
  if (s.n > 1) {
    double ss = 0;
    for (const auto& e : eps) ss += (value(e) - s.mean) * (value(e) - s.mean);
    s.sd = std::sqrt(ss / (s.n - 1));
  }
  return s;
}
std::string pm(const Stat& s, int decimals) { return fmt::format("{:.{}f} ± {:.{}f}", s.mean, decimals, s.sd, decimals); }

// A field of a run's CSV file that must be a number; the error names the file, row and column.
double field(const std::map<std::string, std::vector<std::string>>& cols, const char* column, std::size_t row,
             const fs::path& file) {
  const auto it = cols.find(column);
  if (it == cols.end()) throw std::runtime_error(fmt::format("{} has no column {}", file.filename().string(), column));
  const double v = row < it->second.size() ? plot::number(it->second[row]) : std::nan("");
  if (!std::isfinite(v)) {
    throw std::runtime_error(fmt::format("{} row {}: {} is '{}', not a number", file.filename().string(), row + 1, column,
                                         row < it->second.size() ? it->second[row] : ""));
  }
  return v;
}

// Reads a finished cell's episodes.csv and timeline.csv. After an episode ends (98% reached), its
// last state holds for the rest of the curve.
CellResult read_cell(const fs::path& dir, const Cell& cell, int max_steps) {
  CellResult r{cell, {}, {}, {}};
  const fs::path ep_file = dir / "episodes.csv", tl_file = dir / "timeline.csv";
  const auto ep = plot::read_columns(ep_file);
  const auto tl = plot::read_columns(tl_file);
  std::map<int, std::vector<std::pair<double, double>>> series;  // episode -> (clean, priority) by step
  const std::size_t tl_rows = tl.count("episode") ? tl.at("episode").size() : 0;
  for (std::size_t i = 0; i < tl_rows; ++i) {
    const int e = static_cast<int>(field(tl, "episode", i, tl_file));
    const int step = static_cast<int>(field(tl, "step", i, tl_file));
    auto& s = series[e];
    if (step != static_cast<int>(s.size())) {
      throw std::runtime_error(fmt::format("{}: episode {} skips from step {} to {}", tl_file.string(), e,
                                           static_cast<int>(s.size()) - 1, step));
    }
    s.emplace_back(field(tl, "clean_fraction", i, tl_file), field(tl, "priority_left", i, tl_file));
  }
  const auto n_steps = static_cast<std::size_t>(max_steps) + 1;
  r.clean_curve.assign(n_steps, 0.0);
  r.priority_curve.assign(n_steps, 0.0);
  const std::size_t ep_rows = ep.count("episode") ? ep.at("episode").size() : 0;
  for (std::size_t i = 0; i < ep_rows; ++i) {
    EpisodeResult e;
    e.episode = static_cast<int>(field(ep, "episode", i, ep_file));
    try {
      e.seed = std::stoull(ep.at("seed").at(i));
    } catch (const std::exception&) {
      throw std::runtime_error(fmt::format("{} row {}: the seed is not a number", ep_file.filename().string(), i + 1));
    }
    e.steps = static_cast<int>(field(ep, "steps", i, ep_file));
    e.reached = field(ep, "reached_goal", i, ep_file) == 1.0;
    e.clean_fraction = field(ep, "clean_fraction", i, ep_file);
    e.priority_left = field(ep, "priority_left", i, ep_file);
    e.total_reward = field(ep, "total_reward", i, ep_file);
    const auto& s = series[e.episode];
    if (s.empty()) throw std::runtime_error(fmt::format("{}: no timeline for episode {}", dir.string(), e.episode));
    const auto at = [&](std::size_t t) { return s[std::min(t, s.size() - 1)]; };
    e.clean_at_early = at(kEarlyStep).first;
    e.priority_at_early = at(kEarlyStep).second;
    for (std::size_t t = 0; t < n_steps; ++t) {
      r.clean_curve[t] += at(t).first;
      r.priority_curve[t] += at(t).second;
      e.mean_clean += at(t).first;
    }
    e.mean_clean /= static_cast<double>(n_steps);
    r.episodes.push_back(e);
  }
  for (std::size_t t = 0; t < n_steps && !r.episodes.empty(); ++t) {
    r.clean_curve[t] /= static_cast<double>(r.episodes.size());
    r.priority_curve[t] /= static_cast<double>(r.episodes.size());
  }
  return r;
}

void write_episodes_csv(const fs::path& file, const Plan& plan, const std::vector<CellResult>& cells) {
  const fs::path tmp = file.string() + ".tmp";
  {
    std::ofstream out(tmp);
    out << "experiment,policy,robots,clusters,episode,seed,steps,reached_goal,clean_fraction,priority_left,total_reward,"
        << "clean_fraction_at_" << kEarlyStep << ",priority_left_at_" << kEarlyStep << ",mean_clean_fraction\n";
    for (const auto& c : cells)
      for (const auto& e : c.episodes) {
        out << fmt::format("{},{},{},{},{},{},{},{},{:.6f},{:.6f},{:.6f},{:.6f},{:.6f},{:.6f}\n", plan.kind, c.cell.policy,
                           c.cell.robots, c.cell.clusters, e.episode, e.seed, e.steps, e.reached ? 1 : 0, e.clean_fraction,
                           e.priority_left, e.total_reward, e.clean_at_early, e.priority_at_early, e.mean_clean);
      }
  }
  fs::rename(tmp, file);
}

// One panel per group of cells, one series per cell of the group, against the step.
cv::Mat curves(const std::string& what, const std::vector<std::pair<std::string, std::vector<const CellResult*>>>& groups,
               bool priority, bool label_by_policy) {
  std::vector<cv::Mat> panels;
  for (const auto& [title, members] : groups) {
    std::vector<plot::Series> series;
    for (std::size_t i = 0; i < members.size(); ++i) {
      const CellResult& c = *members[i];
      plot::Series s{label_by_policy ? c.cell.policy : fmt::format("{} robots", c.cell.robots), plot::colour(i), {}};
      const auto& curve = priority ? c.priority_curve : c.clean_curve;
      for (std::size_t t = 0; t < curve.size(); ++t) s.points.emplace_back(static_cast<double>(t), curve[t]);
      series.push_back(std::move(s));
    }
    panels.push_back(plot::panel(fmt::format("{}: {}", title, what), series, 1000, 210, "step"));
  }
  cv::Mat out;
  cv::vconcat(panels, out);
  return out;
}

// For a heterogeneous experiment, the robots' bodies; nothing for the paper's robots.
std::string bodies_note(const Plan& plan) {
  if (plan.footprints.empty() && plan.speeds.empty()) return "";
  auto list = [](const std::vector<int>& v, const char* fallback) {
    return v.empty() ? std::string(fallback) : fmt::format("{}", fmt::join(v, ","));
  };
  return fmt::format("Heterogeneous robots: footprint radii {}, speeds {} (cells per step).\n\n",
                     list(plan.footprints, "of the config"), list(plan.speeds, "1"));
}

std::string policy_note(const std::string& p) {
  if (p == "dqn") return "dqn: the shipped trained team (fast preset), evaluated greedily (no learning, ε = 0)";
  if (p == "planner") return "planner: shortest obstacle-aware path to the most valuable region no other robot claimed";
  if (p == "sweep") return "sweep: the free area split into one strip per robot, each swept boustrophedon-style";
  if (p == "greedy") return "greedy: the best neighbouring cell by priority";
  if (p == "random") return "random: uniform over the 8 moves";
  return p;
}

void write_case1(const fs::path& out, const Plan& plan, const std::vector<CellResult>& cells, int max_steps) {
  std::string md = fmt::format(
      "# Case study 1: scaling with robots\n\n"
      "{} episodes per row on the same seeds (run seed {}), static clusters (each free cell starts one with p = 0.02), "
      "random starts; an episode ends at 98% clean or after {} steps. Steps are to 98% clean, an episode that timed "
      "out counting {}; \"reached\" says how many got there. Generated by `railsan experiment case1`; the exact "
      "configuration is in experiment.json.\n\n",
      plan.episodes, plan.seed, max_steps, max_steps);
  md += bodies_note(plan);
  md += fmt::format(
      "| robots | policy | N | reached 98% | steps to 98% | total reward | priority left after {} steps | paper (DQN) |\n",
      kEarlyStep);
  md += "|---|---|---|---|---|---|---|---|\n";
  for (int n : plan.robots) {
    for (const auto& c : cells) {
      if (c.cell.robots != n) continue;
      const Stat steps = stat_of(c.episodes, [](const EpisodeResult& e) { return e.steps; });
      const Stat reward = stat_of(c.episodes, [](const EpisodeResult& e) { return e.total_reward; });
      const Stat early = stat_of(c.episodes, [](const EpisodeResult& e) { return e.priority_at_early; });
      int reached = 0;
      for (const auto& e : c.episodes) reached += e.reached;
      // The paper's robots are all alike: its figure stands beside ours only for such a team.
      const bool paper_robots = plan.footprints.empty() && plan.speeds.empty();
      const std::string paper = c.cell.policy == "dqn" && paper_robots && kPaperSteps.count(n)
                                    ? fmt::format("{:.0f}", kPaperSteps.at(n))
                                    : "";
      md += fmt::format("| {} | {} | {} | {}/{} | {} | {} | {} | {} |\n", n, c.cell.policy, steps.n, reached, steps.n,
                        pm(steps, 1), pm(reward, 0), pm(early, 1), paper);
    }
  }
  // The scaling figure the paper quotes: the largest team against the smallest.
  if (plan.robots.size() >= 2) {
    const int lo = plan.robots.front(), hi = plan.robots.back();
    md += fmt::format("\nSteps with {} robots against {} (the paper: 94 against 174, −46%):\n\n", hi, lo);
    for (const auto& p : plan.policies) {
      const CellResult *a = nullptr, *b = nullptr;
      for (const auto& c : cells) {
        if (c.cell.policy == p && c.cell.robots == lo) a = &c;
        if (c.cell.policy == p && c.cell.robots == hi) b = &c;
      }
      if (!a || !b) continue;
      const double sa = stat_of(a->episodes, [](const EpisodeResult& e) { return e.steps; }).mean;
      const double sb = stat_of(b->episodes, [](const EpisodeResult& e) { return e.steps; }).mean;
      md += fmt::format("- {}: {:.1f} against {:.1f}, {:+.1f}%\n", p, sb, sa, 100.0 * (sb - sa) / sa);
    }
  }
  // Steps by team size, one line per policy.
  std::vector<plot::Series> by_policy;
  for (std::size_t i = 0; i < plan.policies.size(); ++i) {
    plot::Series s{plan.policies[i], plot::colour(i), {}};
    for (const auto& c : cells)
      if (c.cell.policy == plan.policies[i])
        s.points.emplace_back(c.cell.robots, stat_of(c.episodes, [](const EpisodeResult& e) { return e.steps; }).mean);
    by_policy.push_back(std::move(s));
  }
  render::write_png((out / "steps.png").string(),
                    plot::panel("mean steps to 98% clean", by_policy, 1000, 260, "robots"), kDocsPng);
  std::vector<std::pair<std::string, std::vector<const CellResult*>>> groups;
  for (int n : plan.robots) {
    std::vector<const CellResult*> members;
    for (const auto& c : cells)
      if (c.cell.robots == n) members.push_back(&c);
    groups.emplace_back(fmt::format("{} robots", n), members);
  }
  render::write_png((out / "clean_over_time.png").string(), curves("clean fraction (mean)", groups, false, true), kDocsPng);
  render::write_png((out / "priority_over_time.png").string(), curves("priority left (mean)", groups, true, true), kDocsPng);
  md += "\n![steps to 98% by team size](steps.png)\n\n![clean fraction over time](clean_over_time.png)\n\n"
        "![priority left over time](priority_over_time.png)\n\n";
  for (const auto& p : plan.policies) md += "- " + policy_note(p) + "\n";
  std::ofstream(out / "summary.md") << md;
}

void write_case2(const fs::path& out, const Plan& plan, const std::vector<CellResult>& cells, int max_steps) {
  std::string md = fmt::format(
      "# Case study 2: moving crowds\n\n"
      "{} episodes per row on the same seeds (run seed {}), {} steps each: clusters move, a simulated WiFi update "
      "re-observes them every 15 steps, with a random share of up to 30% absent. \"Mean clean\" is the clean fraction "
      "averaged over every step of the episode. Generated by `railsan experiment case2`; the exact configuration is in "
      "experiment.json.\n\n",
      plan.episodes, plan.seed, max_steps);
  md += bodies_note(plan);
  md += fmt::format(
      "| clusters | robots | policy | N | mean clean | clean after {} steps | clean at the end | priority left at the end "
      "|\n",
      kEarlyStep);
  md += "|---|---|---|---|---|---|---|---|\n";
  for (int k : plan.clusters)
    for (int n : plan.robots)
      for (const auto& c : cells) {
        if (c.cell.robots != n || c.cell.clusters != k) continue;
        md += fmt::format("| {} | {} | {} | {} | {} | {} | {} | {} |\n", k, n, c.cell.policy, c.episodes.size(),
                          pm(stat_of(c.episodes, [](const EpisodeResult& e) { return e.mean_clean; }), 3),
                          pm(stat_of(c.episodes, [](const EpisodeResult& e) { return e.clean_at_early; }), 3),
                          pm(stat_of(c.episodes, [](const EpisodeResult& e) { return e.clean_fraction; }), 3),
                          pm(stat_of(c.episodes, [](const EpisodeResult& e) { return e.priority_left; }), 1));
      }
  md += "\n";
  // Per policy: one panel per crowd size, one line per team size.
  for (const auto& p : plan.policies) {
    std::vector<std::pair<std::string, std::vector<const CellResult*>>> groups;
    for (int k : plan.clusters) {
      std::vector<const CellResult*> members;
      for (const auto& c : cells)
        if (c.cell.clusters == k && (c.cell.policy == p || c.cell.robots == 0)) members.push_back(&c);
      groups.emplace_back(fmt::format("{}, {} clusters", p, k), members);
    }
    render::write_png((out / fmt::format("clean_over_time-{}.png", p)).string(),
                      curves("clean fraction (mean)", groups, false, false), kDocsPng);
    render::write_png((out / fmt::format("priority_over_time-{}.png", p)).string(),
                      curves("priority left (mean)", groups, true, false), kDocsPng);
    md += fmt::format(
        "![{0}: clean fraction over time](clean_over_time-{0}.png)\n\n"
        "![{0}: priority left over time](priority_over_time-{0}.png)\n\n",
        p);
  }
  for (const auto& p : plan.policies) md += "- " + policy_note(p) + "\n";
  std::ofstream(out / "summary.md") << md;
}

void write_figure2(const fs::path& out, const Plan& plan, const std::vector<CellResult>& cells) {
  std::vector<cv::Mat3b> images;
  std::vector<std::string> captions;
  for (const auto& c : cells) {
    const fs::path frame = out / "runs" / c.cell.name() / "frames" / fmt::format("ep0001_step{:04d}.png", plan.steps);
    cv::Mat3b img = cv::imread(frame.string(), cv::IMREAD_COLOR);
    if (img.empty()) throw std::runtime_error(fmt::format("{}: the frame at step {} is missing", frame.string(), plan.steps));
    images.push_back(img);
    const double clean = c.episodes.empty() ? 0.0 : c.episodes.front().clean_fraction;
    captions.push_back(fmt::format("{} robots ({}): {:.1f}% clean", c.cell.robots, c.cell.policy, 100.0 * clean));
  }
  render::write_png((out / "figure2.png").string(), render::side_by_side(images, captions), kDocsPng);
  std::string md = fmt::format(
      "# Figure 2: team sizes side by side\n\n"
      "{} moving clusters, the same episode (seed {} of run seed {}) for every team, after {} steps. Generated by "
      "`railsan experiment figure2`.\n\n![Figure 2](figure2.png)\n\n"
      "| robots | policy | clean after {} steps | priority left |\n|---|---|---|---|\n",
      plan.clusters.front(), cells.empty() || cells.front().episodes.empty() ? 0 : cells.front().episodes.front().seed,
      plan.seed, plan.steps, plan.steps);
  for (const auto& c : cells) {
    if (c.episodes.empty()) continue;
    md += fmt::format("| {} | {} | {:.3f} | {:.1f} |\n", c.cell.robots, c.cell.policy, c.episodes.front().clean_fraction,
                      c.episodes.front().priority_left);
  }
  std::ofstream(out / "summary.md") << md;
}

}  // namespace

void add_experiment_command(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "experiment",
      "the paper's case studies over the real processes, every baseline on the same seeds: case1 (scaling with "
      "robots), case2 (moving crowds), figure2 (team sizes side by side); resumable");
  auto world = std::make_shared<WorldOptions>();
  auto body = std::make_shared<BodyOptions>();
  auto plan = std::make_shared<Plan>();
  auto out = std::make_shared<std::string>();
  auto no_progress = std::make_shared<bool>(false);
  auto transport = std::make_shared<std::string>("shm");
  auto domain = std::make_shared<int>(-1);
  world->add_to(*cmd);
  body->add_to(*cmd);
  cmd->add_option("kind", plan->kind, "case1, case2 or figure2")
      ->required()
      ->check(CLI::IsMember({"case1", "case2", "figure2"}));
  cmd->add_option("--episodes", plan->episodes, "episodes per policy and team (default: case1 20, case2 5, figure2 1)")
      ->check(CLI::Range(1, 100'000));
  cmd->add_option("--robots", plan->robots, "team sizes (default: case1/case2 2,4,6,8; figure2 0,2,4,6,8)")
      ->delimiter(',')->check(CLI::Range(0, 254));
  cmd->add_option("--policies", plan->policies,
                  "policies (default: dqn,planner,sweep,greedy,random; figure2: dqn)")->delimiter(',')
      ->check(CLI::IsMember({"dqn", "planner", "sweep", "greedy", "random"}));
  cmd->add_option("--clusters", plan->clusters,
                  "case2/figure2: moving cluster counts (default: case2 100,400,700; figure2 700)")
      ->delimiter(',')->check(CLI::Range(1, 1'000'000));
  cmd->add_option("--steps", plan->steps, "figure2: steps before the picture")->check(CLI::Range(1, 100'000))->capture_default_str();
  cmd->add_option("--seed", plan->seed, "run seed (default 1000003: held out, training never uses it)")->capture_default_str();
  cmd->add_option("--teams", plan->teams_dir, "dqn: folder with the trained teams <station>-fast-<N>r (default: the shipped teams/)");
  cmd->add_option("--out", *out, "experiment folder (default results/<kind>; the same command again resumes it)");
  cmd->add_option("--transport", *transport, "shm, udp or discovery")->check(CLI::IsMember({"shm", "udp", "discovery"}))
      ->capture_default_str();
  cmd->add_option("--domain", *domain, "DDS domain id (default: one at random per run, so runs do not mix)")
      ->check(CLI::Range(0, 232));
  cmd->add_flag("--no-progress", *no_progress, "no live progress bar");
  cmd->callback([=] {
    Plan p = *plan;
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
    p.map_path = fs::absolute(world->map_path).string();
    p.config_path = world->config_path.empty() ? "" : fs::absolute(world->config_path).string();
    p.overrides = world->overrides;
    p.footprints = body->footprints;
    p.speeds = body->speeds;
    p.teams_dir = fs::absolute(p.teams_dir.empty() ? fs::path(data_dir()) / "teams" : fs::path(p.teams_dir)).string();
    const fs::path dir = out->empty() ? fs::path("results") / p.kind : fs::path(*out);

    // Everything is checked before the first process starts: the configs, the map, the teams.
    const auto map = world->map();
    const std::vector<Cell> cells = p.cells();
    std::map<std::string, std::string> config_yaml;  // per crowd
    std::map<std::string, std::vector<sim::RobotBody>> bodies;  // per cell
    int max_steps = 0;
    for (const Cell& c : cells) {
      WorldOptions w = *world;
      w.overrides = p.overrides_for(c);
      const sim::SimConfig config = w.config();
      max_steps = std::max(max_steps, config.episode.max_steps);
      config_yaml.try_emplace(std::to_string(c.clusters), config::to_yaml(config));
      if (static_cast<std::size_t>(c.robots) > map->free_cells()) {
        throw std::invalid_argument(fmt::format("{} robots do not fit on the map's {} free cell{}", c.robots, map->free_cells(),
                                                map->free_cells() == 1 ? "" : "s"));
      }
      bodies[c.name()] = body->bodies(c.robots, config);
      if (c.policy == "dqn") {
        require_checkpoints(p.team_of(c), c.robots, "fast");
        bodies[c.name()] = bodies_for_team(p.team_of(c), bodies[c.name()], config);
      }
    }
    std::string yaml;
    for (const auto& [k, y] : config_yaml) yaml += (p.kind == "case1" ? "" : "# clusters " + k + "\n") + y;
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
        LaunchOptions l;
        l.map_path = p.map_path;
        l.config_path = p.config_path;
        l.overrides = p.overrides_for(c);
        l.robots = c.robots;
        l.bodies = bodies.at(c.name());
        l.policy = c.robots == 0 ? "greedy" : c.policy;
        if (c.policy == "dqn") {
          l.load_dir = fs::absolute(p.team_of(c)).string();
          l.eval = true;  // greedy, no learning: the shipped team is only read
        }
        l.episodes = p.episodes;
        l.seed = p.seed;
        l.out = run.string();
        l.force = true;  // an unfinished earlier attempt is played again
        l.frame_every_steps = fig ? p.steps : 0;
        l.transport = *transport;
        l.domain = *domain;
        l.log_level = app::log_level_name();
        try {
          run_distributed(l, !*no_progress);
        } catch (const Exit& e) {
          if (e.code == 130) spdlog::warn("experiment: interrupted; the same command resumes it");
          else spdlog::error("experiment: {} failed (its run folder has the logs); the same command retries it", c.name());
          throw;
        }
      }
      try {
        results.push_back(read_cell(run, c, max_steps));
      } catch (const std::exception& e) {
        throw std::runtime_error(fmt::format("{}: its results cannot be read ({}); remove that folder and run the same "
                                             "command again to play it again",
                                             run.string(), e.what()));
      }
    }
    write_episodes_csv(dir / "episodes.csv", p, results);
    if (p.kind == "case1") write_case1(dir, p, results, max_steps);
    if (p.kind == "case2") write_case2(dir, p, results, max_steps);
    if (fig) write_figure2(dir, p, results);
    std::ifstream summary(dir / "summary.md");
    std::string line;
    while (std::getline(summary, line))
      if (line.rfind("|", 0) == 0) std::printf("%s\n", line.c_str());
    spdlog::info("experiment {}: done; {}", p.kind, (dir / "summary.md").string());
  });
}

}  // namespace railsan::cli
