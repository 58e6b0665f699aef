"""Ikaros's random modules (``UtilityModules/Randomizer``, ``UtilityModules/Noise``) and their generator."""
from __future__ import annotations

import numpy as np

from ikaros_py import Input, Output, Parameter, State, Transient

from .base import IkarosModule

_F32_BELOW_ONE = np.nextafter(np.float32(1), np.float32(0))


class IkarosUniform:
    """std::mt19937 seeded with ``seed`` and ``std::uniform_real_distribution<float>`` as libstdc++ draws.

    numpy's legacy ``RandomState(seed)`` is the same Mersenne Twister with the same
    seeding as ``std::mt19937(seed)``; libstdc++ makes a float in [0, 1) from one 32-bit
    draw (float(x) / 2**32, below 1) and returns r * (b - a) + a in float32, so a seeded
    Ikaros Randomizer's numbers are reproduced exactly. ``seed`` None: our run's generator.
    """

    _legacy = State(doc="the seeded Mersenne Twister (None: the run's generator is used)",
                    save="_save_legacy", load="_load_legacy")
    _saved = State(doc="the second value of the last polar-method pair, kept for the next draw, or None")
    _rng = Transient(doc="the module's own rng, whose state the kernel saves")

    def _save_legacy(self):
        if self._legacy is None:
            return None
        name, keys, pos, has_gauss, gauss = self._legacy.get_state()
        return {"keys": np.asarray(keys, np.uint32), "pos": int(pos), "has_gauss": int(has_gauss),
                "gauss": float(gauss)}

    def _load_legacy(self, data):
        if data is None or self._legacy is None:
            if (data is None) != (self._legacy is None):
                raise ValueError("the saved generator and this module's seed disagree (seeded or not)")
            return
        keys = np.asarray(data["keys"], np.uint32)
        if keys.shape != (624,):
            raise ValueError(f"the Mersenne Twister's state has 624 words, got shape {keys.shape}")
        self._legacy.set_state(("MT19937", keys, int(data["pos"]), int(data["has_gauss"]), float(data["gauss"])))

    def __init__(self, seed: int | None, rng: np.random.Generator):
        self._legacy = np.random.RandomState(seed) if seed is not None else None
        self._rng = rng
        self._saved = None

    def uniform(self, lo: float, hi: float, n: int) -> np.ndarray:
        if self._legacy is None:
            raw = self._rng.integers(0, 2**32, size=n, dtype=np.uint64).astype(np.uint32)
        else:
            raw = self._legacy.randint(0, 2**32, size=n, dtype=np.uint32)
        r = raw.astype(np.float32) / np.float32(4294967296.0)
        np.minimum(r, _F32_BELOW_ONE, out=r)
        return r * (np.float32(hi) - np.float32(lo)) + np.float32(lo)

    def normal(self, mean: float, stddev: float, n: int) -> np.ndarray:
        """Gaussian draws as libstdc++'s ``normal_distribution<float>`` makes them (seeded), else numpy's.

        libstdc++: Marsaglia's polar method in float, x, y = 2u - 1 from two canonical draws
        until 0 < x*x + y*y <= 1, both x*m and y*m with m = sqrt(-2 log(r2) / r2) used (y*m
        first, x*m kept for the next draw, also across ticks), then value * stddev + mean.
        """
        f32 = np.float32
        if self._legacy is None:
            return (self._rng.standard_normal(n) * stddev + mean).astype(f32)
        if stddev == 0:
            return np.full(n, mean, f32)
        out = np.empty(n, f32)
        for i in range(n):
            if self._saved is not None:
                z, self._saved = self._saved, None
            else:
                while True:
                    x = f32(float(f32(2) * self._canonical()) - 1.0)    # float * float, then - 1.0 in double
                    y = f32(float(f32(2) * self._canonical()) - 1.0)
                    r2 = f32(x * x) + f32(y * y)
                    if 0.0 < r2 <= 1.0:
                        break
                m = f32(np.sqrt(f32(f32(-2) * f32(np.log(float(r2)))) / r2))
                self._saved = f32(x * m)
                z = f32(y * m)
            out[i] = f32(z * f32(stddev)) + f32(mean)
        return out

    def _canonical(self) -> np.float32:
        """One libstdc++ generate_canonical<float>: float(x) / 2**32 of one 32-bit draw, below 1."""
        r = np.float32(self._legacy.randint(0, 2**32, dtype=np.uint32)) / np.float32(4294967296.0)
        return _F32_BELOW_ONE if r >= 1 else r


def _bounds(a: float, b: float):
    lo, hi = min(a, b), max(a, b)
    if not (np.isfinite(lo) and np.isfinite(hi) and np.isfinite(np.float32(hi) - np.float32(lo))):
        return None
    return lo, hi


def _size_shape(module):
    """the shape in parameter size"""
    return tuple(int(v) for v in module.size)


class Randomizer(IkarosModule):
    """Uniform random numbers in [min, max) each tick (Ikaros ``UtilityModules/Randomizer``).

    ``seed`` >= 0 gives Ikaros's very numbers (its std::mt19937 and libstdc++'s float
    draw, see IkarosUniform); -1 (Ikaros: a nondeterministic seed) draws from this run's
    seeded generator instead, so a run repeats. min and max may come in either order.
    """

    size = Parameter(default=[2, 3], type="list", items="int", doc="shape of the output ('2,3' in Ikaros)")
    min = Parameter(default=0.0, doc="lower bound of the output")
    max = Parameter(default=1.0, doc="upper bound of the output")
    seed = Parameter(default=-1, min=-1, doc="random seed; -1 draws from the run's seeded generator")
    OUTPUT = Output(shape=_size_shape, doc="the random values")
    _gen = State(doc="the number generator (Ikaros's own when seeded)")

    def init(self):
        self._bounds = _bounds(self.min, self.max)
        if self._bounds is None:
            raise self.parameter_error("min", "and max: Randomizer: bounds must form a finite representable range.")
        self._gen = IkarosUniform(self.seed if self.seed >= 0 else None, self.rng)
        self._flat = self.OUTPUT.reshape(-1)

    def tick(self):
        self._bounds = _bounds(self.min, self.max) or self._bounds
        self._flat[:] = self._gen.uniform(*self._bounds, self._flat.size)


class Noise(IkarosModule):
    """OUTPUT = INPUT + random noise, element by element (Ikaros ``UtilityModules/Noise``).

    ``type`` uniform: noise in [min, max) (seed >= 0: Ikaros's very numbers, as Randomizer);
    gaussian: mean and stddev (seed >= 0: libstdc++'s polar method on the same generator, as Ikaros;
    -1: numpy's normal draws from the run's generator).
    """

    type = Parameter(default="uniform", type="str", choices=("uniform", "gaussian"), doc="noise distribution")
    min = Parameter(default=-0.1, doc="minimum value for uniform noise")
    max = Parameter(default=0.1, doc="maximum value for uniform noise")
    mean = Parameter(default=0.0, doc="mean for gaussian noise")
    stddev = Parameter(default=0.1, min=0.0, doc="standard deviation for gaussian noise")
    seed = Parameter(default=-1, min=-1, doc="random seed; -1 draws from the run's seeded generator")
    INPUT = Input(doc="input values")
    _gen = State(doc="the number generator (Ikaros's own when seeded)")
    OUTPUT = Output(shape="INPUT", doc="input with random noise added element-wise")

    def init(self):
        self._bounds = _bounds(self.min, self.max)
        if self._bounds is None and self.type == "uniform":
            raise self.parameter_error("min", "and max: Noise: uniform bounds must form a finite representable range.")
        self._gen = IkarosUniform(self.seed if self.seed >= 0 else None, self.rng)
        self._x = self.INPUT.reshape(-1)
        self._y = self.OUTPUT.reshape(-1)

    def tick(self):
        x = self._x.astype(np.float32)
        if self.type == "gaussian":
            self._y[:] = x + self._gen.normal(self.mean, self.stddev, x.size)
        else:
            self._bounds = _bounds(self.min, self.max) or self._bounds
            self._y[:] = x + self._gen.uniform(*self._bounds, x.size)
