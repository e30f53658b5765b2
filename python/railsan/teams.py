"""Trained teams (a `railsan train` team folder, or a shipped one in teams/), acting greedily as
`railsan eval` plays them.

    team = railsan.teams.load(railsan.teams.shipped(2))      # teams/termini-fast-2r
    env = railsan.env.parallel_env(robots=team.robots)
    env.reset(seed=railsan.episode_seed(1000003, 1))          # episode 1 of `railsan eval`
    while env.agents:
        env.step(team.act(env))
"""
import os

from . import _core
from .policies import Controller


class Team(Controller):
    """A team folder's learners: robot k from agent-<k>.ckpt, of the preset team.json names."""

    def __init__(self, path, description):
        self.path = path
        self.preset = description["preset"]
        self.robots = description["robots"]
        self.station = description["station"]
        self.episodes = description["episodes"]
        super().__init__("dqn", self._bind)

    def _bind(self, spec):
        if spec.robots != self.robots:
            raise ValueError(f"{self.path} is a team of {self.robots} robot(s); the environment has {spec.robots}")
        return _core.PolicyTeam.trained(self.path, self.preset, spec)

    def __repr__(self):
        return (f"<railsan team {self.path}: {self.robots} '{self.preset}' robot(s) trained on {self.station!r} "
                f"for {self.episodes} episode(s)>")


def load(path):
    """The team in folder `path`. Raises ValueError naming the file when it is not a team folder or its
    team.json is broken, railsan.CheckpointError when a robot's checkpoint cannot be read (on first act)."""
    if not isinstance(path, (str, os.PathLike)):
        raise TypeError(f"a team is a folder path, not {path!r}")
    path = os.fspath(path)
    description = _core.read_team(path)
    if description["heterogeneous"]:
        raise ValueError(f"{path}: a heterogeneous team (robots of their own footprints or speeds) cannot be played "
                         "from Python yet")
    team = Team(path, description)
    for k in range(team.robots):
        ckpt = os.path.join(path, f"agent-{k}.ckpt")
        if not os.path.isfile(ckpt):
            raise ValueError(f"{path}: robot {k} has no checkpoint ({ckpt} is missing)")
    return team


def shipped(robots, station="termini"):
    """The folder of the shipped team that `railsan run --robots N` plays on `station` (teams/<station>-fast-<N>r)."""
    if isinstance(robots, bool) or not isinstance(robots, int):
        raise TypeError(f"robots must be an int, not {robots!r}")
    path = os.path.join(_core.data_dir(), "teams", f"{station}-fast-{robots}r")
    if not os.path.isfile(os.path.join(path, "team.json")):
        have = sorted(d for d in os.listdir(os.path.join(_core.data_dir(), "teams")) if d.endswith("r"))
        raise ValueError(f"no shipped team of {robots} robot(s) for {station!r}; shipped: {', '.join(have)}")
    return path
