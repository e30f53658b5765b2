#!/usr/bin/env python3
"""The figures of railsan's run and experiment folders, drawn with matplotlib from their CSV files.

  railsan_plot.py learning-curve RUN_DIR [--out PNG] [--size W,H] [--dpi N]
  railsan_plot.py experiment OUT_DIR [--max-steps N] [--skip-missing]

`railsan train`/`eval` and `railsan experiment` run this script and draw their own OpenCV charts
when it cannot (no python3, no matplotlib, or it failed; docs/run-folder.md, "Figures"). The
output is deterministic: the same CSV files give the same PNG bytes.

Exit status: 0 done; 2 a file is missing or not as written (its path and line are said);
3 matplotlib is not installed (Debian: python3-matplotlib).
"""
import argparse
import csv
import json
import math
import os
import pathlib
import re
import sys

# Columns as railsan writes them (common/runlog/rows.h, experiment_results.cpp); columns are only
# ever added at the end, so a header must start with these.
EPISODE_COLUMNS = ["episode", "seed", "robots", "policy", "steps", "reached_goal", "clean_fraction",
                   "priority_left", "total_reward"]
TELEMETRY_COLUMNS = ["episode", "agent_id", "steps", "episode_return", "epsilon", "loss", "mean_q",
                     "env_steps", "train_steps"]
TIMELINE_COLUMNS = ["episode", "step", "clean_fraction", "priority_left", "team_reward", "clusters_present"]
EXPERIMENT_COLUMNS = ["experiment", "policy", "robots", "clusters", "episode", "seed", "steps", "reached_goal",
                      "clean_fraction", "priority_left", "total_reward"]
TEXT_COLUMNS = {"policy", "experiment", "seed"}  # seeds are 64-bit: kept as text

PAPER_STEPS = {2: 174, 4: 127, 6: 112, 8: 94}  # the paper's case study 1 (its DQN teams)
FONT_PT = 11
LINESTYLES = ["-", "--", "-.", ":", (0, (5, 1, 1, 1, 1, 1))]
MARKERS = ["o", "s", "^", "D", "v", "P", "X", "*"]


class FolderError(Exception):
    """A file of the folder is missing or not as railsan writes it; the message names it."""


def read_csv(path, columns, last_may_be_cut_off=False):
    """The rows of `path` as dicts (numbers as floats, an empty field as nan). The header must start
    with `columns`. A last row without its line end (a process killed while writing it) is left out
    when `last_may_be_cut_off`, else refused."""
    try:
        text = pathlib.Path(path).read_bytes().decode("utf-8")  # no newline translation: CR LF is seen
    except FileNotFoundError:
        raise FolderError(f"{path}: no such file") from None
    except (OSError, UnicodeDecodeError) as e:
        raise FolderError(f"{path}: cannot read it ({e})") from None
    if "\r" in text:
        raise FolderError(f"{path}:{text[:text.index(chr(13))].count(chr(10)) + 1}: CR LF line ends; railsan writes LF")
    lines = text.split("\n")
    if text.endswith("\n"):
        lines.pop()
    elif len(lines) > 1:
        if not last_may_be_cut_off:
            raise FolderError(f"{path}:{len(lines)}: the last row has no line end (a cut-off file)")
        lines.pop()
    if not lines or not lines[0]:
        raise FolderError(f"{path}:1: no header; expected {','.join(columns)}")
    header = lines[0].split(",")
    if header[:len(columns)] != columns:
        raise FolderError(f"{path}:1: the header is '{lines[0]}'; expected it to start with {','.join(columns)}")
    rows = []
    for number, line in enumerate(lines[1:], start=2):
        fields = next(csv.reader([line])) if line else []
        if len(fields) != len(header):
            raise FolderError(f"{path}:{number}: {len(fields)} field(s); the header has {len(header)}")
        row = {}
        for name, field in zip(header, fields):
            if name in TEXT_COLUMNS or name not in columns:
                row[name] = field
                continue
            try:
                row[name] = float(field) if field else math.nan
            except ValueError:
                raise FolderError(f"{path}:{number}: column '{name}': '{field}' is not a number") from None
        rows.append(row)
    return rows


def import_pyplot():
    """matplotlib with the Agg backend and settings that make its PNG files repeatable."""
    try:
        import matplotlib
    except ImportError:
        print("railsan_plot: matplotlib is not installed (Debian: python3-matplotlib)", file=sys.stderr)
        sys.exit(3)
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    plt.rcParams.update({"svg.hashsalt": "railsan", "font.size": FONT_PT, "axes.titlesize": FONT_PT + 1,
                         "legend.fontsize": FONT_PT - 1, "axes.grid": True, "grid.alpha": 0.3,
                         "figure.facecolor": "white", "savefig.facecolor": "white"})
    return plt


def save(fig, png):
    """Writes `png` through a temporary file (no half-written figure), without a timestamp or
    version in its metadata."""
    png = pathlib.Path(png)
    tmp = png.with_name(png.name + ".tmp.png")
    fig.savefig(tmp, dpi=fig.dpi, metadata={"Software": None})
    os.replace(tmp, png)
    fig.clear()
    import matplotlib.pyplot as plt
    plt.close(fig)


def mean_sd(values):
    """Mean and sample standard deviation of the finite values (nan when there are none; sd 0 for one)."""
    v = [x for x in values if math.isfinite(x)]
    if not v:
        return math.nan, math.nan
    m = sum(v) / len(v)
    sd = math.sqrt(sum((x - m) ** 2 for x in v) / (len(v) - 1)) if len(v) > 1 else 0.0
    return m, sd


def rolling_mean(values, window):
    """The mean of the finite values among the last `window` ones, at each index (nan if none)."""
    out = []
    for i in range(len(values)):
        out.append(mean_sd(values[max(0, i - window + 1):i + 1])[0])
    return out


# ---------------------------------------------------------------------------------------------
# learning-curve


def team_means(telemetry, column):
    """Episode -> the team's mean of a telemetry column (robots without a value are left out)."""
    by_episode = {}
    for t in telemetry:
        by_episode.setdefault(int(t["episode"]), []).append(t[column])
    return {e: mean_sd(v)[0] for e, v in sorted(by_episode.items())}


def draw_raw_and_rolling(ax, xs, ys, colour, label, window):
    """The raw values faint and their rolling mean over `window` episodes bold."""
    ax.plot(xs, ys, color=colour, alpha=0.3, linewidth=1, label=label)
    if window > 1:
        ax.plot(xs, rolling_mean(ys, window), color=colour, linewidth=2, label=f"mean of last {window}")


def learning_curve(run_dir, out, size, dpi):
    plt = import_pyplot()
    from matplotlib.ticker import MaxNLocator
    run_dir = pathlib.Path(run_dir)
    if not (run_dir / "telemetry.csv").exists():
        raise FolderError(f"{run_dir} has no telemetry.csv")
    telemetry = read_csv(run_dir / "telemetry.csv", TELEMETRY_COLUMNS, last_may_be_cut_off=True)
    episodes = []
    if (run_dir / "episodes.csv").exists():
        episodes = read_csv(run_dir / "episodes.csv", EPISODE_COLUMNS, last_may_be_cut_off=True)
    n_episodes = max([int(e["episode"]) for e in episodes] + [int(t["episode"]) for t in telemetry] + [1])
    window = max(1, min(50, n_episodes // 10))
    fig, axes = plt.subplots(5, 1, sharex=True, figsize=size, dpi=dpi, layout="constrained")
    ax = axes[0]
    draw_raw_and_rolling(ax, [e["episode"] for e in episodes], [e["steps"] for e in episodes], "C0", "each episode", window)
    ax.set(title="Steps per episode (to the clean goal, or the episode limit)", ylabel="steps")
    ax = axes[1]
    robots = sorted({int(t["agent_id"]) for t in telemetry})
    for k, robot in enumerate(robots):
        mine = sorted((t["episode"], t["episode_return"]) for t in telemetry if int(t["agent_id"]) == robot)
        ax.plot([e for e, _ in mine], [r for _, r in mine], color="0.6", alpha=0.4, linewidth=0.8,
                label="each robot" if k == 0 else None)
    means = team_means(telemetry, "episode_return")
    ax.plot(list(means), rolling_mean(list(means.values()), window), color="C1", linewidth=2,
            label=f"team, mean of last {window}" if window > 1 else "team mean")
    ax.set(title=f"Episode return: the sum of a robot's Eq. (2) rewards ({len(robots)} robot(s))", ylabel="return")
    panels = [(axes[2], "epsilon", "C2", "Exploration: ε, the share of random moves (team mean)", "ε"),
              (axes[3], "loss", "C3", "Learning: Huber loss of the last training step (team mean)", "Huber loss"),
              (axes[4], "mean_q", "C4", "Values: mean Q of the last batch (team mean)", "mean Q")]
    for ax, column, colour, title, ylabel in panels:
        means = team_means(telemetry, column)
        ys = list(means.values())
        if not any(math.isfinite(y) for y in ys):
            ax.text(0.5, 0.5, "no values (not a learner, or no training step yet)", transform=ax.transAxes,
                    ha="center", va="center", color="0.4")
        elif column == "epsilon":
            ax.plot(list(means), ys, color=colour, linewidth=2)
        else:
            draw_raw_and_rolling(ax, list(means), ys, colour, "each episode", window)
            positive = [y for y in ys if math.isfinite(y) and y > 0]
            if column == "loss" and len(positive) == len([y for y in ys if math.isfinite(y)]) and \
                    max(positive) > 100 * min(positive):
                ax.set_yscale("log")
        ax.set(title=title, ylabel=ylabel)
    for ax in axes:
        if ax.get_legend_handles_labels()[0]:
            ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0, frameon=False)
    axes[-1].set_xlabel("episode")
    axes[-1].xaxis.set_major_locator(MaxNLocator(integer=True))
    save(fig, out)


# ---------------------------------------------------------------------------------------------
# experiment


def config_number(plan, section, key, default):
    """A value of the experiment's config (experiment.json's config_yaml), after its --set overrides."""
    value = default
    m = re.search(rf"^{section}:\n(?:[ ]+.*\n)*?[ ]+{key}: ([-0-9.eE+]+)", plan.get("config_yaml", ""), re.MULTILINE)
    if m:
        value = float(m.group(1))
    for o in plan.get("set", []):
        if o.startswith(f"{section}.{key}="):
            value = float(o.split("=", 1)[1])
    return value


def cell_name(policy, robots, clusters):
    return f"{policy}-{robots}r-{clusters}c" if clusters > 0 else f"{policy}-{robots}r"


class Cell:
    """One run of the experiment: its episodes' rows of episodes.csv, and its curves once read."""

    def __init__(self, policy, robots, clusters):
        self.policy, self.robots, self.clusters = policy, robots, clusters
        self.rows = []
        self.clean = self.priority = None  # per step: (mean, sd) over the episodes

    @property
    def name(self):
        return cell_name(self.policy, self.robots, self.clusters)

    def label(self, by_policy):
        if self.robots == 0:
            return "no robots"
        return self.policy if by_policy else f"{self.robots} robots"


def cells_of(rows):
    """The cells of the experiment's episodes.csv rows, in the order of the file."""
    cells = {}
    for r in rows:
        key = (r["policy"], int(r["robots"]), int(r["clusters"]))
        cells.setdefault(key, Cell(*key)).rows.append(r)
    return list(cells.values())


def episode_curves(timeline_file, episodes, max_steps):
    """Per episode of `episodes`, its (clean fraction, priority left) at the steps 0..max_steps of
    timeline.csv; after an episode ends (the goal reached), its last state holds."""
    series = {}
    for number, t in enumerate(read_csv(timeline_file, TIMELINE_COLUMNS), start=2):
        s = series.setdefault(int(t["episode"]), [])
        if int(t["step"]) != len(s):
            raise FolderError(f"{timeline_file}:{number}: episode {int(t['episode'])} skips from step "
                              f"{len(s) - 1} to {int(t['step'])}")
        s.append((t["clean_fraction"], t["priority_left"]))
    curves = []
    for e in episodes:
        s = series.get(e)
        if not s:
            raise FolderError(f"{timeline_file}: no timeline for episode {e}")
        curves.append([s[min(t, len(s) - 1)] for t in range(max_steps + 1)])
    return curves


def read_curves(out_dir, cell, max_steps):
    """Fills cell.clean and cell.priority: per step, the mean and sd over the cell's episodes."""
    curves = episode_curves(out_dir / "runs" / cell.name / "timeline.csv", [int(r["episode"]) for r in cell.rows],
                            max_steps)
    cell.clean = [mean_sd([c[t][0] for c in curves]) for t in range(max_steps + 1)]
    cell.priority = [mean_sd([c[t][1] for c in curves]) for t in range(max_steps + 1)]


def bodies_note(plan):
    if not plan.get("footprints") and not plan.get("speeds"):
        return ""
    fp = ",".join(map(str, plan.get("footprints") or [])) or "of the config"
    sp = ",".join(map(str, plan.get("speeds") or [])) or "1"
    return f"; footprint radii {fp}, speeds {sp}"


def steps_figure(plt, out_dir, plan, cells, max_steps, goal):
    """Mean steps to the goal by team size, one line per policy, the bars ±1 sd over the episodes.
    The policies are set a little apart on the x axis so that equal values (400 ± 0) all show; a
    single team size puts the policies side by side instead."""
    fig, ax = plt.subplots(figsize=(8, 4.8), dpi=125, layout="constrained")
    policies = list(dict.fromkeys(c.policy for c in cells if c.robots > 0))
    sizes = sorted({c.robots for c in cells if c.robots > 0})
    one_size = len(sizes) == 1
    spread = 0.5 * (min(b - a for a, b in zip(sizes, sizes[1:])) if not one_size else 1.0)
    n_episodes = max(len(c.rows) for c in cells)
    for i, p in enumerate(policies):
        mine = sorted((c.robots, mean_sd([r["steps"] for r in c.rows])) for c in cells if c.policy == p)
        dx = spread * ((i - (len(policies) - 1) / 2) / max(1, len(policies)))
        xs = [i] if one_size else [n + dx for n, _ in mine]
        ax.errorbar(xs, [m for _, (m, _) in mine], yerr=[sd for _, (_, sd) in mine], color=f"C{i}",
                    marker=MARKERS[i % len(MARKERS)], linestyle=LINESTYLES[i % len(LINESTYLES)], capsize=4,
                    markersize=7, linewidth=1.5, label=p)
    if not bodies_note(plan) and not one_size and any(n in PAPER_STEPS for n in sizes):
        ax.plot([n for n in sizes if n in PAPER_STEPS], [PAPER_STEPS[n] for n in sizes if n in PAPER_STEPS], "kx",
                markersize=9, markeredgewidth=2, linestyle="none", label="the paper's DQN")
    ax.axhline(max_steps, color="0.5", linestyle=":", linewidth=1, label=f"episode limit ({max_steps} steps)")
    if one_size:
        ax.set_xticks(range(len(policies)), policies)
        ax.set_xlim(-0.6, len(policies) - 0.4)
        ax.set_xlabel(f"policy (teams of {sizes[0]} robots)")
    else:
        ax.set_xticks(range(sizes[0], sizes[-1] + 1))
        ax.set_xlim(sizes[0] - spread - 0.2, sizes[-1] + spread + 0.2)
        ax.set_xlabel("robots in the team")
    ax.set_ylim(0, max_steps * 1.08)
    ax.set_ylabel(f"steps to {goal:.0%} clean")
    ax.set_title(f"Steps to {goal:.0%} clean: mean ± 1 sd over {n_episodes} episodes" +
                 (f"\n{bodies_note(plan)[2:]}" if bodies_note(plan) else ""))
    handles, labels = ax.get_legend_handles_labels()
    order = sorted(range(len(labels)), key=lambda k: labels[k] not in policies)  # the policies first
    ax.legend([handles[k] for k in order], [labels[k] for k in order], loc="upper left", bbox_to_anchor=(1.01, 1.0),
              borderaxespad=0, frameon=False)
    save(fig, out_dir / "steps.png")


def curves_figure(plt, png, groups, priority, by_policy, what, kept_steps):
    """One panel per group (title, cells), one line per cell: the mean over its episodes against the
    step, with a band of ±1 sd; each line its own colour, line style and markers."""
    from matplotlib.lines import Line2D
    ncols = 2 if len(groups) >= 4 else 1
    nrows = math.ceil(len(groups) / ncols)
    fig = plt.figure(figsize=(8, 2.3 * nrows + 1.2), dpi=125, layout="constrained")
    grid = fig.add_gridspec(nrows + 1, ncols, height_ratios=[1] * nrows + [0.12])
    handles = {}
    # One y range for every panel, so that the panels compare at a glance.
    top = 1.0 if not priority else 1.05 * max(m + s for _, members in groups for c in members for m, s in c.priority)
    for g, (title, members) in enumerate(groups):
        ax = fig.add_subplot(grid[g // ncols, g % ncols])
        for i, c in enumerate(members):
            curve = c.priority if priority else c.clean
            steps = range(len(curve))
            mean = [m for m, _ in curve]
            sd = [s for _, s in curve]
            style = dict(color=f"C{i}", linestyle=LINESTYLES[i % len(LINESTYLES)], marker=MARKERS[i % len(MARKERS)],
                         markevery=(int(len(curve) * (0.04 + 0.03 * i)) % len(curve), max(1, len(curve) // 6)),
                         markersize=5, linewidth=1.5)
            ax.plot(steps, mean, **style)
            ax.fill_between(steps, [m - s for m, s in zip(mean, sd)], [m + s for m, s in zip(mean, sd)],
                            color=f"C{i}", alpha=0.15, linewidth=0)
            handles.setdefault(c.label(by_policy), Line2D([], [], **{k: v for k, v in style.items() if k != "markevery"}))
        ax.axvline(kept_steps, color="0.5", linestyle=":", linewidth=1)
        ax.set_title(title)
        ax.set_xlim(0, len(curve) - 1)
        ax.set_ylim(0, top)
        if g // ncols == nrows - 1 or g + ncols >= len(groups):
            ax.set_xlabel("step")
        if g % ncols == 0:
            ax.set_ylabel("priority left (map sum)" if priority else "clean fraction of the floor")
    n = max(len(c.rows) for _, m in groups for c in m)
    fig.suptitle(f"{what}: mean over {n} episode(s), band ±1 sd (dotted: step {kept_steps})")
    legend_ax = fig.add_subplot(grid[nrows, :])
    legend_ax.axis("off")
    legend_ax.legend(list(handles.values()), list(handles), loc="center", ncol=min(len(handles), 6), frameon=False)
    save(fig, png)


def case1_figures(plt, out_dir, plan, cells, max_steps, skip_missing):
    goal = config_number(plan, "episode", "goal_clean_fraction", 0.98)
    steps_figure(plt, out_dir, plan, cells, max_steps, goal)
    if not curves_available(out_dir, cells, max_steps, skip_missing, "clean_over_time.png, priority_over_time.png"):
        return
    sizes = list(dict.fromkeys(c.robots for c in cells))
    groups = [(f"{n} robots{bodies_note(plan)}", [c for c in cells if c.robots == n]) for n in sizes]
    curves_figure(plt, out_dir / "clean_over_time.png", groups, False, True, "Clean fraction over time", 90)
    curves_figure(plt, out_dir / "priority_over_time.png", groups, True, True, "Priority left over time", 90)


def case2_figures(plt, out_dir, plan, cells, max_steps, skip_missing):
    policies = list(dict.fromkeys(c.policy for c in cells if c.robots > 0))
    names = ", ".join(f"{w}_over_time-{p}.png" for p in policies for w in ("clean", "priority"))
    if not curves_available(out_dir, cells, max_steps, skip_missing, names):
        return
    clusters = list(dict.fromkeys(c.clusters for c in cells))
    for p in policies:
        groups = [(f"{p}, {k} moving clusters", [c for c in cells if c.clusters == k and (c.policy == p or c.robots == 0)])
                  for k in clusters]
        curves_figure(plt, out_dir / f"clean_over_time-{p}.png", groups, False, False,
                      f"{p}: clean fraction over time", 90)
        curves_figure(plt, out_dir / f"priority_over_time-{p}.png", groups, True, False,
                      f"{p}: priority left over time", 90)


def curves_available(out_dir, cells, max_steps, skip_missing, names):
    """Reads every cell's curves; with `skip_missing`, a missing timeline skips those figures (said on stderr)."""
    try:
        for c in cells:
            read_curves(out_dir, c, max_steps)
    except FolderError as e:
        if not skip_missing or "no such file" not in str(e):
            raise
        print(f"railsan_plot: left {names} as they are: {e}", file=sys.stderr)
        return False
    return True


def figure2_figure(plt, out_dir, plan, cells, skip_missing):
    """The frames of the runs at the same step, one panel each, titled with the team and its state."""
    import matplotlib.image as mpimg
    frames = []
    for c in cells:
        f = out_dir / "runs" / c.name / "frames" / f"ep0001_step{int(plan.get('steps', 90)):04d}.png"
        if not f.exists():
            if skip_missing:
                print(f"railsan_plot: left figure2.png as it is: {f}: no such file", file=sys.stderr)
                return
            raise FolderError(f"{f}: the frame at step {int(plan.get('steps', 90))} is missing")
        frames.append(mpimg.imread(f))
    ncols = min(3, len(cells))
    nrows = math.ceil(len(cells) / ncols)
    height, width = frames[0].shape[:2]
    panel_w = 10.0 / ncols
    fig, axes = plt.subplots(nrows, ncols, figsize=(10, nrows * (panel_w * height / width + 0.75)), dpi=150,
                             layout="constrained", squeeze=False)
    for ax in axes.flat:
        ax.axis("off")
    for ax, c, frame in zip(axes.flat, cells, frames):
        ax.imshow(frame, interpolation="antialiased")
        r = c.rows[0]
        who = "no robots" if c.robots == 0 else f"{c.robots} robots ({c.policy})"
        ax.set_title(f"{who}\n{r['clean_fraction']:.1%} clean, priority left {r['priority_left']:.0f}", fontsize=FONT_PT)
    if len(cells) < nrows * ncols:
        axes.flat[len(cells)].text(0.02, 0.5, "black: obstacles\ndark grey: clean floor\ndark red → yellow: priority\n"
                                   "tinted: a robot's wake\ndiscs: the robots", va="center", fontsize=FONT_PT)
    fig.suptitle(f"The same episode after {int(plan.get('steps', 90))} steps, "
                 f"{plan['clusters'][0]} moving clusters", fontsize=FONT_PT + 1)
    save(fig, out_dir / "figure2.png")


def experiment(out_dir, max_steps, skip_missing):
    plt = import_pyplot()
    out_dir = pathlib.Path(out_dir)
    try:
        plan = json.loads((out_dir / "experiment.json").read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise FolderError(f"{out_dir / 'experiment.json'}: no such file (not an experiment folder)") from None
    except json.JSONDecodeError as e:
        raise FolderError(f"{out_dir / 'experiment.json'}:{e.lineno}: not JSON ({e.msg})") from None
    cells = cells_of(read_csv(out_dir / "episodes.csv", EXPERIMENT_COLUMNS))
    if not cells:
        raise FolderError(f"{out_dir / 'episodes.csv'}: no episodes")
    kind = plan.get("kind")
    if max_steps is None:
        max_steps = int(plan.get("steps", 90)) if kind == "figure2" else int(config_number(plan, "episode", "max_steps", 400))
    if kind == "case1":
        case1_figures(plt, out_dir, plan, cells, max_steps, skip_missing)
    elif kind == "case2":
        case2_figures(plt, out_dir, plan, cells, max_steps, skip_missing)
    elif kind == "figure2":
        figure2_figure(plt, out_dir, plan, cells, skip_missing)
    else:
        raise FolderError(f"{out_dir / 'experiment.json'}: kind '{kind}' is not case1, case2 or figure2")


def size_arg(text):
    try:
        w, h = (float(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"'{text}' is not W,H in inches (e.g. 8,10)") from None
    if not (0 < w <= 40 and 0 < h <= 40):
        raise argparse.ArgumentTypeError(f"'{text}': width and height must be in (0, 40] inches")
    return w, h


def main(argv):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = parser.add_subparsers(dest="command", required=True)
    lc = sub.add_parser("learning-curve", help="a run folder's learning_curve.png (episodes.csv, telemetry.csv)")
    lc.add_argument("run_dir")
    lc.add_argument("--out", help="PNG to write (default RUN_DIR/learning_curve.png)")
    lc.add_argument("--size", type=size_arg, default=(8.0, 11.0), help="W,H in inches (default 8,11)")
    lc.add_argument("--dpi", type=int, default=110, choices=range(30, 301), metavar="30..300",
                    help="pixels per inch (default 110)")
    ex = sub.add_parser("experiment", help="an experiment folder's figures (experiment.json, episodes.csv, runs/)")
    ex.add_argument("out_dir")
    ex.add_argument("--max-steps", type=int, help="length of the curves (default: the config's episode.max_steps)")
    ex.add_argument("--skip-missing", action="store_true",
                    help="leave the figures whose data is not there (no runs/) instead of failing")
    args = parser.parse_args(argv)
    try:
        if args.command == "learning-curve":
            learning_curve(args.run_dir, args.out or os.path.join(args.run_dir, "learning_curve.png"), args.size, args.dpi)
        else:
            experiment(args.out_dir, args.max_steps, args.skip_missing)
    except FolderError as e:
        print(f"railsan_plot: {e}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
