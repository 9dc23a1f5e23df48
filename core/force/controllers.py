"""Force controllers of the normal direction: basic impedance, AIC, AVIC.

Protocol (docs/ARCHITECTURE.md ``ForceController``)::

    reset(x_m, xd_m) -> None
    step(f_meas, x_m, xd_m, f_d) -> x_c

Direction convention: the normal coordinate x grows INTO the workpiece, contact
when ``x_m > x_e``, forces are positive when pressing (38).  ``x_c`` is the
commanded normal coordinate ``x_c = x_d - e`` where ``e`` is the impedance offset
of (40) (``e = x_d - x_m`` when the position servo is ideal).

* ``BasicImpedanceController``: fixed reference ``x_d`` (given, or the non-adapted
  (47) with the *initial* estimates, ``x_e0 + f_d / k_e0``) and fixed (m, b, k).
  Steady-state error (45).
* ``AICController``: adaptive estimator (57) + adaptive reference (47), fixed (m, b, k).
* ``AVICController``: AIC with ``K_d``, ``B_d`` from the recurrent network (62)
  every step (``M_d`` from :class:`RNNParams`), learning online in contact.

Per step, in this order: estimator update (55)-(57) from the measured force (only
in contact), reference (47), force error ``dF = f_meas - f_d``, [network forward,
damping floor, learning], semi-implicit impedance step (40), ``x_c = x_d - e``.
On the first step after ``reset`` the filter is initialised bumplessly,
``e = x_d - x_m``, ``ed = -xd_m``, so that ``x_c`` starts at the current position.

Each law is a :class:`core.force.law.ForceLaw`: its own state layout and its own
compiled step (:func:`basic_step`, :func:`aic_step`, :func:`avic_step`, one numba
call on the law's preallocated float64 buffer), built from the shared compiled
pieces of :mod:`core.force.law`, the impedance step and the network's online step.
The paper's laws live in :mod:`core.force.paper` (one file each, plus their readable twin
:class:`core.force.paper.twin.PaperLawTwin`, which needs torch); the reconstruction
variants in :mod:`core.force.variants`.  Every law registers itself in
:mod:`core.force.registry`; this module imports the built-in law files (so that they are
registered) and derives :data:`LAWS` and :func:`make_force_controller` from the registry.
Internal signals after each step: :attr:`signals` (x_d, e, ed, K_d, B_d, M_d,
k_e_hat, x_e_hat, b_e_hat, e_f, df, in_contact).
"""
from __future__ import annotations

# the built-in law files: importing them registers them (core.force.registry)
from core.force.law import SIGNALS
from core.force.paper.aic import AIC, AICController, aic_step
from core.force.paper.avic import AVIC, AVICController, avic_step
from core.force.paper.basic import BASIC, BasicImpedanceController, basic_step
from core.force.paper.common import KINDS
from core.force.registry import LAWS, entry
from core.force.variants import dampmap, lookahead, net, refmodel, rtrl  # noqa: F401  (registration)

__all__ = [
    "BasicImpedanceController",
    "AICController",
    "AVICController",
    "make_force_controller",
    "basic_step",
    "aic_step",
    "avic_step",
    "BASIC",
    "AIC",
    "AVIC",
    "KINDS",
    "SIGNALS",
    "LAWS",
]


def make_force_controller(kind: str, dt: float, **kwargs):
    """``kind`` a key of :data:`LAWS` (every registered law) -> controller instance."""
    return entry(kind).cls(dt, **kwargs)
