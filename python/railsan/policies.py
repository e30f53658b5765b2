"""railsan's fixed policies (random, greedy, planner, sweep, lookahead) driving an environment's robots
from C++, each robot seeing what a railsan-agent sees: a seeded episode they drive is the one
`railsan run --runtime in-process --policy NAME` plays.

    env = railsan.env.parallel_env(robots=2)
    greedy = railsan.policies.make("greedy")
    obs, infos = env.reset(seed=railsan.episode_seed(1, 1))   # episode 1 of `railsan run --seed 1`
    while env.agents:
        env.step(greedy.act(env))
"""
import weakref

from . import _core


def names():
    """The fixed policies, in registration order."""
    return list(_core.fixed_policy_names())


class Controller:
    """Robots driven by C++ policies: act(env) gives every agent's action for env's current state. The
    policies restart (with the seeds the command line gives them) whenever env has begun a new episode.
    One controller may act for several environments: each has its own robots' policies (made on the
    controller's first act() for it), so interleaving them changes nothing of either's episode."""

    def __init__(self, name, make):
        self.name = name
        self._make = make
        self._teams = weakref.WeakKeyDictionary()  # env.core -> its robots' policies

    def act(self, env):
        core = _env_core(env)
        team = self._teams.get(core)
        if team is None:
            team = self._make(env.spec)
            self._teams[core] = team
        actions = team.act(core)
        return {f"robot_{k}": a for k, a in enumerate(actions)}

    def __repr__(self):
        return f"<railsan controller {self.name!r}>"


def _env_core(env):
    core = getattr(env, "core", None)
    if not isinstance(core, _core.Env):
        raise TypeError(f"act() takes a railsan.env.parallel_env, not {type(env).__name__}")
    if not core.started:
        raise RuntimeError("act() before the environment's reset(): call env.reset() first")
    return core


def make(name):
    """A fixed policy by name (names() lists them); a ValueError names them for any other."""
    if not isinstance(name, str):
        raise TypeError(f"a policy name is a string, one of {', '.join(names())}; not {name!r}")
    known = names()
    if name not in known:
        extra = " (dqn learns: load a trained team with railsan.teams.load)" if name == "dqn" else ""
        raise ValueError(f"unknown policy {name!r}{extra}; the fixed policies are: {', '.join(known)}")
    return Controller(name, lambda spec: _core.PolicyTeam.fixed(name, spec))
