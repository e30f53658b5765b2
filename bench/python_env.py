#!/usr/bin/python3
"""Robot-steps per second of railsan's environment, side by side in interleaved rounds (docs/python.md):

  sim       the C++ simulation stepped from C++ (as railsan-bench-sim does), uniformly random actions
  sim+obs   the same, every robot's observation encoded after each step
  parallel  railsan.env.parallel_env stepped from Python with random actions (dicts in, dicts out)
  vector-1  railsan.env.vector_env(num_envs) on 1 thread, random action arrays
  vector-2  the same on 2 threads

Each round measures every form once, for about `--seconds` each, in the order above; the report gives
each form's median over rounds and the medians of the per-round ratios parallel/sim, parallel/sim+obs
and vector-2/vector-1.
"""
import argparse
import statistics
import time

import numpy as np

import railsan
from railsan import _core


def parallel_rate(env, seconds, rng):
    steps = 0
    env.reset(seed=int(rng.integers(2**62)))
    agents = env.possible_agents
    start = time.perf_counter()
    while True:
        for _ in range(50):
            if not env.agents:
                env.reset(seed=int(rng.integers(2**62)))
            a = rng.integers(0, 8, len(agents))
            env.step({ag: int(a[k]) for k, ag in enumerate(agents)})
            steps += 1
        elapsed = time.perf_counter() - start
        if elapsed >= seconds:
            return steps * len(agents) / elapsed


def vector_rate(venv, seconds, rng):
    venv.reset(seed=int(rng.integers(2**62)))
    shape = (venv.num_envs, len(venv.possible_agents))
    steps = 0
    start = time.perf_counter()
    while True:
        for _ in range(10):
            venv.step(rng.integers(0, 8, shape))
            steps += 1
        elapsed = time.perf_counter() - start
        if elapsed >= seconds:
            return steps * shape[0] * shape[1] / elapsed


def sim_rate(spec, seconds, observe, seed):
    steps = 500
    while True:
        start = time.perf_counter()
        rate = _core.bench_steps(spec, steps, seed, observe)
        if time.perf_counter() - start >= seconds:
            return rate
        steps *= 2


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--rounds", type=int, default=5)
    p.add_argument("--seconds", type=float, default=2.0)
    p.add_argument("--robots", type=int, default=4)
    p.add_argument("--num-envs", type=int, default=8)
    p.add_argument("--map", default=None)
    p.add_argument("--observation", default="window")
    args = p.parse_args()

    env = railsan.env.parallel_env(robots=args.robots, map=args.map, observation=args.observation)
    spec = env.spec
    vectors = {t: railsan.env.vector_env(args.num_envs, robots=args.robots, map=args.map,
                                         observation=args.observation, threads=t) for t in (1, 2)}
    rng = np.random.default_rng(1)
    forms = ["sim", "sim+obs", "parallel", "vector-1", "vector-2"]
    rates = {f: [] for f in forms}
    print(f"python_env: {spec.station} {spec.rows}x{spec.cols}, {args.robots} robots, '{args.observation}' "
          f"observations {env.observation_space('robot_0').shape}, vector_env of {args.num_envs}, "
          f"{args.rounds} rounds of {args.seconds} s each")
    for r in range(args.rounds):
        rates["sim"].append(sim_rate(spec, args.seconds, False, r + 1))
        rates["sim+obs"].append(sim_rate(spec, args.seconds, True, r + 1))
        rates["parallel"].append(parallel_rate(env, args.seconds, rng))
        rates["vector-1"].append(vector_rate(vectors[1], args.seconds, rng))
        rates["vector-2"].append(vector_rate(vectors[2], args.seconds, rng))
        print("round {}: ".format(r + 1) + ", ".join(f"{f} {rates[f][-1]:,.0f}" for f in forms), flush=True)
    print("\nrobot-steps per second, median (min - max) over rounds:")
    for f in forms:
        print(f"  {f:9s} {statistics.median(rates[f]):>12,.0f}  ({min(rates[f]):,.0f} - {max(rates[f]):,.0f})")
    ratio = lambda a, b: statistics.median(x / y for x, y in zip(rates[a], rates[b]))
    print("median of the per-round ratios:")
    print(f"  parallel / sim       {ratio('parallel', 'sim'):.3f}   (goal >= 0.7)")
    print(f"  parallel / sim+obs   {ratio('parallel', 'sim+obs'):.3f}")
    print(f"  vector-2 / vector-1  {ratio('vector-2', 'vector-1'):.3f}   (goal >= 1.7)")
    print(f"  vector-1 / sim+obs   {ratio('vector-1', 'sim+obs'):.3f}")


if __name__ == "__main__":
    main()
