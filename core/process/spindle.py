"""The grinding spindle as the source of the spindle-vibration process disturbance (engine-neutral).

The paper's platform: "The grinding spindle operates at variable speeds up to about
10,000 rpm, powered by a 500–800 W motor" (Sec. experimental platform).  A rotating
wheel with residual imbalance (or run-out) transmits a periodic normal force through
the contact at the rotation frequency and its harmonics:

    F_v(t) = F_a sin(2 pi f_v t + phase),   f_v = harmonic x rpm / 60   [Hz]

:class:`Spindle` holds the speed, the harmonic and the force amplitude ``F_a``.  The
amplitude is a DECLARED parameter, not derived from the motor: the paper gives no
imbalance, run-out or wheel mass, and the motor power (500–800 W) bounds the grinding
power ``F_t v_s`` (tangential force times wheel speed), not the vibration amplitude; it
is kept, validated, as the platform's stated rating.  :meth:`Spindle.disturbance`
returns the :class:`core.process.ProcessDisturbance` that applies it (any other
process option, e.g. waviness, passed through).

Limits: a single sinusoid per instance (one harmonic); the 1 kHz control rate samples
it as a piecewise-constant force, so ``f_v`` must stay below the 500 Hz Nyquist limit
(10,000 rpm: 166.7 Hz at the first harmonic, 333.3 Hz at the second; the third, 500 Hz,
is refused).
"""
from __future__ import annotations

from dataclasses import dataclass

from core._validate import as_float, check_int, check_range
from core.errors import InvalidParameter

__all__ = ["Spindle", "RPM_MAX", "POWER_RANGE_W"]

#: the paper's maximum spindle speed [rpm]
RPM_MAX = 10_000.0
#: the paper's motor rating [W]
POWER_RANGE_W = (500.0, 800.0)
F_NYQUIST = 500.0  # Hz, at the 1 kHz control rate (ProcessDisturbance's own bound)


@dataclass(frozen=True)
class Spindle:
    """Spindle speed and its vibration force (validated, frozen).

    rpm : speed [1/min], ``0 < rpm <= 10,000`` (the paper's maximum).  Default 10,000.
    force : F_a, the vibration force amplitude on the normal contact force [N],
        ``0 <= F_a <= 50`` (a declared parameter; default 0 = no vibration).
    harmonic : the multiple of the rotation frequency, an integer ``>= 1`` with
        ``harmonic x rpm / 60 < 500 Hz``.  Default 1 (imbalance).
    power : motor rating [W], ``500 <= power <= 800`` (stated; not used by the force).
    phase : [rad] of the sinusoid.
    """

    rpm: float = RPM_MAX
    force: float = 0.0
    harmonic: int = 1
    power: float = 800.0
    phase: float = 0.0

    def __post_init__(self) -> None:
        rpm = as_float("rpm", self.rpm)
        check_range("rpm", rpm, lo=0.0, hi=RPM_MAX, lo_open=True, hi_open=False, original=self.rpm)
        object.__setattr__(self, "rpm", rpm)
        f = as_float("force", self.force)
        check_range("force", f, lo=0.0, hi=50.0, lo_open=False, hi_open=False, original=self.force)
        object.__setattr__(self, "force", f)
        h = check_int("harmonic", self.harmonic, 1, 100)
        object.__setattr__(self, "harmonic", h)
        if not h * rpm / 60.0 < F_NYQUIST:
            raise InvalidParameter("harmonic", h, f"harmonic x rpm / 60 < {F_NYQUIST:g} Hz (rpm = {rpm:g})")
        p = as_float("power", self.power)
        check_range("power", p, lo=POWER_RANGE_W[0], hi=POWER_RANGE_W[1], lo_open=False, hi_open=False,
                    original=self.power)
        object.__setattr__(self, "power", p)
        object.__setattr__(self, "phase", as_float("phase", self.phase))

    @property
    def frequency(self) -> float:
        """f_v = harmonic x rpm / 60 [Hz]."""
        return self.harmonic * self.rpm / 60.0

    def disturbance(self, **others):
        """The :class:`core.process.ProcessDisturbance` of this spindle (``others``: waviness / stiffness options)."""
        from core.process.disturbances import ProcessDisturbance

        for k in ("spindle_frequency", "spindle_force", "phase"):
            if k in others:
                raise InvalidParameter(k, others[k], "set through the Spindle, not beside it")
        return ProcessDisturbance(spindle_frequency=self.frequency, spindle_force=self.force, phase=self.phase,
                                  **others)
