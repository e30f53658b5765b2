"""The observation and action spaces of railsan's environments.

When gymnasium is importable, `Box` and `Discrete` are gymnasium.spaces' own classes (what
PettingZoo, RLlib and most training code check against). Debian has no gymnasium, so without it
they are the small classes below, which offer what PettingZoo's API tests and common training code
use of a space: `shape`, `dtype`, `n` and `start`, `low` and `high`, `sample()`, `seed()`,
`contains()` (and `in`), `np_random`, equality and a readable repr. `GYMNASIUM` says which.
"""
import numpy as np

try:  # pragma: no cover - depends on the machine
    import gymnasium.spaces as _gym_spaces
except ImportError:  # pragma: no cover
    _gym_spaces = None

GYMNASIUM = _gym_spaces is not None


class Space:
    """What both spaces share: a dtype, a shape and a seedable random generator."""

    def __init__(self, shape, dtype, seed=None):
        self._shape = tuple(shape)
        self.dtype = np.dtype(dtype)
        self._np_random = None
        if seed is not None:
            self.seed(seed)

    @property
    def shape(self):
        return self._shape

    @property
    def np_random(self):
        if self._np_random is None:
            self.seed()
        return self._np_random

    def seed(self, seed=None):
        """Seeds sample(); returns the seeds used, as gymnasium does."""
        if seed is not None and (isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0):
            raise ValueError(f"a space's seed must be a non-negative int, not {seed!r}")
        seq = np.random.SeedSequence(None if seed is None else int(seed))
        self._np_random = np.random.Generator(np.random.PCG64(seq))
        return [int(seq.entropy)]

    def __contains__(self, x):
        return self.contains(x)


class Discrete(Space):
    """The integers start, ..., start + n - 1."""

    def __init__(self, n, seed=None, start=0):
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n <= 0:
            raise ValueError(f"Discrete needs a positive integer n, not {n!r}")
        self.n = np.int64(n)
        self.start = np.int64(start)
        super().__init__((), np.int64, seed)

    def sample(self, mask=None):
        if mask is not None:
            mask = np.asarray(mask, dtype=np.int8)
            if mask.shape != (int(self.n),):
                raise ValueError(f"a mask of Discrete({self.n}) has the shape ({self.n},), not {mask.shape}")
            allowed = np.flatnonzero(mask)
            if allowed.size == 0:
                return self.start
            return np.int64(self.start + self.np_random.choice(allowed))
        return np.int64(self.start + self.np_random.integers(int(self.n)))

    def contains(self, x):
        if isinstance(x, bool):
            return False
        if isinstance(x, (int, np.integer)):
            v = int(x)
        elif isinstance(x, np.ndarray) and x.shape == () and np.issubdtype(x.dtype, np.integer):
            v = int(x)
        else:
            return False
        return int(self.start) <= v < int(self.start + self.n)

    def __repr__(self):
        return f"Discrete({self.n})" if self.start == 0 else f"Discrete({self.n}, start={self.start})"

    def __eq__(self, other):
        return isinstance(other, Discrete) and self.n == other.n and self.start == other.start

    def __hash__(self):
        return hash(("Discrete", int(self.n), int(self.start)))


class Box(Space):
    """Arrays of a shape and dtype with every element in [low, high]."""

    def __init__(self, low, high, shape, dtype=np.float32, seed=None):
        super().__init__(shape, dtype, seed)
        self.low = np.full(self.shape, low, dtype=self.dtype)
        self.high = np.full(self.shape, high, dtype=self.dtype)
        if np.any(self.low > self.high):
            raise ValueError("Box: low is above high")

    def sample(self, mask=None):
        if mask is not None:
            raise ValueError("Box.sample takes no mask")
        u = self.np_random.uniform(self.low, self.high, size=self.shape)
        return u.astype(self.dtype)

    def contains(self, x):
        if not isinstance(x, np.ndarray):
            try:
                x = np.asarray(x, dtype=self.dtype)
            except (TypeError, ValueError):
                return False
        return bool(x.shape == self.shape and np.can_cast(x.dtype, self.dtype)
                    and np.all(x >= self.low) and np.all(x <= self.high))

    def __repr__(self):
        return f"Box({self.low.min()}, {self.high.max()}, {self.shape}, {self.dtype})"

    def __eq__(self, other):
        return (isinstance(other, Box) and self.shape == other.shape and self.dtype == other.dtype
                and np.array_equal(self.low, other.low) and np.array_equal(self.high, other.high))

    def __hash__(self):
        return hash(("Box", self.shape, str(self.dtype)))


def discrete(n):
    """gymnasium.spaces.Discrete(n) when gymnasium is there, else railsan's Discrete."""
    return _gym_spaces.Discrete(n) if GYMNASIUM else Discrete(n)


def box(low, high, shape, dtype=np.float32):
    """gymnasium.spaces.Box when gymnasium is there, else railsan's Box."""
    return _gym_spaces.Box(low, high, shape, dtype) if GYMNASIUM else Box(low, high, shape, dtype)
