"""One environment used from several Python threads at once: the calls take turns (each object has
its own lock, taken after the GIL is released) and nothing crashes, hangs or tears; different
environments on different threads run side by side and give what they give alone. And one
controller acting for several environments keeps each one's robots apart."""
import threading

import numpy as np
import pytest

import railsan


def run_threads(targets, seconds=60):
    errors = []

    def guard(f):
        def run():
            try:
                f()
            except BaseException as e:  # noqa: BLE001 - reported below
                errors.append(e)
        return run

    threads = [threading.Thread(target=guard(f)) for f in targets]
    for t in threads:
        t.start()
    for t in threads:
        t.join(seconds)
        assert not t.is_alive(), "a thread hung"
    if errors:
        raise errors[0]


def test_one_parallel_env_from_two_threads_takes_turns():
    # Termini: each call long enough (tens of microseconds without the GIL) for the threads to meet.
    env = railsan.env.parallel_env(robots=4)
    env.reset(seed=1)
    core = env.core

    def resetter():
        for s in range(300):
            core.reset(s)

    def stepper():
        seen = 0
        for _ in range(600):
            try:
                core.step([1, 2, 3, 4])
                seen += 1
            except RuntimeError:  # the episode was over: allowed, a turn of the other thread
                pass
            obs = core.observations()
            assert obs.shape == (4, 4, 21, 21) and np.isfinite(obs).all()
            cells = core.cells
            assert cells.shape == (4, 2)
        assert seen > 0

    def reader():
        for _ in range(600):
            state = core.state()
            assert state.shape == (3, 100, 172)
            assert 0.0 <= core.clean_fraction <= 1.0

    run_threads([resetter, stepper, reader])


def test_one_vector_env_from_two_threads_takes_turns(small_map):
    v = railsan.env.vector_env(8, robots=4, map=small_map, threads=2)
    v.reset(seed=1)
    counts = []

    def stepper():
        n = 0
        for _ in range(200):
            _, _, _, _, infos = v.step(np.ones((8, 4), np.int64))
            assert infos["step"].shape == (8,)
            n += 1
        counts.append(n)

    run_threads([stepper, stepper])
    assert counts == [200, 200]


def test_environments_on_threads_give_what_they_give_alone(small_map):
    def episode(seed):
        env = railsan.env.parallel_env(robots=3, map=small_map, max_steps=120)
        obs, _ = env.reset(seed=seed)
        rng = np.random.default_rng(seed)
        trace = [np.stack([obs[a] for a in env.possible_agents]).tobytes()]
        while env.agents:
            obs, rew, _, _, _ = env.step({a: int(rng.integers(8)) for a in env.agents})
            trace.append(np.stack([obs[a] for a in env.possible_agents]).tobytes() + repr(sorted(rew.items())).encode())
        return trace

    alone = {s: episode(s) for s in (11, 12, 13)}
    together = {}

    def play(s):
        return lambda: together.__setitem__(s, episode(s))

    run_threads([play(s) for s in (11, 12, 13)])
    assert together == alone


@pytest.mark.parametrize("name", ["random", "sweep", "greedy"])
def test_one_controller_for_two_environments_keeps_them_apart(small_map, name):
    def actions_of(envs_and_controllers, steps=40):
        out = {k: [] for k in range(len(envs_and_controllers))}
        for _ in range(steps):
            for k, (env, controller) in enumerate(envs_and_controllers):
                if env.agents:
                    a = controller.act(env)
                    out[k].append(a)
                    env.step(a)
        return out

    def two_envs():
        a = railsan.env.parallel_env(robots=2, map=small_map)
        b = railsan.env.parallel_env(robots=2, map=small_map)
        a.reset(seed=11)
        b.reset(seed=12)
        return a, b

    a, b = two_envs()
    shared = railsan.policies.make(name)
    interleaved = actions_of([(a, shared), (b, shared)])
    a, b = two_envs()
    separate = actions_of([(a, railsan.policies.make(name)), (b, railsan.policies.make(name))])
    assert interleaved == separate
