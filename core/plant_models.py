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
* :class:`StribeckFriction` / :func:`stribeck_torque`: a plant-side friction the
  controllers' model (2) does not describe (issue 15 item 5): a Stribeck curve with its
  own Coulomb, break-away, Stribeck-velocity and viscous coefficients, and a linear
  thermal drift of the Coulomb and viscous levels.  Passed as ``friction=`` to any plant;
  applied by the same adapter step as (2), so every engine gets the same torque.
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

__all__ = ["FrictionParams", "friction_torque", "StribeckFriction", "stribeck_torque", "SensorParams", "ForceSensor"]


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

    def torque(self, qd: np.ndarray, t: float = 0.0, out: np.ndarray | None = None) -> np.ndarray:
        """:func:`friction_torque` (``t`` unused: (2) does not drift)."""
        return friction_torque(qd, self, out)


def friction_torque(qd: np.ndarray, fp: FrictionParams, out: np.ndarray | None = None) -> np.ndarray:
    """Friction torque F(qd) of (2) (opposes motion when subtracted from tau)."""
    if out is None:
        out = np.empty_like(qd, dtype=np.float64)
    np.tanh(qd / fp.eps, out=out)
    out *= fp.f_c + fp.f_o
    out += fp.f_v * qd
    return out


@dataclass(frozen=True)
class StribeckFriction:
    """Plant-side joint friction that differs from the controllers' model (2).

    ``F_i(qd, t) = k_c(t) [f_c,i + (f_s,i - f_c,i) exp(-|qd_i / v_s,i|^delta)] tanh(qd_i / eps)
    + k_v(t) f_v,i qd_i`` with the thermal factors ``k_c(t) = 1 + drift_c min(t, drift_until)``
    and ``k_v(t) = 1 + drift_v min(t, drift_until)`` (``t`` the plant's clock at the start of
    the step; linear drift, then held).  ``f_c`` is the Coulomb (kinetic) level, ``f_s >= f_c``
    the static (break-away) level, ``v_s`` the Stribeck velocity, ``delta`` the shape exponent
    (2: Armstrong's Gaussian Stribeck curve), ``eps`` the same smoothing of sgn as in (2).
    Scalars apply to every joint.  :meth:`matching` is the zero-mismatch option (reproduces a
    :class:`FrictionParams` plant bitwise); :meth:`mismatch_ur5` the declared mismatch of the
    friction scenario.
    """

    f_c: object = 0.0
    f_s: object = 0.0
    v_s: object = 0.1
    f_v: object = 0.0
    delta: float = 2.0
    drift_c: float = 0.0
    drift_v: float = 0.0
    drift_until: float = 30.0
    eps: float = 0.05
    dof: int = 6

    def __post_init__(self) -> None:
        dof = check_int("dof", self.dof, 1, 64)
        for name in ("f_c", "f_s", "f_v"):
            v = as_vector(name, getattr(self, name), dof)
            check_range(name, v, lo=0.0, lo_open=False, original=getattr(self, name))
            object.__setattr__(self, name, v)
        if np.any(self.f_s < self.f_c):
            raise InvalidParameter("f_s", self.f_s, "f_s >= f_c on every joint (break-away at or above Coulomb)")
        v_s = as_vector("v_s", self.v_s, dof)
        check_range("v_s", v_s, lo=0.0, original=self.v_s)
        object.__setattr__(self, "v_s", v_s)
        delta = as_float("delta", self.delta)
        check_range("delta", delta, lo=0.0, hi=10.0, hi_open=False)
        eps = as_float("eps", self.eps)
        check_range("eps", eps, lo=0.0)
        until = as_float("drift_until", self.drift_until)
        check_range("drift_until", until, lo=0.0, hi=1e6, hi_open=False)
        object.__setattr__(self, "delta", delta)
        object.__setattr__(self, "eps", eps)
        object.__setattr__(self, "drift_until", until)
        for name in ("drift_c", "drift_v"):
            r = as_float(name, getattr(self, name))
            if not 1.0 + r * until > 0.0:  # the drifted coefficient must stay positive (a friction, not a drive)
                raise InvalidParameter(name, r, f"{name} > -1/drift_until = {-1.0 / until:g} 1/s "
                                       "(the drifted coefficient 1 + drift * drift_until must stay > 0)")
            object.__setattr__(self, name, r)

    @classmethod
    def matching(cls, fp: FrictionParams) -> StribeckFriction:
        """The zero-mismatch option: exactly (2) with ``fp``'s coefficients (no Stribeck hump, no drift)."""
        if not isinstance(fp, FrictionParams):
            raise InvalidParameter("fp", fp, "a core.plant_models.FrictionParams")
        co = fp.f_c + fp.f_o
        return cls(f_c=co, f_s=co, f_v=fp.f_v, eps=fp.eps, dof=fp.dof)

    @classmethod
    def mismatch_ur5(cls, dof: int = 6) -> StribeckFriction:
        """The friction scenario's plant friction: (2) with ``FrictionParams.ur5_like()`` is what the
        controllers' model says; the plant has instead (ours, declared in docs/RECONSTRUCTION.md G9b):

        * Coulomb level ``f_c = 0.8 (f_c + f_o)``: 20 % below the model's kinetic level;
        * break-away ``f_s = 1.5 (f_c + f_o)``: 50 % above it at rest (f_s / f_c = 1.9), the most the
          light last joint allows with ``dt f_s / (eps M_66) < 1`` at 1 kHz (margin 0.82);
        * Stribeck velocity ``v_s = 0.1 rad/s`` = 2 eps, so the dip is not hidden by the tanh smoothing,
          and inside the scenarios' joint speeds (Fig. 8 peak 0.126 rad/s): every reversal crosses it;
        * viscous ``f_v = 1.5 f_v(2)`` at t = 0 (cold lubricant);
        * thermal drift (warming up): viscous -2 %/s and Coulomb/break-away -0.5 %/s for the first
          30 s (the grinding run), then held: the viscous coefficient falls to 0.6 of its cold value
          (0.9 f_v(2)), the Coulomb levels to 0.85.  A real joint drifts over minutes; the run
          compresses that into 30 s on purpose (a stress case, not a measured rate).
        """
        fp = FrictionParams.ur5_like(dof)
        co = fp.f_c + fp.f_o
        return cls(f_c=0.8 * co, f_s=1.5 * co, v_s=0.1, f_v=1.5 * fp.f_v, delta=2.0, drift_c=-0.005,
                   drift_v=-0.02, drift_until=30.0, eps=fp.eps, dof=dof)

    def factors(self, t: float) -> tuple[float, float]:
        """Thermal factors ``(k_c(t), k_v(t))``."""
        tc = min(float(t), self.drift_until)
        return 1.0 + self.drift_c * tc, 1.0 + self.drift_v * tc

    def explicit_stability_margin(self, M_diag, dt: float) -> np.ndarray:
        """``dt (k_c,max f_s / eps + k_v,max f_v) / M_ii`` per joint (must stay below 1): the largest
        positive slope of the curve is ``f_s / eps`` at qd = 0 (the Stribeck term only lowers it)."""
        M_diag = np.asarray(M_diag, dtype=np.float64)
        kc = max(1.0, 1.0 + self.drift_c * self.drift_until)
        kv = max(1.0, 1.0 + self.drift_v * self.drift_until)
        return dt * (kc * self.f_s / self.eps + kv * self.f_v) / M_diag

    @property
    def is_zero(self) -> bool:
        return not (np.any(self.f_c) or np.any(self.f_s) or np.any(self.f_v))

    def torque(self, qd: np.ndarray, t: float = 0.0, out: np.ndarray | None = None) -> np.ndarray:
        """:func:`stribeck_torque` at time ``t``."""
        return stribeck_torque(qd, t, self, out)


def stribeck_torque(qd: np.ndarray, t: float, sp: StribeckFriction, out: np.ndarray | None = None) -> np.ndarray:
    """Friction torque of :class:`StribeckFriction` at time ``t`` (readable twin of the compiled step)."""
    kc, kv = sp.factors(t)
    level = sp.f_c + (sp.f_s - sp.f_c) * np.exp(-np.abs(qd / sp.v_s) ** sp.delta)
    if out is None:
        out = np.empty_like(qd, dtype=np.float64)
    np.tanh(qd / sp.eps, out=out)
    out *= level * kc
    out += (sp.f_v * kv) * qd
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
        try:
            frf = float(fr) if isinstance(fr, (int, float, np.integer, np.floating)) else math.nan
        except OverflowError:  # an int beyond float range
            frf = math.nan
        if isinstance(fr, bool) or math.isnan(frf) or not frf > 0.0:
            raise InvalidParameter("force_range", fr, "a force range > 0 N (math.inf: no saturation)")
        object.__setattr__(self, "force_range", frf)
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


