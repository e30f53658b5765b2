"""A seeded episode driven from Python is the command line's: greedy robots against
`railsan run --runtime in-process`, a shipped team against `railsan eval` (real server and agent
processes over DDS), step by step and episode by episode, as the run folder writes them."""
import numpy as np
import pytest

import railsan
from conftest import railsan_cli, read_csv


def play(env, controller, run_seed, episodes):
    """Every step's (action, row, col, moved, cp, reward) per agent, and every episode's row."""
    steps, rows = [], []
    for e in range(1, episodes + 1):
        env.reset(seed=railsan.episode_seed(run_seed, e))
        total = 0.0
        step = 0
        while env.agents:
            actions = controller.act(env)
            _, rewards, terms, _, infos = env.step(actions)
            step += 1
            for k, a in enumerate(env.possible_agents):
                i = infos[a]
                steps.append((e, step, k, actions[a], i["cell"][0], i["cell"][1], int(i["moved"]),
                              i["cleaned_priority"], rewards[a]))
                total += rewards[a]
        rows.append({"episode": e, "seed": env.core.seed, "steps": env.steps, "reached_goal": int(any(terms.values())),
                     "clean_fraction": env.clean_fraction, "priority_left": env.priority_left, "total_reward": total})
    return steps, rows


def assert_same_run(folder, steps, rows):
    csv_steps = read_csv(folder / "steps.csv")
    assert len(csv_steps) == len(steps)
    for got, want in zip(csv_steps, steps):
        e, step, k, action, r, c, moved, cp, reward = want
        assert (int(got["episode"]), int(got["step"]), int(got["agent"]), int(got["action"]), int(got["row"]),
                int(got["col"]), int(got["moved"])) == (e, step, k, action, r, c, moved)
        # The run folder writes its doubles with 6 decimals (docs/run-folder.md): the same text.
        assert (got["cp"], got["reward"]) == (f"{cp:.6f}", f"{reward:.6f}"), (e, step, k)
    csv_rows = read_csv(folder / "episodes.csv")
    assert len(csv_rows) == len(rows)
    for got, want in zip(csv_rows, rows):
        assert int(got["seed"]) == want["seed"]
        assert int(got["steps"]) == want["steps"]
        assert int(got["reached_goal"]) == want["reached_goal"]
        assert got["clean_fraction"] == f"{want['clean_fraction']:.6f}"
        assert got["priority_left"] == f"{want['priority_left']:.6f}"
        assert float(got["total_reward"]) == pytest.approx(want["total_reward"], rel=1e-9, abs=1e-6)


@pytest.mark.parametrize("station", ["small", "termini"])
def test_greedy_from_python_is_railsan_run_in_process(tmp_path, small_map, station):
    map_path = small_map if station == "small" else railsan.default_map()
    episodes = 3 if station == "small" else 1
    out = tmp_path / "run"
    railsan_cli("run", "--runtime", "in-process", "--policy", "greedy", "--robots", "3", "--map", map_path,
                "--seed", "5", "--episodes", str(episodes), "--out", str(out), "--no-progress")
    env = railsan.env.parallel_env(robots=3, map=map_path)
    steps, rows = play(env, railsan.policies.make("greedy"), 5, episodes)
    assert_same_run(out, steps, rows)


def test_every_fixed_policy_replays_the_command_line(tmp_path, small_map):
    for name in railsan.policies.names():
        out = tmp_path / name
        railsan_cli("run", "--runtime", "in-process", "--policy", name, "--robots", "2", "--map", small_map,
                    "--seed", "9", "--episodes", "1", "--out", str(out), "--no-progress")
        env = railsan.env.parallel_env(robots=2, map=small_map)
        steps, rows = play(env, railsan.policies.make(name), 9, 1)
        assert_same_run(out, steps, rows)


def test_a_shipped_team_from_python_is_railsan_eval_over_dds(tmp_path):
    shipped = railsan.teams.shipped(2)
    out = tmp_path / "eval"
    railsan_cli("eval", "--robots", "2", "--team", shipped, "--episodes", "1", "--out", str(out), "--no-progress",
                timeout=300)
    team = railsan.teams.load(shipped)
    assert team.robots == 2 and team.preset == "fast"
    env = railsan.env.parallel_env(robots=2)
    steps, rows = play(env, team, 1_000_003, 1)  # railsan eval's held-out run seed
    assert_same_run(out, steps, rows)
    assert rows[0]["reached_goal"] == 1
