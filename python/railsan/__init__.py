"""railsan from Python: the paper's station as a PettingZoo-style parallel environment.

    import railsan
    env = railsan.env.parallel_env(robots=4)
    observations, infos = env.reset(seed=1)

The rules, the observations and the policies are railsan's C++ core (railsan._core); this package
only gives them Python's shapes. docs/python.md describes the API.
"""
from . import _core
from ._core import CheckpointError, ConfigError, MapError
from . import spaces, env, policies, teams

__version__ = "0.1.0"
ACTION_NAMES = tuple(_core.ACTION_NAMES)


def _seed_arg(what, value, low, high):
    return env._check_int(what, value, low, high)


def episode_seed(run_seed, episode):
    """The seed of episode `episode` (1, 2, ...) of a run of seed `run_seed`, as `railsan run --seed` plays it."""
    return _core.episode_seed(_seed_arg("run_seed", run_seed, 0, 2**64 - 1), _seed_arg("episode", episode, 1, 2**31 - 1))


def agent_seed(episode_seed, agent):
    """The seed robot `agent` (0, 1, ...) of an episode of seed `episode_seed` starts its policy with."""
    return _core.agent_seed(_seed_arg("episode_seed", episode_seed, 0, 2**64 - 1), _seed_arg("agent", agent, 0, 253))


def data_dir():
    """The folder of the shipped data (maps/, teams/)."""
    return _core.data_dir()


def default_map():
    """The station every command plays without --map: Roma Termini."""
    return _core.default_map()


__all__ = ["env", "spaces", "policies", "teams", "ConfigError", "MapError", "CheckpointError", "episode_seed",
           "agent_seed", "data_dir", "default_map", "ACTION_NAMES"]
