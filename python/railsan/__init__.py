"""railsan from Python: the paper's station as a PettingZoo-style parallel environment.

    import railsan
    env = railsan.env.parallel_env(robots=4)
    observations, infos = env.reset(seed=1)

The rules, the observations and the policies are railsan's C++ core (railsan._core); this package
only gives them Python's shapes. docs/python.md describes the API.
"""
from . import _core
from ._core import CheckpointError, ConfigError, MapError, agent_seed, episode_seed
from . import spaces, env, policies, teams

__version__ = "0.1.0"
ACTION_NAMES = tuple(_core.ACTION_NAMES)


def data_dir():
    """The folder of the shipped data (maps/, teams/)."""
    return _core.data_dir()


def default_map():
    """The station every command plays without --map: Roma Termini."""
    return _core.default_map()


__all__ = ["env", "spaces", "policies", "teams", "ConfigError", "MapError", "CheckpointError", "episode_seed",
           "agent_seed", "data_dir", "default_map", "ACTION_NAMES"]
