"""railsan's station as PettingZoo-style environments (docs/python.md).

    env = railsan.env.parallel_env(robots=4)            # PettingZoo's ParallelEnv surface
    obs, infos = env.reset(seed=1)
    while env.agents:
        actions = {a: env.action_space(a).sample() for a in env.agents}
        obs, rewards, terminations, truncations, infos = env.step(actions)

    venv = railsan.env.vector_env(8, robots=4)          # 8 episodes on C++ threads, batched arrays

Every rule is the C++ core's (railsan._core over common/sim): a step is the simulation's step, an
observation what the shipped learners see, a reward Eq. (2).
"""
import operator
import os
import warnings

import numpy as np

from . import _core
from . import spaces as _spaces

NAME = "railsan_v0"
_ACTIONS = "0..7 (" + ", ".join(f"{i} {n}" for i, n in enumerate(_core.ACTION_NAMES)) + ")"
_MAX_SEED = 2**64 - 1


def _check_int(what, value, low=None, high=None):
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise TypeError(f"{what} must be an int, not {value!r} ({type(value).__name__})")
    value = int(value)
    if (low is not None and value < low) or (high is not None and value > high):
        raise ValueError(f"{what} = {value} is outside {low}..{high}")
    return value


def _check_path(what, value):
    if value is None:
        return None
    if not isinstance(value, (str, os.PathLike)):
        raise TypeError(f"{what} must be a path (str or os.PathLike) or None, not {value!r} ({type(value).__name__})")
    return os.fspath(value)


def _override_text(key, value):
    if isinstance(value, (bool, np.bool_)):
        return f"{key}={'true' if value else 'false'}"
    if isinstance(value, (int, np.integer)):
        return f"{key}={int(value)}"
    if isinstance(value, (float, np.floating)):
        return f"{key}={float(value)!r}"
    if isinstance(value, str):
        return f"{key}={value}"
    raise TypeError(f"overrides: the value of {key!r} must be a number or a bool, not {value!r} ({type(value).__name__})")


def _overrides(overrides):
    """A dict {"section.key": value} or a list of "section.key=value" strings, as `--set` takes them."""
    if overrides is None:
        return []
    if isinstance(overrides, dict):
        out = []
        for key, value in overrides.items():
            if not isinstance(key, str):
                raise TypeError(f"overrides: a key must be a 'section.key' string, not {key!r}")
            out.append(_override_text(key, value))
        return out
    if isinstance(overrides, str) or not hasattr(overrides, "__iter__"):
        raise TypeError("overrides must be a dict {'section.key': value} or a list of 'section.key=value' strings, "
                        f"not {overrides!r}")
    out = []
    for item in overrides:
        if not isinstance(item, str):
            raise TypeError(f"overrides: {item!r} is not a 'section.key=value' string")
        out.append(item)
    return out


def _make_spec(robots, map, config, overrides, observation, max_steps):
    robots = _check_int("robots", robots, 1, 254)
    if not isinstance(observation, str):
        raise TypeError(f"observation must be 'window' or 'full', not {observation!r}")
    overrides = _overrides(overrides)
    if max_steps is not None:
        # As the override it is, so that any int gets the config's own range check and message.
        overrides.append(f"episode.max_steps={_check_int('max_steps', max_steps)}")
    return _core.make_spec(_check_path("map", map), _check_path("config", config), overrides, robots, observation,
                           None)


def _seed_value(seed):
    return _check_int("seed", seed, 0, _MAX_SEED)


class _Seeds:
    """Episode seeds: the one given to reset(), else the next of the sequence the last given seed began
    (from the OS's entropy when none was ever given)."""

    def __init__(self):
        self._rng = None

    def next(self, seed):
        if seed is not None:
            seed = _seed_value(seed)
            self._rng = np.random.Generator(np.random.PCG64(seed))
            return seed
        if self._rng is None:
            self._rng = np.random.Generator(np.random.PCG64())
        return int(self._rng.integers(0, 2**63))


def action_index(agent, value):
    """The action index of one agent's action: an int (or a numpy integer, or anything with __index__) in
    0..7; raises TypeError or ValueError naming the agent, the value and what is allowed."""
    if isinstance(value, (bool, np.bool_)):
        raise TypeError(f"{agent}: action {value!r} is a bool; an action is an int {_ACTIONS}")
    if isinstance(value, np.ndarray) and value.ndim > 0:
        raise TypeError(f"{agent}: action is an array of shape {value.shape}; an action is one int {_ACTIONS}")
    try:
        index = operator.index(value)
    except TypeError:
        raise TypeError(f"{agent}: action {value!r} ({type(value).__name__}) is not an int; an action is an int "
                        f"{_ACTIONS}") from None
    if not 0 <= index < len(_core.ACTION_NAMES):
        raise ValueError(f"{agent}: action {index} is outside {_ACTIONS}")
    return index


class ParallelEnv:
    """One episode at a time of k robots on a station: PettingZoo's ParallelEnv API (1.24-1.26).

    Agents are "robot_0" ... "robot_{k-1}"; all act at every step; the episode ends for all of them
    at once: `terminations` when the station reaches its goal clean fraction (98%), `truncations` at
    the step limit (400); `agents` is empty after that, until the next reset(). A station already at
    its goal when reset() begins it has no live agents at all: reset() returns ({}, {}).
    """

    metadata = {"name": NAME, "render_modes": ["rgb_array"], "is_parallelizable": True, "render_fps": 10}

    def __init__(self, robots=4, map=None, config=None, overrides=None, observation="window", max_steps=None,
                 render_mode=None, cell_px=4):
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode {render_mode!r} is not one of: None, 'rgb_array'")
        self.render_mode = render_mode
        self._cell_px = _check_int("cell_px", cell_px, 1, 32)
        self._spec = _make_spec(robots, map, config, overrides, observation, max_steps)
        self._core = _core.Env(self._spec)
        self.possible_agents = [f"robot_{k}" for k in range(self._spec.robots)]
        self._index = {a: k for k, a in enumerate(self.possible_agents)}
        self.agents = []
        shape = tuple(self._core.observation_shape)
        self.observation_spaces = {a: _spaces.box(0.0, 1.0, shape, np.float32) for a in self.possible_agents}
        self.action_spaces = {a: _spaces.discrete(len(_core.ACTION_NAMES)) for a in self.possible_agents}
        self.state_space = _spaces.box(0.0, float(self._spec.robots), tuple(self._core.state_shape), np.float32)
        self._seeds = _Seeds()
        self._closed = False

    # --- what PettingZoo's ParallelEnv offers -------------------------------------------------
    @property
    def unwrapped(self):
        return self

    @property
    def num_agents(self):
        return len(self.agents)

    @property
    def max_num_agents(self):
        return len(self.possible_agents)

    @property
    def spec(self):
        """The world: station, size, config values (railsan._core.Spec)."""
        return self._spec

    def observation_space(self, agent):
        return self.observation_spaces[self._agent(agent)]

    def action_space(self, agent):
        return self.action_spaces[self._agent(agent)]

    def reset(self, seed=None, options=None):
        """Begins an episode; returns (observations, infos). The same seed gives the same episode, bit for
        bit: `railsan run --seed S` plays episode e from seed railsan.episode_seed(S, e). Without a seed,
        the next one of the sequence the last seed began. `options` is accepted and not used."""
        if options is not None and not isinstance(options, dict):
            raise TypeError(f"options must be a dict or None, not {options!r}")
        self._core.reset(self._seeds.next(seed))
        self._closed = False
        if self._core.done:
            # The station is at its goal before anyone moved (no dirt was sown): an episode of no steps,
            # with no live agents and so no observations; step() says why.
            self.agents = []
            return {}, {}
        self.agents = list(self.possible_agents)
        return self._observations(), self._infos(None, None)

    def step(self, actions):
        """One action per live agent, as a dict; returns (observations, rewards, terminations, truncations,
        infos), each a dict by agent."""
        if not self._core.started:
            raise RuntimeError("step() before reset(): call reset() first")
        if not self.agents:
            raise RuntimeError(f"the episode is over (after step {self._core.steps}, "
                               f"{'the station is clean' if self._core.reached_goal else 'the step limit'}): "
                               "call reset() for a new one")
        if not isinstance(actions, dict):
            raise TypeError(f"actions must be a dict {{agent: action}}, not {type(actions).__name__}")
        unknown = [a for a in actions if a not in self._index]
        if unknown:
            raise ValueError(f"unknown agent(s) {', '.join(map(repr, unknown))}; the agents are "
                             f"{self.possible_agents[0]}..{self.possible_agents[-1]}")
        missing = [a for a in self.agents if a not in actions]
        if missing:
            raise ValueError(f"no action for {', '.join(missing)}: every live agent acts at every step")
        indices = [action_index(a, actions[a]) for a in self.possible_agents]
        rewards, cps, moved, done, reached = self._core.step(indices)
        agents = self.possible_agents
        observations = self._observations()
        reward = {a: rewards[k] for k, a in enumerate(agents)}
        terminations = {a: bool(done and reached) for a in agents}
        truncations = {a: bool(done and not reached) for a in agents}
        infos = self._infos(cps, moved)
        if done:
            self.agents = []
        return observations, reward, terminations, truncations, infos

    def state(self):
        """The global view for centralised training: (3, rows, cols) float32 — the priority map as the
        robots receive it, the free cells (1; obstacles 0), and the robots on each cell."""
        if not self._core.started:
            raise RuntimeError("state() before reset(): call reset() first")
        return self._core.state()

    def render(self):
        """With render_mode='rgb_array': the run folders' frame picture, an (H, W, 3) uint8 RGB array."""
        if self.render_mode is None:
            warnings.warn("render() without a render_mode: make the environment with render_mode='rgb_array'")
            return None
        if not self._core.started:
            raise RuntimeError("render() before reset(): call reset() first")
        return self._core.render(self._cell_px)

    def close(self):
        self._closed = True

    # --- railsan's own -----------------------------------------------------------------------
    @property
    def core(self):
        """The C++ environment (railsan._core.Env): what railsan.policies and railsan.teams act on."""
        return self._core

    @property
    def clean_fraction(self):
        return self._core.clean_fraction

    @property
    def priority_left(self):
        return self._core.priority_left

    @property
    def steps(self):
        return self._core.steps

    def __repr__(self):
        s = self._spec
        return (f"railsan.env.parallel_env(robots={s.robots}, station={s.station!r} {s.rows}x{s.cols}, "
                f"observation={s.observation!r}, max_steps={s.max_steps})")

    def _agent(self, agent):
        try:
            known = agent in self._index
        except TypeError:  # unhashable
            known = False
        if not known:
            raise KeyError(f"unknown agent {agent!r}; the agents are "
                           f"{self.possible_agents[0]}..{self.possible_agents[-1]}")
        return agent

    def _observations(self):
        batch = self._core.observations()
        return {a: batch[k] for k, a in enumerate(self.possible_agents)}

    def _infos(self, cps, moved):
        cells = self._core.cells
        common = {"clean_fraction": self._core.clean_fraction, "priority_left": self._core.priority_left,
                  "step": self._core.steps}
        infos = {}
        for k, a in enumerate(self.possible_agents):
            info = dict(common)
            info["cell"] = (int(cells[k, 0]), int(cells[k, 1]))
            if cps is not None:
                info["cleaned_priority"] = cps[k]
                info["moved"] = moved[k]
            infos[a] = info
        return infos


def parallel_env(robots=4, map=None, config=None, overrides=None, observation="window", max_steps=None,
                 render_mode=None, **kwargs):
    """A ParallelEnv of `robots` robots on a station (default: Roma Termini).

    map: a ROS map_server YAML file; config: a railsan YAML config; overrides: {"section.key": value} or
    ["section.key=value"] (`railsan config` lists the keys); observation: "window" (the `fast` learners'
    two-scale 21 x 21 window, 4 channels) or "full" (the paper's 2 x rows x cols state); max_steps: the
    episode's step limit (episode.max_steps); render_mode: None or "rgb_array"; cell_px: pixels a cell.
    """
    unknown = set(kwargs) - {"cell_px"}
    if unknown:
        raise TypeError(f"parallel_env() got unknown argument(s): {', '.join(sorted(unknown))}")
    return ParallelEnv(robots, map, config, overrides, observation, max_steps, render_mode, **kwargs)


class VectorEnv:
    """num_envs episodes stepped together in C++ threads (the GIL released), every field one array with
    the episodes along axis 0 and the agents along axis 1. A finished episode is begun again at once:
    its slot's `infos["reset"]` is True for that step, the observation is the new episode's first, and
    `infos["final_clean_fraction"]`, `["final_step"]`, `["final_priority_left"]` hold the finished one's."""

    def __init__(self, num_envs, robots=4, map=None, config=None, overrides=None, observation="window",
                 max_steps=None, threads=None):
        num_envs = _check_int("num_envs", num_envs, 1, 4096)
        if threads is None:
            threads = min(num_envs, os.cpu_count() or 1, 64)
        else:
            threads = _check_int("threads", threads, 1, 64)
        self._spec = _make_spec(robots, map, config, overrides, observation, max_steps)
        self._core = _core.VectorEnv(self._spec, num_envs, threads)
        self.num_envs = num_envs
        self.possible_agents = [f"robot_{k}" for k in range(self._spec.robots)]
        shape = tuple(self._core.observation_shape)
        self.single_observation_space = _spaces.box(0.0, 1.0, shape, np.float32)
        self.single_action_space = _spaces.discrete(len(_core.ACTION_NAMES))
        self._seeds = _Seeds()
        self._started = False

    @property
    def threads(self):
        return self._core.threads

    @property
    def spec(self):
        return self._spec

    def reset(self, seed=None):
        """Begins every slot's episodes; slot i plays railsan.episode_seed(derive(seed, i), 1, 2, ...)."""
        fields = self._core.reset(self._seeds.next(seed))
        self._started = True
        return fields.pop("observations"), self._infos(fields)

    def step(self, actions):
        """actions: an integer array (num_envs, robots) of indices 0..7; returns (observations, rewards,
        terminations, truncations, infos)."""
        if not self._started:
            raise RuntimeError("step() before reset(): call reset() first")
        shape = (self.num_envs, len(self.possible_agents))
        if isinstance(actions, np.ma.MaskedArray):
            raise TypeError("actions must be a plain integer array, not a masked array: every robot acts at every step")
        a = np.asarray(actions)
        if a.dtype.kind not in "iu":  # not bools, floats, timedeltas, objects
            raise TypeError(f"actions must be an integer array of shape {shape}, not of dtype {a.dtype}")
        if a.shape != shape:
            raise ValueError(f"actions must have the shape (num_envs, robots) = {shape}, not {a.shape}")
        bad = np.argwhere((a < 0) | (a >= len(_core.ACTION_NAMES)))
        if len(bad):
            i, k = (int(x) for x in bad[0])
            raise ValueError(f"env {i}, robot_{k}: action {int(a[i, k])} is outside {_ACTIONS}")
        fields = self._core.step(np.ascontiguousarray(a, dtype=np.int64))
        observations = fields.pop("observations")
        rewards = fields.pop("rewards")
        terminations = fields.pop("terminations")
        truncations = fields.pop("truncations")
        return observations, rewards, terminations, truncations, self._infos(fields)

    def close(self):
        pass

    @staticmethod
    def _infos(fields):
        fields.pop("rewards", None)
        fields.pop("terminations", None)
        fields.pop("truncations", None)
        return fields


def vector_env(num_envs, robots=4, map=None, config=None, overrides=None, observation="window", max_steps=None,
               threads=None):
    """num_envs episodes of parallel_env's world stepped together on `threads` C++ threads (default: as
    many as the machine has cores, at most num_envs)."""
    return VectorEnv(num_envs, robots, map, config, overrides, observation, max_steps, threads)
