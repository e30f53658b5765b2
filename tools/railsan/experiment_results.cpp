// What `railsan experiment` reads back from its finished runs, and the tables and plots it writes.
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <opencv2/imgcodecs.hpp>

#include "base/stats.h"
#include "experiment.h"
#include "plot.h"
#include "plot_script.h"
#include "render/heatmap_image.h"
#include "runlog/rows.h"

namespace railsan::cli::experiment {
namespace {

constexpr int kDocsPng = 9;  // PNG compression for pictures that end up in docs/

// The paper's case study 1 (steps to clean 98% with its DQN teams).
const std::map<int, double> kPaperSteps{{2, 174.0}, {4, 127.0}, {6, 112.0}, {8, 94.0}};

using Stat = base::Spread;
template <typename F>
Stat stat_of(const std::vector<EpisodeResult>& eps, F value) {
  std::vector<double> v;
  v.reserve(eps.size());
  for (const auto& e : eps) v.push_back(value(e));
  return base::spread_of(v);
}
std::string pm(const Stat& s, int decimals) { return fmt::format("{:.{}f} ± {:.{}f}", s.mean, decimals, s.sd, decimals); }
// The 95% confidence interval of the mean (Student's t), or a dash below two episodes.
std::string ci(const Stat& s, int decimals) {
  return s.n < 2 ? std::string("–") : fmt::format("{:.{}f} – {:.{}f}", s.low(), decimals, s.high(), decimals);
}

}  // namespace

// Reads a finished cell's episodes.csv and timeline.csv. After an episode ends (98% reached), its
// last state holds for the rest of the curve.
CellResult read_cell(const fs::path& dir, const Cell& cell, int max_steps) {
  CellResult r{cell, {}, {}, {}};
  const fs::path tl_file = dir / "timeline.csv";
  std::map<int, std::vector<std::pair<double, double>>> series;  // episode -> (clean, priority) by step
  for (const runlog::TimelineRow& t : runlog::read_timeline(tl_file).rows) {
    auto& s = series[t.episode];
    if (t.step != static_cast<int>(s.size())) {
      throw std::runtime_error(fmt::format("{}: episode {} skips from step {} to {}", tl_file.string(), t.episode,
                                           static_cast<int>(s.size()) - 1, t.step));
    }
    s.emplace_back(t.clean_fraction, t.priority_left);
  }
  const auto n_steps = static_cast<std::size_t>(max_steps) + 1;
  r.clean_curve.assign(n_steps, 0.0);
  r.priority_curve.assign(n_steps, 0.0);
  for (const runlog::EpisodeRow& row : runlog::read_episodes(dir / "episodes.csv").rows) {
    EpisodeResult e;
    e.episode = row.episode;
    e.seed = row.seed;
    e.steps = row.steps;
    e.reached = row.reached_goal;
    e.clean_fraction = row.clean_fraction;
    e.priority_left = row.priority_left;
    e.total_reward = row.total_reward;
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

namespace {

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
  if (p == "dqn") return "dqn: the trained team of experiment.json's dqn_teams, with the preset its team.json names, evaluated greedily (no learning, ε = 0)";
  if (p == "planner") return "planner: shortest obstacle-aware path to the most valuable region no other robot claimed";
  if (p == "sweep") return "sweep: the free area split into one strip per robot, each swept boustrophedon-style";
  if (p == "greedy") return "greedy: the best neighbouring cell by priority";
  if (p == "lookahead") return "lookahead: the first move of the best sequence of three by priority cleaned, then dirty cells";
  if (p == "random") return "random: uniform over the 8 moves";
  return p;
}

// The plot-free path of case 1's figures (plot_script.h): mean steps by team size, one line per
// policy; the mean curves, one panel per team size.
void case1_opencv(const fs::path& out, const Plan& plan, const std::vector<CellResult>& cells) {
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
}

// The plot-free path of case 2's figures: per policy, one panel per crowd size, one line per team size.
void case2_opencv(const fs::path& out, const Plan& plan, const std::vector<CellResult>& cells) {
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
  }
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
      "| robots | policy | N | reached 98% | steps to 98% | 95% CI of the mean | total reward | priority left after {} "
      "steps | paper (DQN) |\n",
      kEarlyStep);
  md += "|---|---|---|---|---|---|---|---|---|\n";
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
      md += fmt::format("| {} | {} | {} | {}/{} | {} | {} | {} | {} | {} |\n", n, c.cell.policy, steps.n, reached, steps.n,
                        pm(steps, 1), ci(steps, 1), pm(reward, 0), pm(early, 1), paper);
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
  md += "\n![steps to 98% by team size](steps.png)\n\n![clean fraction over time](clean_over_time.png)\n\n"
        "![priority left over time](priority_over_time.png)\n\n";
  for (const auto& p : plan.policies) md += "- " + policy_note(p) + "\n";
  std::ofstream(out / "summary.md") << md;
}

void write_case2(const fs::path& out, const Plan& plan, const std::vector<CellResult>& cells, int max_steps) {
  std::string md = fmt::format(
      "# Case study 2: moving crowds\n\n"
      "{} episodes per row on the same seeds (run seed {}), at most {} steps each (an episode ends earlier at 98% "
      "clean): clusters move, a simulated WiFi update re-observes them every 15 steps, with a random share of up to 30% "
      "absent, and each present cluster, a group of people, adds its people's share of contamination to the floor, "
      "over the dirt the day has left so far (docs/simulation.md, case study 2). \"Mean clean\" is the clean fraction "
      "averaged over every step of the episode. Generated by `railsan experiment case2`; the exact configuration is in "
      "experiment.json.\n\n",
      plan.episodes, plan.seed, max_steps);
  md += bodies_note(plan);
  md += fmt::format(
      "| clusters | robots | policy | N | mean clean | clean after {} steps | clean at the end | priority left at the end "
      "| 95% CI of the mean |\n",
      kEarlyStep);
  md += "|---|---|---|---|---|---|---|---|---|\n";
  for (int k : plan.clusters)
    for (int n : plan.robots)
      for (const auto& c : cells) {
        if (c.cell.robots != n || c.cell.clusters != k) continue;
        const Stat left = stat_of(c.episodes, [](const EpisodeResult& e) { return e.priority_left; });
        md += fmt::format("| {} | {} | {} | {} | {} | {} | {} | {} | {} |\n", k, n, c.cell.policy, c.episodes.size(),
                          pm(stat_of(c.episodes, [](const EpisodeResult& e) { return e.mean_clean; }), 3),
                          pm(stat_of(c.episodes, [](const EpisodeResult& e) { return e.clean_at_early; }), 3),
                          pm(stat_of(c.episodes, [](const EpisodeResult& e) { return e.clean_fraction; }), 3),
                          pm(left, 1), ci(left, 1));
      }
  md += "\n";
  for (const auto& p : plan.policies) {
    md += fmt::format(
        "![{0}: clean fraction over time](clean_over_time-{0}.png)\n\n"
        "![{0}: priority left over time](priority_over_time-{0}.png)\n\n",
        p);
  }
  for (const auto& p : plan.policies) md += "- " + policy_note(p) + "\n";
  std::ofstream(out / "summary.md") << md;
}

void figure2_opencv(const fs::path& out, const Plan& plan, const std::vector<CellResult>& cells) {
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
}

void write_figure2(const fs::path& out, const Plan& plan, const std::vector<CellResult>& cells) {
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

void write_results(const fs::path& dir, const Plan& p, const std::vector<CellResult>& results, int max_steps) {
  write_episodes_csv(dir / "episodes.csv", p, results);
  if (p.kind == "case1") write_case1(dir, p, results, max_steps);
  if (p.kind == "case2") write_case2(dir, p, results, max_steps);
  if (p.kind == "figure2") write_figure2(dir, p, results);
  // The figures: from the folder's CSV files by tools/plot/railsan_plot.py, or with OpenCV.
  if (plot::drawn_by_matplotlib({"experiment", dir.string(), "--max-steps", std::to_string(max_steps)},
                                fmt::format("{} figures", p.kind))) {
    return;
  }
  if (p.kind == "case1") case1_opencv(dir, p, results);
  if (p.kind == "case2") case2_opencv(dir, p, results);
  if (p.kind == "figure2") figure2_opencv(dir, p, results);
}

}  // namespace railsan::cli::experiment
