"""The ParallelEnv contract (the invariants PettingZoo's parallel_api_test and parallel_seed_test
check, written here: CI cannot install PettingZoo), and the world's rules seen through it, against
expectations computed by hand or from the global state by numpy."""
import numpy as np
import pytest

import railsan
from railsan import spaces

# sim/actions.h's order, written out by hand: row 0 is the top of the map.
OFFSETS = {0: (-1, 0), 1: (-1, 1), 2: (0, 1), 3: (1, 1), 4: (1, 0), 5: (1, -1), 6: (0, -1), 7: (-1, -1)}


def play_random(env, seed, steps=None):
    """Plays an episode with seeded random actions; returns the list of (obs, rewards, terms, truncs, infos)."""
    for a in env.possible_agents:
        env.action_space(a).seed(seed + int(a.split("_")[1]))
    out = [env.reset(seed=seed)]
    while env.agents and (steps is None or len(out) <= steps):
        out.append(env.step({a: env.action_space(a).sample() for a in env.agents}))
    return out


def test_the_parallel_api_invariants_hold_over_whole_episodes(small_map):
    env = railsan.env.parallel_env(robots=3, map=small_map, max_steps=60)
    assert env.metadata["name"] == "railsan_v0"
    assert env.possible_agents == ["robot_0", "robot_1", "robot_2"]
    assert env.max_num_agents == 3 and env.unwrapped is env
    env.reset(seed=0, options={"options": 1})  # parallel_api_test's own call: options are accepted
    for cycle in range(3):
        obs, infos = env.reset()
        assert set(obs) == set(env.agents) == set(infos) == set(env.possible_agents)
        assert env.num_agents == 3
        finished = set()
        steps = 0
        while env.agents:
            for a in env.agents:
                assert env.observation_space(a) is env.observation_space(a)
                assert env.action_space(a) is env.action_space(a)
            live = list(env.agents)
            obs, rew, term, trunc, info = env.step({a: env.action_space(a).sample() for a in live})
            steps += 1
            for d in (obs, rew, term, trunc, info):
                assert isinstance(d, dict) and set(d) == set(live)
            for a in live:
                assert env.observation_space(a).contains(obs[a]), a
                assert obs[a].dtype == np.float32
                assert isinstance(rew[a], float)
                assert isinstance(term[a], bool) and isinstance(trunc[a], bool)
                assert not (term[a] and trunc[a])
                if term[a] or trunc[a]:
                    finished.add(a)
            assert all(a not in finished for a in env.agents), "an agent came back after it finished"
        assert finished == set(env.possible_agents)
        assert steps <= 60 and env.num_agents == 0
    env.close()


def test_the_step_limit_truncates_every_agent_at_exactly_max_steps(small_map):
    env = railsan.env.parallel_env(robots=2, map=small_map, max_steps=7)
    # No robot can clean a 16 x 20 station to 98% in 7 steps: the episode must be cut by the limit.
    history = play_random(env, seed=3)
    assert len(history) == 8
    _, _, term, trunc, _ = history[-1]
    assert term == {"robot_0": False, "robot_1": False} and trunc == {"robot_0": True, "robot_1": True}
    for _, _, t, u, _ in history[1:-1]:
        assert not any(t.values()) and not any(u.values())
    assert env.agents == [] and env.steps == 7


def test_the_goal_terminates_instead_of_truncating(small_map):
    # Greedy robots clean the 16 x 20 station to 98% well inside the 400 steps: the last step is a
    # termination (not a truncation) for every robot, and no earlier step ends anything.
    env = railsan.env.parallel_env(robots=2, map=small_map)
    greedy = railsan.policies.make("greedy")
    obs, infos = env.reset(seed=4)
    history = []
    while env.agents:
        history.append(env.step(greedy.act(env)))
    assert 1 < len(history) < 400
    _, _, term, trunc, infos = history[-1]
    assert term == {"robot_0": True, "robot_1": True} and trunc == {"robot_0": False, "robot_1": False}
    assert infos["robot_0"]["clean_fraction"] >= 0.98
    for _, _, t, u, i in history[:-1]:
        assert not any(t.values()) and not any(u.values())
        assert i["robot_0"]["clean_fraction"] < 0.98
    assert env.agents == []


def test_a_station_clean_from_the_start_has_no_live_agents(small_map):
    # No clusters sown: the goal holds before any move, so the episode has no steps and no agents.
    env = railsan.env.parallel_env(robots=2, map=small_map, overrides={"clusters.probability": 0.0})
    obs, infos = env.reset(seed=1)
    assert obs == {} and infos == {} and env.agents == [] and env.num_agents == 0
    assert env.clean_fraction == 1.0 and env.priority_left == 0.0
    with pytest.raises(RuntimeError, match=r"after step 0, the station is clean"):
        env.step({"robot_0": 0, "robot_1": 4})
    # The next seeded episode with dirt is an ordinary one again.
    env2 = railsan.env.parallel_env(robots=2, map=small_map)
    obs, _ = env2.reset(seed=1)
    assert set(obs) == {"robot_0", "robot_1"}


def test_moves_follow_the_action_order_and_obstacles_stop_them(small_map):
    env = railsan.env.parallel_env(robots=2, map=small_map, max_steps=200)
    free = env.spec.free
    rows, cols = free.shape
    _, infos = env.reset(seed=11)
    rng = np.random.default_rng(5)
    moved_count = blocked_count = 0
    while env.agents:
        before = {a: infos[a]["cell"] for a in env.agents}
        actions = {a: int(rng.integers(8)) for a in env.agents}
        _, _, _, _, infos = env.step(actions)
        for a, act in actions.items():
            r, c = before[a]
            dr, dc = OFFSETS[act]
            target = (r + dr, c + dc)
            ok = 0 <= target[0] < rows and 0 <= target[1] < cols and free[target]
            assert infos[a]["cell"] == (target if ok else (r, c)), (a, act, before[a])
            assert infos[a]["moved"] == ok
            moved_count += ok
            blocked_count += not ok
    assert moved_count > 100 and blocked_count > 0  # both branches were exercised


def test_rewards_are_eq2_of_the_priority_cleaned_under_the_footprint(small_map):
    env = railsan.env.parallel_env(robots=1, map=small_map, max_steps=150)
    rows, cols = env.spec.rows, env.spec.cols
    env.reset(seed=4)
    rng = np.random.default_rng(2)
    positive = 0
    while env.agents:
        before = env.state()[0].astype(np.float64)  # the 16-bit map: within 0.5/65535 a cell of the truth
        _, rew, _, _, infos = env.step({"robot_0": int(rng.integers(8))})
        r, c = infos["robot_0"]["cell"]
        under = before[max(0, r - 1):min(rows, r + 2), max(0, c - 1):min(cols, c + 2)]  # footprint radius 1
        cp = infos["robot_0"]["cleaned_priority"]
        assert cp == pytest.approx(under.sum(), abs=9 * 0.5 / 65535 + 1e-9)
        # Eq. (2): the cumulative priority when positive, else the penalty.
        assert rew["robot_0"] == (cp if cp > 0 else -2.0)
        positive += cp > 0
    assert positive > 5


def test_window_observations_are_the_state_around_the_robot():
    env = railsan.env.parallel_env(robots=2)  # Termini, 100 x 172: the coarse scale 4 divides both sides
    obs, infos = env.reset(seed=8)
    for _ in range(5):
        obs, _, _, _, infos = env.step({a: 2 for a in env.agents})
    state = env.state()
    priority, free = state[0], state[1]
    rows, cols = priority.shape
    assert obs["robot_0"].shape == (4, 21, 21)

    def window(plane, r, c, half=10):
        padded = np.zeros((plane.shape[0] + 2 * half, plane.shape[1] + 2 * half), np.float32)
        padded[half:-half, half:-half] = plane
        return padded[r:r + 2 * half + 1, c:c + 2 * half + 1]

    coarse_p = priority.reshape(rows // 4, 4, cols // 4, 4).mean(axis=(1, 3))
    coarse_f = free.reshape(rows // 4, 4, cols // 4, 4).mean(axis=(1, 3))
    for a in env.possible_agents:
        r, c = infos[a]["cell"]
        o = obs[a]
        np.testing.assert_array_equal(o[0], window(priority, r, c))
        np.testing.assert_array_equal(o[1], window(free, r, c))
        assert o[1][10, 10] == 1.0  # the robot stands on a free cell at the centre
        np.testing.assert_allclose(o[2], window(coarse_p, r // 4, c // 4), atol=1e-6)
        np.testing.assert_allclose(o[3], window(coarse_f, r // 4, c // 4), atol=1e-6)


def test_full_observations_are_the_papers_two_channels(small_map):
    env = railsan.env.parallel_env(robots=2, map=small_map, observation="full")
    obs, infos = env.reset(seed=2)
    state = env.state()
    assert env.observation_space("robot_1").shape == (2, 16, 20)
    for a in env.possible_agents:
        # The paper's encoder divides each 16-bit value in double, state() multiplies in float as the
        # window encoder does (protocol::dequantize_priority): within its 3.1e-8.
        np.testing.assert_allclose(obs[a][0], state[0], rtol=0, atol=3.1e-8)
        r, c = infos[a]["cell"]
        mask = np.zeros((16, 20), np.float32)
        mask[max(0, r - 1):r + 2, max(0, c - 1):c + 2] = 1.0
        np.testing.assert_array_equal(obs[a][1], mask)


def test_the_state_is_the_map_the_free_cells_and_the_robots(small_map):
    env = railsan.env.parallel_env(robots=3, map=small_map)
    _, infos = env.reset(seed=9)
    s = env.state()
    assert s.shape == (3, 16, 20) and s.dtype == np.float32
    np.testing.assert_array_equal(s[1], env.spec.free.astype(np.float32))
    assert s[1][8, 4:12].sum() == 0  # the wall of small_map
    expected = np.zeros((16, 20), np.float32)
    for a in env.possible_agents:
        expected[infos[a]["cell"]] += 1
    np.testing.assert_array_equal(s[2], expected)
    assert np.all(s[0][s[1] == 0] == 0)  # obstacles hold no priority
    assert env.state_space.contains(s)


def test_the_same_seed_gives_the_same_episode_bit_for_bit(small_map):
    a = railsan.env.parallel_env(robots=2, map=small_map, max_steps=40)
    b = railsan.env.parallel_env(robots=2, map=small_map, max_steps=40)
    first, second, again = play_random(a, 21), play_random(b, 21), play_random(a, 21)
    other = play_random(b, 22)
    assert len(first) == len(second) == len(again)
    for x, y, z in zip(first, second, again):
        for part_x, part_y, part_z in zip(x, y, z):
            for agent in part_x:
                vx, vy, vz = part_x[agent], part_y[agent], part_z[agent]
                if isinstance(vx, np.ndarray):
                    assert vx.tobytes() == vy.tobytes() == vz.tobytes()
                else:
                    assert vx == vy == vz
    assert first[0][0]["robot_0"].tobytes() != other[0][0]["robot_0"].tobytes()


def test_unseeded_resets_follow_the_sequence_the_last_seed_began(small_map):
    a = railsan.env.parallel_env(robots=1, map=small_map)
    b = railsan.env.parallel_env(robots=1, map=small_map)
    a.reset(seed=5)
    b.reset(seed=5)
    for _ in range(3):
        oa, _ = a.reset()
        ob, _ = b.reset()
        assert oa["robot_0"].tobytes() == ob["robot_0"].tobytes()
        assert a.core.seed == b.core.seed != 5


def test_spaces_offer_what_training_code_uses():
    act = spaces.Discrete(8)
    act.seed(3)
    draws = [act.sample() for _ in range(50)]
    act.seed(3)
    assert draws == [act.sample() for _ in range(50)]
    assert set(int(d) for d in draws) <= set(range(8)) and len(set(int(d) for d in draws)) > 4
    assert act.n == 8 and act.shape == () and act.contains(np.int64(7)) and 7 in act
    assert not act.contains(8) and not act.contains(-1) and not act.contains(2.0) and not act.contains(True)
    box = spaces.Box(0.0, 1.0, (2, 3), np.float32)
    box.seed(1)
    x = box.sample()
    assert x.shape == (2, 3) and x.dtype == np.float32 and box.contains(x)
    assert not box.contains(x + 2) and not box.contains(np.zeros((3, 2), np.float32))
    assert box == spaces.Box(0.0, 1.0, (2, 3), np.float32) and box != spaces.Box(0.0, 2.0, (2, 3), np.float32)
    env = railsan.env.parallel_env(robots=1)
    expected = "gymnasium" if spaces.GYMNASIUM else "railsan"
    assert type(env.action_space("robot_0")).__module__.split(".")[0] == expected


def test_render_is_the_frame_railsan_run_writes(tmp_path, small_map):
    from PIL import Image
    from conftest import railsan_cli
    out = tmp_path / "run"
    railsan_cli("run", "--runtime", "in-process", "--policy", "greedy", "--robots", "2", "--map", small_map,
                "--seed", "7", "--episodes", "1", "--out", str(out), "--no-progress")
    frame = np.asarray(Image.open(out / "frames" / "ep0001_step0000.png").convert("RGB"))
    env = railsan.env.parallel_env(robots=2, map=small_map, render_mode="rgb_array")
    env.reset(seed=railsan.episode_seed(7, 1))
    picture = env.render()
    assert picture.dtype == np.uint8 and picture.shape == (16 * 4, 20 * 4, 3)
    np.testing.assert_array_equal(picture, frame)
    with pytest.warns(UserWarning):
        assert railsan.env.parallel_env(robots=1, map=small_map).render() is None
