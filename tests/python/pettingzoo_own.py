#!/usr/bin/python3
"""Runs PettingZoo's own conformance tests against railsan.env.parallel_env, from a copy of its public
repository (not installable from Debian, so neither the build nor CI uses it; tests/python/ holds our
own checks of the same invariants). docs/python.md says which versions passed.

    tests/python/pettingzoo_own.py --pettingzoo DIR --gymnasium DIR [--stub DIR]

DIR: folders holding the `pettingzoo` and `gymnasium` packages (e.g. `git archive 1.26.1 pettingzoo |
tar -x -C DIR` of each repository); --stub: a folder with any module they import that this machine
lacks (farama_notifications). PYTHONPATH must reach build/python.
"""
import argparse
import sys


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--pettingzoo", required=True)
    p.add_argument("--gymnasium", required=True)
    p.add_argument("--stub", default=None)
    args = p.parse_args()
    sys.path[:0] = [args.pettingzoo, args.gymnasium] + ([args.stub] if args.stub else [])

    import gymnasium
    import pettingzoo
    from pettingzoo.test import parallel_api_test, parallel_seed_test
    from pettingzoo.test.api_test import api_test
    from pettingzoo.utils.conversions import parallel_to_aec

    import railsan
    from railsan import spaces

    print(f"pettingzoo {pettingzoo.__version__}, gymnasium {gymnasium.__version__}, railsan spaces from gymnasium: {spaces.GYMNASIUM}")
    cases = [("window, Termini, 4 robots", dict(robots=4)),
             ("window, Termini, 2 robots, 60 steps", dict(robots=2, max_steps=60)),
             ("full, Termini, 3 robots, 30 steps", dict(robots=3, observation="full", max_steps=30))]
    for label, kwargs in cases:
        print(f"-- {label}")
        parallel_api_test(railsan.env.parallel_env(**kwargs), num_cycles=1000)
        parallel_seed_test(lambda: railsan.env.parallel_env(**kwargs), num_cycles=500)
        # The AEC view of it through PettingZoo's own converter, and its (stricter) AEC API test.
        api_test(parallel_to_aec(railsan.env.parallel_env(**kwargs)), num_cycles=1000, verbose_progress=False)
    print("pettingzoo_own: all passed")


if __name__ == "__main__":
    main()
