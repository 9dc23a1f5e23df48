"""Engine-neutral models applied identically by every plant adapter.

* :class:`FrictionParams` / :func:`friction_torque`: Coulomb-viscous friction (2)
  ``F_i = f_c,i * tanh(qd_i / eps) + f_v,i * qd_i + f_o,i * tanh(qd_i / eps)``.
  The paper's ``f_o`` "compensates static friction at start-up"; we read it as a
  break-away increment that acts in the direction of motion (a constant offset
  torque that acts at rest would not be friction).  See docs/RECONSTRUCTION.md.
  ``eps`` (rad/s) smooths sgn: the friction is applied as an explicit torque, so
  its slope ``(f_c + f_o) / eps`` acts like a viscous gain that must satisfy
  ``dt (f_c + f_o) / (eps M_ii) < 1`` on every joint or the velocity flips sign
  each step (light wrist joints at 1 kHz).  The default 0.05 rad/s keeps the
  paper's scenarios well inside that bound.
* :class:`SensorParams` / :class:`ForceSensor`: six-axis F/T sensor model: white
  noise, quantisation to the resolution (0.05 N, the paper's sensor), sampling at
  the control rate, optional one-cycle delay (the paper's 1 ms UDP cycle).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from core._validate import as_float, as_vector, check_int, check_range
from core.errors import InvalidParameter

__all__ = ["FrictionParams", "friction_torque", "SensorParams", "ForceSensor"]


@dataclass(frozen=True)
class FrictionParams:
    """Joint friction (2).  Scalars apply to every joint."""

    f_c: object = 0.0
    f_v: object = 0.0
    f_o: object = 0.0
    eps: float = 0.05
    dof: int = 6

    def __post_init__(self) -> None:
        dof = check_int("dof", self.dof, 1, 64)
        for name in ("f_c", "f_v", "f_o"):
            v = as_vector(name, getattr(self, name), dof)
            check_range(name, v, lo=0.0, lo_open=False, original=getattr(self, name))
            object.__setattr__(self, name, v)
        eps = as_float("eps", self.eps)
        check_range("eps", eps, lo=0.0)
        object.__setattr__(self, "eps", eps)

    @classmethod
    def none(cls, dof: int = 6) -> FrictionParams:
        return cls(dof=dof)

    @classmethod
    def ur5_like(cls, dof: int = 6) -> FrictionParams:
        """Moderate harmonic-drive-like friction for the paper scenarios (ours, not the paper's).

        Chosen so that ``dt (f_c + f_o) / (eps M_ii) <= 0.6`` at dt = 1 ms for the
        smallest diagonal inertias of the project's arm (0.23, 1.0, 0.63, 0.034,
        0.052, 0.0013 kg m^2): the light last joint gets a small Coulomb term.
        """
        if dof != 6:
            return cls(f_c=0.5, f_v=0.2, f_o=0.05, dof=dof)
        return cls(f_c=[1.5, 1.5, 1.0, 0.3, 0.3, 0.03], f_v=[0.8, 0.8, 0.5, 0.15, 0.15, 0.01],
                   f_o=[0.3, 0.3, 0.2, 0.05, 0.05, 0.005], dof=dof)

    def explicit_stability_margin(self, M_diag, dt: float) -> np.ndarray:
        """``dt (f_c + f_o) / (eps M_ii) + dt f_v / M_ii`` per joint (must stay below 1)."""
        M_diag = np.asarray(M_diag, dtype=np.float64)
        return dt * (self.f_c + self.f_o) / (self.eps * M_diag) + dt * self.f_v / M_diag

    @property
    def is_zero(self) -> bool:
        return not (np.any(self.f_c) or np.any(self.f_v) or np.any(self.f_o))


def friction_torque(qd: np.ndarray, fp: FrictionParams, out: np.ndarray | None = None) -> np.ndarray:
    """Friction torque F(qd) of (2) (opposes motion when subtracted from tau)."""
    if out is None:
        out = np.empty_like(qd, dtype=np.float64)
    np.tanh(qd / fp.eps, out=out)
    out *= fp.f_c + fp.f_o
    out += fp.f_v * qd
    return out


@dataclass(frozen=True)
class SensorParams:
    """Force/torque sensor model.  ``resolution=0`` disables quantisation.

    ``force_range`` [N] > 0: the measurement range of the force channels; each measured
    force component is saturated to ``[-force_range, force_range]`` after noise and
    quantisation (the torque channels are not: the paper states no torque range).  Default
    200 N, the platform's sensor ("a typical measurement range of +-200 N", Sec. 5);
    ``math.inf`` disables the saturation.
    """

    noise_std: float = 0.0
    resolution: float = 0.05
    delay_steps: int = 0
    seed: int = 0
    force_range: float = 200.0

    def __post_init__(self) -> None:
        fr = self.force_range
        if (isinstance(fr, bool) or not isinstance(fr, (int, float, np.integer, np.floating))
                or math.isnan(float(fr)) or not float(fr) > 0.0):
            raise InvalidParameter("force_range", fr, "a force range > 0 N (math.inf: no saturation)")
        object.__setattr__(self, "force_range", float(fr))
        ns = as_float("noise_std", self.noise_std)
        check_range("noise_std", ns, lo=0.0, lo_open=False)
        res = as_float("resolution", self.resolution)
        check_range("resolution", res, lo=0.0, lo_open=False)
        object.__setattr__(self, "noise_std", ns)
        object.__setattr__(self, "resolution", res)
        object.__setattr__(self, "delay_steps", check_int("delay_steps", self.delay_steps, 0, 1000))
        object.__setattr__(self, "seed", check_int("seed", self.seed, 0))

    @classmethod
    def ideal(cls) -> SensorParams:
        return cls(noise_std=0.0, resolution=0.0, delay_steps=0)


class ForceSensor:
    """Samples a true wrench once per control step and returns the measurement."""

    def __init__(self, params: SensorParams, size: int = 6) -> None:
        self.params = params
        self.size = size
        self.reset()

    def reset(self) -> None:
        self._rng = np.random.default_rng(self.params.seed)
        self._buf = np.zeros((self.params.delay_steps + 1, self.size))
        self._k = 0
        self._out = np.zeros(self.size)
        self._w = np.zeros(self.size)

    def sample(self, true_wrench: np.ndarray) -> np.ndarray:
        """Measurement of this control step (an internal buffer: copy it to keep it)."""
        p = self.params
        w = self._w
        w[:] = true_wrench
        if p.noise_std > 0.0:
            w += p.noise_std * self._rng.standard_normal(self.size)
        if p.resolution > 0.0:
            np.round(w / p.resolution, out=w)
            w *= p.resolution
        if p.force_range < math.inf:  # the force channels saturate at +-force_range
            np.clip(w[:3], -p.force_range, p.force_range, out=w[:3])
        if p.delay_steps == 0:
            self._out[:] = w
            self._k += 1
            return self._out
        n = p.delay_steps + 1
        self._buf[self._k % n] = w
        self._k += 1
        if self._k > p.delay_steps:
            self._out[:] = self._buf[(self._k - 1 - p.delay_steps) % n]
        else:
            self._out[:] = 0.0
        return self._out

    def draw(self, samples: int) -> np.ndarray:
        """The noise of the next ``samples`` samples (``samples * size`` standard normals, in
        :meth:`sample`'s order: one ``standard_normal(size)`` per sample is the same stream)."""
        return self._rng.standard_normal(samples * self.size)

    def get_state(self) -> dict:
        return {"rng": self._rng.bit_generator.state, "buf": self._buf.copy(), "k": self._k, "out": self._out.copy()}

    def set_state(self, st: dict) -> None:
        self._rng.bit_generator.state = st["rng"]
        self._buf = st["buf"].copy()
        self._k = st["k"]
        self._out = st["out"].copy()


