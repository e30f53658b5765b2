"""Every misuse from Python gets an exception that names the agent, the value and what is allowed; the
environment is unchanged by a refused call and goes on."""
import os

import numpy as np
import pytest

import railsan


@pytest.fixture
def env(small_map):
    e = railsan.env.parallel_env(robots=2, map=small_map, max_steps=30)
    e.reset(seed=3)
    return e


@pytest.mark.parametrize("bad, kind, words", [
    (-1, ValueError, "action -1 is outside 0..7"),
    (8, ValueError, "action 8 is outside 0..7"),
    (3.5, TypeError, "action 3.5 (float) is not an int"),
    (3.0, TypeError, "action 3.0 (float) is not an int"),
    (None, TypeError, "action None (NoneType) is not an int"),
    ("N", TypeError, "action 'N' (str) is not an int"),
    (True, TypeError, "is a bool"),
    (np.array([1, 2]), TypeError, "array of shape (2,)"),
    (np.float32(1), TypeError, "is not an int"),
    (2**70, ValueError, "is outside 0..7"),
])
def test_a_bad_action_names_the_agent_the_value_and_what_is_allowed(env, bad, kind, words):
    state = env.state().copy()
    with pytest.raises(kind) as e:
        env.step({"robot_0": 1, "robot_1": bad})
    assert "robot_1" in str(e.value) and words in str(e.value) and "0..7" in str(e.value)
    # Nothing was stepped: the state is the same and the episode goes on.
    assert env.steps == 0 and env.state().tobytes() == state.tobytes()
    env.step({"robot_0": 1, "robot_1": 2})
    assert env.steps == 1


def test_numpy_integers_and_zero_d_integer_arrays_are_actions(env):
    _, _, _, _, a = env.step({"robot_0": np.int64(4), "robot_1": np.uint8(0)})
    _, _, _, _, b = env.step({"robot_0": np.array(0), "robot_1": np.int32(4)})
    assert env.steps == 2


def test_missing_and_unknown_agents_are_named(env):
    with pytest.raises(ValueError, match="no action for robot_1"):
        env.step({"robot_0": 1})
    with pytest.raises(ValueError, match=r"unknown agent\(s\) 'robot_9'.*robot_0..robot_1"):
        env.step({"robot_0": 1, "robot_1": 1, "robot_9": 1})
    with pytest.raises(ValueError, match="unknown agent"):
        env.step({0: 1, "robot_1": 1})
    with pytest.raises(TypeError, match="must be a dict"):
        env.step([1, 1])
    with pytest.raises(KeyError, match="unknown agent 'robot_2'"):
        env.observation_space("robot_2")
    assert env.steps == 0


def test_step_before_reset_and_after_the_end(small_map):
    e = railsan.env.parallel_env(robots=1, map=small_map, max_steps=2)
    with pytest.raises(RuntimeError, match="before reset"):
        e.step({"robot_0": 0})
    with pytest.raises(RuntimeError, match="before reset"):
        e.state()
    e.reset(seed=1)
    e.step({"robot_0": 0})
    e.step({"robot_0": 0})
    assert e.agents == []
    with pytest.raises(RuntimeError, match=r"the episode is over \(after step 2, the step limit\).*reset"):
        e.step({"robot_0": 0})
    e.reset(seed=1)
    e.step({"robot_0": 0})  # and a reset makes it usable again


def test_config_errors_are_the_command_lines(small_map):
    with pytest.raises(railsan.ConfigError, match="unknown key 'spreading.nope'; known keys: .*spreading.period_steps"):
        railsan.env.parallel_env(map=small_map, overrides={"spreading.nope": 1})
    with pytest.raises(railsan.ConfigError, match=r"spreading.sigma_cells.*outside"):
        railsan.env.parallel_env(map=small_map, overrides=["spreading.sigma_cells=-1"])
    with pytest.raises(railsan.ConfigError, match="expected section.key=value"):
        railsan.env.parallel_env(map=small_map, overrides=["spreading.sigma_cells"])
    with pytest.raises(railsan.ConfigError, match="episode.max_steps"):
        railsan.env.parallel_env(map=small_map, max_steps=0)
    with pytest.raises(TypeError, match="max_steps must be an int"):
        railsan.env.parallel_env(map=small_map, max_steps=2.5)
    with pytest.raises(TypeError, match="overrides"):
        railsan.env.parallel_env(map=small_map, overrides="spreading.period_steps=3")
    with pytest.raises(TypeError, match="overrides: the value of 'spreading.period_steps'"):
        railsan.env.parallel_env(map=small_map, overrides={"spreading.period_steps": [3]})
    assert issubclass(railsan.ConfigError, ValueError)


def test_a_config_file_that_does_not_load_is_named(tmp_path, small_map):
    bad = tmp_path / "bad.yaml"
    bad.write_text("spreading:\n  period_steps: [1, 2\n")
    with pytest.raises(railsan.ConfigError, match="bad.yaml"):
        railsan.env.parallel_env(map=small_map, config=str(bad))
    with pytest.raises(railsan.ConfigError, match="missing.yaml"):
        railsan.env.parallel_env(map=small_map, config=str(tmp_path / "missing.yaml"))
    good = tmp_path / "good.yaml"
    good.write_text("episode:\n  max_steps: 9\n")
    assert railsan.env.parallel_env(map=small_map, config=good).spec.max_steps == 9


def test_maps_that_do_not_load_are_named(tmp_path):
    with pytest.raises(railsan.MapError, match="nowhere.yaml"):
        railsan.env.parallel_env(map=str(tmp_path / "nowhere.yaml"))
    broken = tmp_path / "broken.yaml"
    broken.write_text("image: missing.pgm\nresolution: 1.0\norigin: [0, 0, 0]\nnegate: 0\n"
                      "occupied_thresh: 0.65\nfree_thresh: 0.196\n")
    with pytest.raises(railsan.MapError, match="broken.yaml"):
        railsan.env.parallel_env(map=broken)
    with pytest.raises(TypeError, match="map must be a path"):
        railsan.env.parallel_env(map=42)
    with pytest.raises(railsan.MapError, match="is a folder, not a map file"):
        railsan.env.parallel_env(map=tmp_path)
    garbage = tmp_path / "garbage.yaml"
    garbage.write_bytes(bytes(range(256)) * 4)
    with pytest.raises(railsan.MapError, match="garbage.yaml"):
        railsan.env.parallel_env(map=garbage)


def test_team_sizes_outside_the_station_are_refused(tmp_path):
    from conftest import write_station
    tiny = write_station(str(tmp_path), 2, 2, name="tiny")
    with pytest.raises(ValueError, match="robots = 5: the station 'tiny' has only 4 free cells"):
        railsan.env.parallel_env(robots=5, map=tiny)
    assert railsan.env.parallel_env(robots=4, map=tiny).max_num_agents == 4
    for bad in (0, -3, 255):
        with pytest.raises(ValueError, match=f"robots = {bad} is outside 1..254"):
            railsan.env.parallel_env(robots=bad, map=tiny)
    for bad in (2.0, "2", None, True):
        with pytest.raises(TypeError, match="robots must be an int"):
            railsan.env.parallel_env(robots=bad, map=tiny)


def test_other_arguments_are_checked(small_map):
    with pytest.raises(ValueError, match="observation 'pixels' is not one of: window, full"):
        railsan.env.parallel_env(map=small_map, observation="pixels")
    with pytest.raises(ValueError, match="render_mode 'human' is not one of"):
        railsan.env.parallel_env(map=small_map, render_mode="human")
    with pytest.raises(TypeError, match="unknown argument"):
        railsan.env.parallel_env(map=small_map, robtos=2)
    e = railsan.env.parallel_env(map=small_map)
    for bad in (-1, 2**64, 1.5, "1", True):
        with pytest.raises((TypeError, ValueError), match="seed"):
            e.reset(seed=bad)
    e.reset(seed=2**64 - 1)  # the largest seed is fine
    with pytest.raises(TypeError, match="options"):
        e.reset(options=[1])


def test_vector_env_misuse(small_map):
    with pytest.raises(ValueError, match="num_envs = 0 is outside 1..4096"):
        railsan.env.vector_env(0, map=small_map)
    with pytest.raises(TypeError, match="num_envs must be an int"):
        railsan.env.vector_env(2.0, map=small_map)
    with pytest.raises(ValueError, match="threads = 0 is outside 1..64"):
        railsan.env.vector_env(2, map=small_map, threads=0)
    v = railsan.env.vector_env(3, robots=2, map=small_map, threads=2)
    with pytest.raises(RuntimeError, match="before reset"):
        v.step(np.zeros((3, 2), np.int64))
    v.reset(seed=1)
    with pytest.raises(ValueError, match=r"shape \(num_envs, robots\) = \(3, 2\), not \(2, 3\)"):
        v.step(np.zeros((2, 3), np.int64))
    with pytest.raises(TypeError, match="integer array"):
        v.step(np.zeros((3, 2), np.float32))
    with pytest.raises(TypeError, match="integer array"):
        v.step(np.zeros((3, 2), bool))
    bad = np.zeros((3, 2), np.int64)
    bad[2, 1] = 9
    with pytest.raises(ValueError, match="env 2, robot_1: action 9 is outside 0..7"):
        v.step(bad)
    bad[2, 1] = -1
    with pytest.raises(ValueError, match="env 2, robot_1: action -1 is outside 0..7"):
        v.step(bad)
    # Unsigned values past int64 are named as they are, not wrapped into negative ones.
    huge = np.zeros((3, 2), np.uint64)
    huge[1, 0] = 2**64 - 1
    with pytest.raises(ValueError, match="env 1, robot_0: action 18446744073709551615 is outside 0..7"):
        v.step(huge)
    with pytest.raises(TypeError, match="not of dtype timedelta64"):
        v.step(np.zeros((3, 2), "m8[s]"))
    with pytest.raises(TypeError, match="not a masked array"):
        v.step(np.ma.masked_array(np.zeros((3, 2), np.int64), mask=[[0, 1], [0, 0], [0, 0]]))
    with pytest.raises(TypeError, match="not of dtype object"):
        v.step(np.array([[0, 1], [2, 3], [4, "5"]], dtype=object))
    _, _, _, _, infos = v.step(np.zeros((3, 2), np.uint8))  # any integer dtype in range is fine
    assert list(infos["step"]) == [1, 1, 1]  # the refused steps stepped nothing


def test_the_default_thread_count_stays_in_range_on_big_machines(small_map, monkeypatch):
    monkeypatch.setattr(os, "cpu_count", lambda: 128)
    assert railsan.env.vector_env(100, robots=1, map=small_map).threads == 64
    monkeypatch.setattr(os, "cpu_count", lambda: None)
    assert railsan.env.vector_env(5, robots=1, map=small_map).threads == 1


def test_seed_helpers_and_limits_name_the_value():
    with pytest.raises(ValueError, match="run_seed = -1 is outside 0..18446744073709551615"):
        railsan.episode_seed(-1, 1)
    with pytest.raises(ValueError, match=r"episode = 0 is outside 1\.\."):
        railsan.episode_seed(5, 0)
    with pytest.raises(ValueError, match="episode = 2147483648 is outside"):
        railsan.episode_seed(5, 2**31)
    with pytest.raises(TypeError, match="episode must be an int"):
        railsan.episode_seed(5, 1.0)
    with pytest.raises(ValueError, match="agent = 254 is outside 0..253"):
        railsan.agent_seed(1, 254)
    assert railsan.episode_seed(np.uint64(2**64 - 1), 3) == railsan.episode_seed(2**64 - 1, 3)
    # A step limit past any integer type is the config's own message, as for any other value.
    for value in (2**63, 0):
        with pytest.raises(railsan.ConfigError, match="episode.max_steps"):
            railsan.env.parallel_env(robots=2, max_steps=value)
    env = railsan.env.parallel_env(robots=2)
    with pytest.raises(KeyError, match=r"unknown agent \[1\]"):
        env.observation_space([1])


def test_policies_and_teams_misuse(tmp_path, small_map):
    with pytest.raises(ValueError, match="unknown policy 'greedyy'; the fixed policies are: random, greedy"):
        railsan.policies.make("greedyy")
    with pytest.raises(ValueError, match="dqn learns"):
        railsan.policies.make("dqn")
    e = railsan.env.parallel_env(robots=2, map=small_map)
    with pytest.raises(RuntimeError, match="before the environment's reset"):
        railsan.policies.make("greedy").act(e)
    with pytest.raises(TypeError, match="railsan.env.parallel_env"):
        railsan.policies.make("greedy").act("env")
    with pytest.raises(ValueError, match="not a team folder"):
        railsan.teams.load(tmp_path)
    (tmp_path / "team.json").write_text("{not json")
    with pytest.raises(ValueError, match="team.json: not a valid team file"):
        railsan.teams.load(tmp_path)
    shipped = railsan.teams.shipped(2)
    team = railsan.teams.load(shipped)
    e4 = railsan.env.parallel_env(robots=4)
    e4.reset(seed=1)
    with pytest.raises(ValueError, match="is a team of 2 robot"):
        team.act(e4)
    with pytest.raises(ValueError, match="no shipped team of 3 robot"):
        railsan.teams.shipped(3)


def test_a_corrupt_checkpoint_is_named(tmp_path):
    import shutil
    shipped = railsan.teams.shipped(2)
    copy = tmp_path / "team"
    shutil.copytree(shipped, copy)
    ckpt = copy / "agent-1.ckpt"
    data = bytearray(ckpt.read_bytes())
    data[len(data) // 2] ^= 0xFF
    ckpt.write_bytes(bytes(data))
    team = railsan.teams.load(copy)
    e = railsan.env.parallel_env(robots=2)
    e.reset(seed=1)
    with pytest.raises(railsan.CheckpointError, match="agent-1.ckpt"):
        team.act(e)
    os.remove(copy / "agent-0.ckpt")
    with pytest.raises(ValueError, match="robot 0 has no checkpoint"):
        railsan.teams.load(copy)
