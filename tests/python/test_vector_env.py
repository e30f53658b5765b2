"""vector_env: the same episodes as parallel_envs stepped one by one (its slots' seeds as documented),
the same arrays on 1 and on 2 threads, and finished episodes begun again and said so."""
import numpy as np
import pytest

import railsan


M64 = 2**64 - 1


def mix64(x):
    """common/base/rng.h's mix64 (splitmix64's finaliser), written out independently."""
    x = (x + 0x9E3779B97F4A7C15) & M64
    x = ((x ^ (x >> 30)) * 0xBF58476D1CE4E5B9) & M64
    x = ((x ^ (x >> 27)) * 0x94D049BB133111EB) & M64
    return x ^ (x >> 31)


def slot_seed(seed, i):
    """base::derive_seed(seed, i): mix64(seed ^ mix64(i + 0x632be59bd9b4e019))."""
    return mix64(seed ^ mix64((i + 0x632BE59BD9B4E019) & M64))


def test_slot_seeds_are_derived_as_documented():
    # railsan.episode_seed(s, e) is derive_seed(s, e): the same function, so this checks slot_seed too.
    for s, e in [(0, 1), (1, 1), (7, 3), (2**64 - 1, 12)]:
        assert railsan.episode_seed(s, e) == slot_seed(s, e)


def test_the_batch_is_num_envs_parallel_envs_on_any_number_of_threads(small_map):
    n, k, steps = 5, 2, 25
    rng = np.random.default_rng(0)
    actions = rng.integers(0, 8, (steps, n, k))
    runs = []
    for threads in (1, 2):
        v = railsan.env.vector_env(n, robots=k, map=small_map, max_steps=100, threads=threads)
        assert v.threads == threads
        obs, infos = v.reset(seed=42)
        record = [(obs, infos)]
        for t in range(steps):
            record.append(v.step(actions[t]))
        runs.append(record)
    for a, b in zip(*runs):
        for x, y in zip(a, b):
            if isinstance(x, dict):
                assert x.keys() == y.keys()
                for key in x:
                    np.testing.assert_array_equal(x[key], y[key])
            else:
                assert x.tobytes() == y.tobytes()
    # Slot i is a parallel_env reset from episode_seed(derive_seed(42, i), 1), stepped with its actions.
    for i in range(n):
        env = railsan.env.parallel_env(robots=k, map=small_map, max_steps=100)
        obs, _ = env.reset(seed=railsan.episode_seed(slot_seed(42, i), 1))
        assert np.array_equal(np.stack([obs[a] for a in env.possible_agents]), runs[0][0][0][i])
        for t in range(steps):
            obs, rew, term, trunc, infos = env.step({a: int(actions[t, i, j]) for j, a in enumerate(env.possible_agents)})
            v_obs, v_rew, v_term, v_trunc, v_infos = runs[0][t + 1]
            assert np.stack([obs[a] for a in env.possible_agents]).tobytes() == v_obs[i].tobytes()
            assert [rew[a] for a in env.possible_agents] == list(v_rew[i])
            assert [infos[a]["cell"] for a in env.possible_agents] == [tuple(c) for c in v_infos["cell"][i]]
            assert infos["robot_0"]["clean_fraction"] == v_infos["clean_fraction"][i]
            assert v_infos["step"][i] == t + 1


def test_finished_episodes_are_begun_again_and_said_so(small_map):
    n, k, limit = 3, 2, 6
    v = railsan.env.vector_env(n, robots=k, map=small_map, max_steps=limit, threads=2)
    obs, infos = v.reset(seed=3)
    assert list(infos["episode"]) == [1, 1, 1] and not infos["reset"].any()
    zeros = np.zeros((n, k), np.int64)
    for t in range(1, limit):
        obs, rew, term, trunc, infos = v.step(zeros)
        assert not infos["reset"].any() and not trunc.any() and list(infos["step"]) == [t] * n
        assert np.isnan(infos["final_clean_fraction"]).all()
    last_clean = [railsan.env.parallel_env(robots=k, map=small_map, max_steps=limit) for _ in range(n)]
    finals = []
    for i, env in enumerate(last_clean):
        env.reset(seed=railsan.episode_seed(slot_seed(3, i), 1))
        for _ in range(limit):
            _, _, _, _, inf = env.step({a: 0 for a in env.possible_agents})
        finals.append(inf["robot_0"]["clean_fraction"])
    obs, rew, term, trunc, infos = v.step(zeros)  # the limit: every slot ends and begins its episode 2
    assert trunc.all() and not term.any() and infos["reset"].all()
    assert list(infos["final_step"]) == [limit] * n and list(infos["final_clean_fraction"]) == finals
    assert list(infos["episode"]) == [2] * n and list(infos["step"]) == [0] * n
    for i in range(n):
        env = railsan.env.parallel_env(robots=k, map=small_map, max_steps=limit)
        first, _ = env.reset(seed=railsan.episode_seed(slot_seed(3, i), 2))
        assert np.stack([first[a] for a in env.possible_agents]).tobytes() == obs[i].tobytes()
    obs, rew, term, trunc, infos = v.step(zeros)
    assert not infos["reset"].any() and list(infos["step"]) == [1] * n


def first_dirty_episode(station, overrides, seed):
    """The first episode e of a slot seeded `seed` that is not clean before its first step."""
    env = railsan.env.parallel_env(robots=2, map=station, overrides=overrides)
    for e in range(1, 65):
        obs, _ = env.reset(seed=railsan.episode_seed(seed, e))
        if env.agents:
            return e, np.stack([obs[a] for a in env.possible_agents])
    raise AssertionError("no dirty episode in 64")


def test_episodes_clean_before_their_first_step_are_skipped_and_counted(small_map):
    # About one cluster an episode on this station: many episodes begin with nothing to clean.
    sparse = {"clusters.probability": 0.002}
    n = 4
    for seed in range(1, 40):
        expected = [first_dirty_episode(small_map, sparse, slot_seed(seed, i)) for i in range(n)]
        if any(e > 1 for e, _ in expected):
            break
    else:
        raise AssertionError("no seed in 1..39 began with a clean episode: the station is not sparse enough")
    v = railsan.env.vector_env(n, robots=2, map=small_map, overrides=sparse, threads=2)
    obs, infos = v.reset(seed=seed)
    assert list(infos["episode"]) == [e for e, _ in expected]
    assert list(infos["step"]) == [0] * n and (infos["clean_fraction"] < 1.0).any()
    for i, (_, first) in enumerate(expected):
        assert obs[i].tobytes() == first.tobytes()
    v.step(np.zeros((n, 2), np.int64))  # and the batch steps on


def test_a_config_that_sows_no_dirt_is_refused_by_name(small_map):
    v = railsan.env.vector_env(2, robots=2, map=small_map, overrides={"clusters.probability": 0.0}, threads=1)
    with pytest.raises(ValueError, match=r"already clean when each of 1000 episodes in a row began"):
        v.reset(seed=1)


def test_a_station_clean_at_most_starts_still_steps_on(small_map):
    # About 2% of episodes here have any dirt at all, and each lasts one step: the auto-reset skips
    # the clean ones again and again, and the batch steps on without a refusal.
    v = railsan.env.vector_env(4, robots=1, map=small_map, max_steps=1, threads=2,
                               overrides={"clusters.probability": 0.0001})
    v.reset(seed=0)
    for _ in range(30):
        _, _, term, trunc, infos = v.step(np.zeros((4, 1), np.int64))
        assert (term | trunc).all() and infos["reset"].all()
    assert (infos["episode"] > 30).all()  # clean starts were counted
