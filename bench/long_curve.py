#!/usr/bin/python3
"""Learning curves of bench/long_train.sh runs against wall-clock time.

    bench/long_curve.py [--png FILE] [--window N] [--also NAME=RUN ...] DIR [DIR ...]

Each DIR holds progress.csv (UTC seconds, episodes finished, leg; a line every 10 s) and the legs'
run folders train-<n>/episodes.csv. An episode's time is that of the first progress line that counts
it (so at most 10 s late); legs follow each other with the pauses between them left out. Prints, for
each run, the mean steps and the episodes reaching 98% over the last N training episodes (20 by
default) at a few moments. With --png it draws the steps of the training episodes (mean of the
last N) against hours, and against the episode number beside other trainings (--also: a run folder
of `railsan train`, e.g. one of bench/ablate.sh's, whose episodes have no times).
"""
import argparse
import csv
import os
import sys

MOMENTS_S = [600, 1800, 3600, 5400, 7200, 10800]


def read_run(d):
    progress = os.path.join(d, "progress.csv")
    if not os.path.isfile(progress):
        sys.exit(f"long_curve: {progress} is missing (not a bench/long_train.sh folder)")
    samples = []
    with open(progress, newline="") as f:
        for i, row in enumerate(csv.DictReader(f), start=2):
            try:
                samples.append((int(row["utc_seconds"]), int(row["episodes"]), int(row["leg"])))
            except (KeyError, TypeError, ValueError):
                sys.exit(f"long_curve: {progress}:{i}: expected utc_seconds,episodes,leg as whole numbers")
    episodes = []
    leg = 1
    while os.path.isdir(os.path.join(d, f"train-{leg}")):
        path = os.path.join(d, f"train-{leg}", "episodes.csv")
        if os.path.isfile(path):
            with open(path, newline="") as f:
                for row in csv.DictReader(f):
                    if row.get("steps") and row.get("reached_goal") is not None:
                        episodes.append((int(row["steps"]), int(row["reached_goal"]), float(row["clean_fraction"])))
        leg += 1
    # Training time: the sum, over legs, of the time since that leg's first sample.
    elapsed, offset, last_leg, leg_start, prev = [], 0, None, 0, 0
    for t, n, lg in samples:
        if lg != last_leg:
            offset += prev - leg_start if last_leg is not None else 0
            leg_start, last_leg = t, lg
        prev = t
        elapsed.append((offset + t - leg_start, n))
    times = []
    j = 0
    for k in range(1, len(episodes) + 1):
        while j < len(elapsed) and elapsed[j][1] < k:
            j += 1
        times.append(elapsed[j][0] if j < len(elapsed) else (elapsed[-1][0] if elapsed else 0))
    return episodes, times


def window_at(episodes, times, moment, n):
    done = [i for i, t in enumerate(times) if t <= moment]
    if not done:
        return None
    last = done[-1] + 1
    w = episodes[max(0, last - n):last]
    return last, sum(e[0] for e in w) / len(w), sum(e[1] for e in w), len(w), sum(e[2] for e in w) / len(w)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("dirs", nargs="+")
    ap.add_argument("--png")
    ap.add_argument("--window", type=int, default=20)
    ap.add_argument("--also", action="append", default=[], metavar="NAME=RUN")
    a = ap.parse_args()
    runs = [(os.path.basename(os.path.normpath(d)), *read_run(d)) for d in a.dirs]
    print(f"| run | after | episodes | mean steps, last {a.window} | reached 98%, last {a.window} | mean clean fraction, last {a.window} |")
    print("|---|---|---|---|---|---|")
    for name, episodes, times in runs:
        end = times[-1] if times else 0
        for m in [x for x in MOMENTS_S if x <= end] + [end]:
            w = window_at(episodes, times, m, a.window)
            if w:
                print(f"| {name} | {m / 60:.0f} min | {w[0]} | {w[1]:.1f} | {w[2]}/{w[3]} | {w[4]:.3f} |")
    if a.png:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, axes = plt.subplots(2, 2, figsize=(11, 7))

        def rolling(values):
            return [sum(values[max(0, i + 1 - a.window):i + 1]) / len(values[max(0, i + 1 - a.window):i + 1])
                    for i in range(len(values))]

        def draw(row, xs, episodes, label, width):
            axes[row][0].plot(xs, rolling([e[0] for e in episodes]), label=label, linewidth=width)
            axes[row][1].plot(xs, rolling([e[2] for e in episodes]), label=label, linewidth=width)

        for name, episodes, times in runs:
            draw(0, [t / 3600 for t in times], episodes, f"{name} ({len(episodes)} episodes)", 1.5)
            draw(1, range(1, len(episodes) + 1), episodes, name, 1.5)
        for also in a.also:
            name, _, run = also.partition("=")
            path = os.path.join(run, "episodes.csv")
            if not os.path.isfile(path):
                sys.exit(f"long_curve: --also {also}: {path} is missing")
            with open(path, newline="") as f:
                episodes = [(int(r["steps"]), int(r["reached_goal"]), float(r["clean_fraction"])) for r in csv.DictReader(f)]
            draw(1, range(1, len(episodes) + 1), episodes, name, 1)
        for row, xlabel in ((0, "training time (hours)"), (1, "training episode")):
            axes[row][0].set_ylabel(f"steps (400: 98% not reached)\nmean of last {a.window}")
            axes[row][1].set_ylabel(f"clean fraction at the end\nmean of last {a.window}")
            for ax in axes[row]:
                ax.set_xlabel(xlabel)
                ax.grid(alpha=0.3)
                ax.legend(fontsize=8)
        fig.tight_layout()
        fig.savefig(a.png, dpi=100)
        print(f"curve: {a.png}")


if __name__ == "__main__":
    main()
