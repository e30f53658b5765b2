#!/usr/bin/env python3
"""tools/plot/railsan_plot.py on hand-made run and experiment folders: it writes PNG files of the
size asked that are not blank, the same bytes twice, curves that are the means over the episodes
with an ended episode's last state held, and refuses a malformed CSV file naming its path and line.

  tests/plot/test_railsan_plot.py [SCRIPT]     (exit 77: matplotlib is not installed, skipped)
"""
import json
import math
import pathlib
import subprocess
import sys
import tempfile
import unittest

HERE = pathlib.Path(__file__).resolve().parent
SCRIPT = pathlib.Path(sys.argv.pop(1) if len(sys.argv) > 1 else HERE.parents[1] / "tools" / "plot" / "railsan_plot.py")

try:
    import matplotlib  # noqa: F401
    import matplotlib.image
except ImportError:
    print("matplotlib is not installed: skipped")
    sys.exit(77)

sys.path.insert(0, str(SCRIPT.parent))
import railsan_plot  # noqa: E402

EPISODES_HEADER = "episode,seed,robots,policy,steps,reached_goal,clean_fraction,priority_left,total_reward\n"
TELEMETRY_HEADER = "episode,agent_id,steps,episode_return,epsilon,loss,mean_q,env_steps,train_steps\n"
TIMELINE_HEADER = "episode,step,clean_fraction,priority_left,team_reward,clusters_present\n"
EXPERIMENT_HEADER = ("experiment,policy,robots,clusters,episode,seed,steps,reached_goal,clean_fraction,priority_left,"
                     "total_reward,clean_fraction_at_90,priority_left_at_90,mean_clean_fraction\n")


def run(*args):
    return subprocess.run([sys.executable, str(SCRIPT), *map(str, args)], capture_output=True, text=True, timeout=120)


def write_run_folder(d, episodes=6):
    """Two learners over `episodes` episodes; robot 1 has no loss before its first training step."""
    d.mkdir(parents=True, exist_ok=True)
    ep = EPISODES_HEADER + "".join(f"{e},{100 + e},2,dqn,{400 - 30 * e},{int(e > 3)},0.9,50,{10 * e}\n"
                                   for e in range(1, episodes + 1))
    tel = TELEMETRY_HEADER
    for e in range(1, episodes + 1):
        for robot in (0, 1):
            loss = "" if (robot == 1 and e == 1) else f"{1.0 / e:.6f}"
            tel += f"{e},{robot},{400 - 30 * e},{5 * e + robot},{max(0.05, 1 - 0.2 * e):.2f},{loss},{0.1 * e:.2f},{e * 100},{e * 50}\n"
    (d / "episodes.csv").write_text(ep)
    (d / "telemetry.csv").write_text(tel)
    return d


def write_case1_folder(d):
    """Two policies, teams of 2 and 4, two episodes each, curves of 4 steps (max_steps 3)."""
    d.mkdir(parents=True, exist_ok=True)
    plan = {"kind": "case1", "robots": [2, 4], "policies": ["greedy", "random"], "clusters": [0], "steps": 90,
            "footprints": [], "speeds": [], "set": ["episode.max_steps=3"],
            "config_yaml": "episode:\n  goal_clean_fraction: 0.98  # the goal\n  max_steps: 400  # limit\n"}
    (d / "experiment.json").write_text(json.dumps(plan))
    rows = EXPERIMENT_HEADER
    for n in (2, 4):
        for policy in ("greedy", "random"):
            run_dir = d / "runs" / f"{policy}-{n}r"
            run_dir.mkdir(parents=True)
            tl = TIMELINE_HEADER
            # Episode 1 reaches the goal at step 2; episode 2 plays all 3 steps.
            for step, clean in enumerate([0.2, 0.5, 1.0]):
                tl += f"1,{step},{clean},{10 * (1 - clean):.3f},0,0\n"
            for step, clean in enumerate([0.2, 0.4, 0.6, 0.8]):
                tl += f"2,{step},{clean},{10 * (1 - clean):.3f},0,0\n"
            (run_dir / "timeline.csv").write_text(tl)
            for e, steps in ((1, 2), (2, 3)):
                rows += f"case1,{policy},{n},0,{e},{7 + e},{steps},{int(e == 1)},0.9,1,5,0.9,1,0.5\n"
    (d / "episodes.csv").write_text(rows)
    return d


def non_white_share(png):
    img = matplotlib.image.imread(png)[:, :, :3]
    return float((img.min(axis=2) < 0.95).mean())


class LearningCurve(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory()
        self.dir = pathlib.Path(self.tmp.name)

    def tearDown(self):
        self.tmp.cleanup()

    def test_writes_a_png_of_the_size_asked_and_not_blank(self):
        run_dir = write_run_folder(self.dir / "run")
        r = run("learning-curve", run_dir, "--out", self.dir / "lc.png", "--size", "6,5", "--dpi", "50")
        self.assertEqual(r.returncode, 0, r.stderr)
        img = matplotlib.image.imread(self.dir / "lc.png")
        self.assertEqual(img.shape[:2], (250, 300))  # 5 in x 50 dpi high, 6 in x 50 dpi wide
        self.assertGreater(non_white_share(self.dir / "lc.png"), 0.02)

    def test_default_output_is_in_the_run_folder_and_repeatable(self):
        run_dir = write_run_folder(self.dir / "run")
        self.assertEqual(run("learning-curve", run_dir).returncode, 0)
        first = (run_dir / "learning_curve.png").read_bytes()
        self.assertEqual(run("learning-curve", run_dir).returncode, 0)
        self.assertEqual((run_dir / "learning_curve.png").read_bytes(), first)
        self.assertNotIn(b"Software", first)  # no matplotlib version in the metadata

    def test_a_field_that_is_not_a_number_is_refused_with_file_and_line(self):
        run_dir = write_run_folder(self.dir / "run")
        lines = (run_dir / "telemetry.csv").read_text().splitlines(keepends=True)
        lines[2] = lines[2].replace(",0.", ",abc", 1)  # line 3 of the file
        (run_dir / "telemetry.csv").write_text("".join(lines))
        r = run("learning-curve", run_dir)
        self.assertEqual(r.returncode, 2)
        self.assertIn(f"{run_dir / 'telemetry.csv'}:3: column", r.stderr)
        self.assertIn("'abc", r.stderr)
        self.assertFalse((run_dir / "learning_curve.png").exists())

    def test_a_row_with_a_field_too_few_is_refused(self):
        run_dir = write_run_folder(self.dir / "run")
        with open(run_dir / "episodes.csv", "a") as f:
            f.write("7,107,2,dqn,190,1,0.9,50\n")
        r = run("learning-curve", run_dir)
        self.assertEqual(r.returncode, 2)
        self.assertIn("episodes.csv:8: 8 field(s); the header has 9", r.stderr)

    def test_another_header_is_refused(self):
        run_dir = write_run_folder(self.dir / "run")
        (run_dir / "telemetry.csv").write_text("episode,robot,return\n1,0,5\n")
        r = run("learning-curve", run_dir)
        self.assertEqual(r.returncode, 2)
        self.assertIn("telemetry.csv:1: the header is", r.stderr)

    def test_cr_lf_line_ends_are_refused(self):
        run_dir = write_run_folder(self.dir / "run")
        (run_dir / "episodes.csv").write_text((run_dir / "episodes.csv").read_text().replace("\n", "\r\n"))
        r = run("learning-curve", run_dir)
        self.assertEqual(r.returncode, 2)
        self.assertIn("episodes.csv:1: CR LF line ends", r.stderr)

    def test_a_cut_off_last_row_is_left_out(self):
        run_dir = write_run_folder(self.dir / "run")
        with open(run_dir / "telemetry.csv", "a") as f:
            f.write("7,0,19")  # a server killed while writing it
        rows = railsan_plot.read_csv(run_dir / "telemetry.csv", railsan_plot.TELEMETRY_COLUMNS, True)
        self.assertEqual(len(rows), 12)
        self.assertTrue(math.isnan(rows[1]["loss"]))  # robot 1's empty loss of episode 1
        self.assertEqual(run("learning-curve", run_dir).returncode, 0)

    def test_no_telemetry_is_said(self):
        (self.dir / "empty").mkdir()
        r = run("learning-curve", self.dir / "empty")
        self.assertEqual(r.returncode, 2)
        self.assertIn("has no telemetry.csv", r.stderr)


class Experiment(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory()
        self.dir = write_case1_folder(pathlib.Path(self.tmp.name) / "case1")

    def tearDown(self):
        self.tmp.cleanup()

    def test_case1_writes_its_three_figures(self):
        # 8 x 4.8 in and, for two team sizes, 8 x (2 x 2.3 + 1.2) in, at 125 dpi
        r = run("experiment", self.dir)
        self.assertEqual(r.returncode, 0, r.stderr)
        for png, height in (("steps.png", 600), ("clean_over_time.png", 725), ("priority_over_time.png", 725)):
            img = matplotlib.image.imread(self.dir / png)
            self.assertEqual(img.shape[:2], (height, 1000), png)
            self.assertGreater(non_white_share(self.dir / png), 0.02, png)

    def test_curves_hold_an_ended_episode_and_average_over_episodes(self):
        plan = json.loads((self.dir / "experiment.json").read_text())
        self.assertEqual(railsan_plot.config_number(plan, "episode", "max_steps", 0), 3)  # --set wins
        self.assertEqual(railsan_plot.config_number(plan, "episode", "goal_clean_fraction", 0), 0.98)
        cell = railsan_plot.cells_of(railsan_plot.read_csv(self.dir / "episodes.csv", railsan_plot.EXPERIMENT_COLUMNS))[0]
        railsan_plot.read_curves(self.dir, cell, 3)
        # Episode 1: 0.2 0.5 1.0 (1.0 held at step 3); episode 2: 0.2 0.4 0.6 0.8.
        means = [m for m, _ in cell.clean]
        sds = [s for _, s in cell.clean]
        for got, want in zip(means, [0.2, 0.45, 0.8, 0.9]):
            self.assertAlmostEqual(got, want)
        for got, want in zip(sds, [0.0, 0.05 * math.sqrt(2), 0.2 * math.sqrt(2), 0.1 * math.sqrt(2)]):
            self.assertAlmostEqual(got, want)

    def test_a_timeline_that_skips_a_step_is_refused(self):
        tl = self.dir / "runs" / "greedy-2r" / "timeline.csv"
        tl.write_text(TIMELINE_HEADER + "1,0,0.2,8,0,0\n1,2,0.5,5,0,0\n")
        r = run("experiment", self.dir)
        self.assertEqual(r.returncode, 2)
        self.assertIn(f"{tl}:3: episode 1 skips from step 0 to 2", r.stderr)

    def test_without_runs_skip_missing_draws_what_the_table_allows(self):
        for tl in self.dir.glob("runs/*/timeline.csv"):
            tl.unlink()
        self.assertEqual(run("experiment", self.dir).returncode, 2)
        r = run("experiment", self.dir, "--skip-missing")
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertIn("left clean_over_time.png, priority_over_time.png as they are", r.stderr)
        self.assertTrue((self.dir / "steps.png").exists())
        self.assertFalse((self.dir / "clean_over_time.png").exists())

    def test_figure2_titles_each_frame(self):
        d = self.dir.parent / "figure2"
        plan = {"kind": "figure2", "robots": [0, 2], "policies": ["greedy"], "clusters": [50], "steps": 12}
        d.mkdir()
        (d / "experiment.json").write_text(json.dumps(plan))
        rows = EXPERIMENT_HEADER
        for n, policy in ((0, "none"), (2, "greedy")):
            frames = d / "runs" / f"{policy}-{n}r-50c" / "frames"
            frames.mkdir(parents=True)
            import numpy
            matplotlib.image.imsave(frames / "ep0001_step0012.png", numpy.full((20, 34, 3), 0.3 + 0.3 * n / 2))
            rows += f"figure2,{policy},{n},50,1,9,12,0,0.25,1500,0,0.25,1500,0.2\n"
        (d / "episodes.csv").write_text(rows)
        r = run("experiment", d)
        self.assertEqual(r.returncode, 0, r.stderr)
        img = matplotlib.image.imread(d / "figure2.png")
        self.assertEqual(img.shape[1], 1500)  # 10 in at 150 dpi
        self.assertGreater(non_white_share(d / "figure2.png"), 0.1)


if __name__ == "__main__":
    unittest.main()
