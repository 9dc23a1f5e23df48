"""Apply a reading: reading -> scenario inputs (calibration, force-law factory, parameters) of one sweep job.

Each scenario turns a reading into its typed context itself (``@SUITE.add(reading=...)``, e.g.
``paper_repro.scenarios.fig10.sweep_reading``); this module holds the pieces they share.

The mapping, option by option (every number comes from the calibration file or from a
declared option of ``space.toml``; nothing here is fitted):

============== ========================================================================
axis           scenario input
============== ========================================================================
gain57         ``EstimatorParams.gain_convention`` and the calibrated (b, k, x_e0, k_e0)
               of that convention (``data/calibration.json``)
target_inertia ``ImpedanceParams.m = RNNParams.M_d = M_d``; ``b = b_cal sqrt(M_d)`` (same
               impedance damping ratio b / 2 sqrt(m k) as calibrated)
regressor_units ``mm``: gamma_b, gamma_k x 1e6 (A = [xd, x, -1] in mm, b_e, k_e in N/mm),
               gamma_theta unchanged; through ``EstimatorParams.lambdas``
avic_eta       ``RNNParams.eta`` per control step at the paper's 0.2 ms
rate_unit      ``per_second``: ``RNNParams(rate_basis="per_second")`` with eta = eta_option / 0.2 ms
               and momentum time constant 0.2 ms / ln(1 / momentum) (the same rate per second at
               every dt; at 0.2 ms exactly the option's per-step values); ``per_step``: as given
avic_start     (``RNNParams.damping_floor``, ``floor_reference``): ``equal_to_aic`` ("closed_loop",
               "initial"): the floor of (60) capped at its start ratio, AVIC starts at AIC's b
               (the main run's default); ``impedance_floor`` ("impedance", "absolute"):
               2 zeta sqrt(M_d K_d) = 8 at the start, inactive; ``zeta_floor`` ("closed_loop",
               "absolute"): B_d = 51 > b = 45 at the start
avic_input     ``RNNParams.n_in`` 1 (dF) or 2 (dF, dF change; e, ed; K_d, B_d); the last two through
               the AVIC network variant laws (``core.force.avic_net``)
avic_loss      the AVIC force law (:data:`AVIC_LOSS_LAWS`): ``one_step`` AVIC itself, ``lookahead_*``
               ``avic_lookahead`` (tau 10 / 20 ms), ``full_gradient`` ``avic_rtrl``,
               ``reference_model`` ``avic_refmodel`` (zeta_m 1, omega_m 30 rad/s)
activation     the variant law of that first layer (61); ``gauss_centre`` is today's AVIC
avic_outputs   ``increments`` / ``damping_only``: the variant laws of ``core.force.avic_net``
               (today's AVIC for gauss_centre + dF | dF_dFdot + absolute); ``damping_map``: the
               ``avic_dampmap`` law (B_d = B_0 (1 + (1 - exp(-|dF| / 5 N))), K_d by the one-step
               rule at the reading's avic_eta)
               A loss law (avic_loss != one_step, or damping_map) has the literal network only:
               combined with a non-literal network option it raises ``InvalidParameter`` (no
               declared law has both; the sweep records the reading as not runnable)
event_shape    ideal step (ramp 0) or a linear ramp of the stated duration, 1-DOF and press
fig10_sensor   ``quantised``: 0.05 N resolution and a one-cycle delay (1-DOF only)
fig10_servo    ``servo_50hz``: the 50 Hz, zeta 0.7 position servo of force1d (1-DOF only)
contact_clamp  ``ForcePlant1D.clamp``
xd_entry       ``stiffness``: :class:`paper_repro.sweep.laws.StiffnessEntry` (1-DOF only)
conv13         ``NFTSMCParams.convention`` of the NFTSMC (Figs. 8-9 and the 6-DOF press)
nftsmc_fig8    ``NFTSMCParams`` m, n, h (Figs. 8-9 and the press)
smc_baseline   ``SMCParams``: ``switching_gain`` c = 5, h = 6; ``slope`` c = 6, h = 0.5
fig8_metric    ``Fig8Reading.metric`` of Figs. 8-9 (what the three convergence claims measure)
fig8_trajectory ``Fig8Reading.trajectory`` of Figs. 8-9 (sinusoid, regulation, grinding path)
dob_gain       ``Y20``: ``DOBParams()``; ``betaB``: the reading's ``dob_beta = B``, the scenario takes
               ``DOBParams.from_bounds`` along its own reference (Figs. 8-9 and the press)
control_rate_6dof ``Fig10Reading.press_dt`` of the press: 1e-3 s (1kHz) or 2e-4 s (5kHz)
============== ========================================================================
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from decimal import Decimal

from core.errors import InvalidParameter
from core.force.avic_dampmap import DampingMapParams
from core.force.avic_lookahead import LookaheadParams
from core.force.avic_net import N_IN, AVICNetParams
from core.force.avic_refmodel import RefModelParams
from core.force.controllers import make_force_controller
from core.force.params import EstimatorParams, ImpedanceParams, RNNParams
from paper_repro.sweep.laws import StiffnessEntry
from paper_repro.sweep.space import Reading

__all__ = ["ForceSetup", "force_setup", "nftsmc_overrides", "dob_beta", "TS_PAPER", "AVIC_LOSS_LAWS"]

TS_PAPER = 2e-4  # the paper's simulation step (Fig. 10 set-up)
#: avic_start option -> (RNNParams.damping_floor, RNNParams.floor_reference)
AVIC_START = {"equal_to_aic": ("closed_loop", "initial"), "impedance_floor": ("impedance", "absolute"),
              "zeta_floor": ("closed_loop", "absolute")}
#: avic_loss option -> (force law of core.force.controllers.LAWS, its parameters) (issue 8, declared a priori)
AVIC_LOSS_LAWS = {"one_step": ("avic", None), "lookahead_10ms": ("avic_lookahead", LookaheadParams(tau=0.01)),
                  "lookahead_20ms": ("avic_lookahead", LookaheadParams(tau=0.02)), "full_gradient": ("avic_rtrl", None),
                  "reference_model": ("avic_refmodel", RefModelParams(zeta_m=1.0, omega_m=30.0))}
LAMBDAS = (0.74, 4.26, 7.79)


@dataclass(frozen=True)
class ForceSetup:
    """Picklable controller factory of one reading: ``setup(kind, dt, conv)`` -> controller.

    ``conv`` is accepted for the scenario's signature and must equal the reading's
    convention (a mismatch would silently mix readings, so it raises).
    """

    conv: str
    m: float
    b: float
    k: float
    x_e0: float
    k_e0: float
    lambdas: tuple
    eta: float
    per_second: bool
    damping_floor: str
    n_in: int
    stiffness_entry: bool
    momentum: float = 0.05
    floor_reference: str = "absolute"
    loss: str = "one_step"      # avic_loss: the AVIC force law (AVIC_LOSS_LAWS)
    # AVIC network readings (axes activation, avic_input, avic_outputs): core.force.avic_net;
    # outputs = damping_map selects the avic_dampmap law instead
    activation: str = "gauss_centre"
    net_input: str = "dF"
    outputs: str = "absolute"

    def __post_init__(self) -> None:
        if self.loss not in AVIC_LOSS_LAWS:
            raise InvalidParameter("loss", self.loss, "one of " + ", ".join(AVIC_LOSS_LAWS))
        if self.outputs == "damping_map" and self.loss != "one_step":
            raise InvalidParameter("loss", self.loss, "'one_step' with avic_outputs = damping_map (the map law "
                                   "learns K_d by the one-step rule)")
        if self._loss_law() and not self._literal_net():
            raise InvalidParameter(
                "avic readings", f"loss={self.loss}, outputs={self.outputs}, activation={self.activation}, "
                f"net_input={self.net_input}", "a loss law (avic_loss != one_step or outputs = damping_map) with "
                "the literal network (gauss_centre, dF | dF_dFdot, absolute outputs): no declared law has both")

    def _loss_law(self) -> bool:
        return self.loss != "one_step" or self.outputs == "damping_map"

    def _literal_net(self) -> bool:
        return self.activation == "gauss_centre" and self.net_input in ("dF", "dF_dFdot") \
            and self.outputs in ("absolute", "damping_map")

    def _avic_law(self) -> tuple:
        """(law kind, law keywords) of this reading's AVIC."""
        if self.outputs == "damping_map":
            return "avic_dampmap", {"law": DampingMapParams(B_0=None, rise=1.0, F_s=5.0)}
        if self._literal_net():
            kind, law = AVIC_LOSS_LAWS[self.loss]
            return kind, ({} if law is None else {"law": law})
        return "avic_net", {"net": AVICNetParams(activation=self.activation, net_input=self.net_input,
                                                 outputs=self.outputs)}

    def __call__(self, kind: str, dt: float, conv: str, rnn_seed: int = 0):
        if conv != self.conv:
            raise ValueError(f"scenario asked for convention {conv!r} under a reading with {self.conv!r}")
        est = EstimatorParams(lambdas=self.lambdas, gain_convention=self.conv, x_e0=self.x_e0, k_e0=self.k_e0)
        if kind == "avic":
            eta, mom, basis = self.eta, self.momentum, "per_step"
            if self.per_second:  # the same rates in time (decimal division: 1e-5 / 2e-4 is exactly 0.05)
                eta = float(Decimal(repr(self.eta)) / Decimal(repr(TS_PAPER)))
                mom = TS_PAPER / math.log(1.0 / self.momentum) if self.momentum > 0.0 else 0.0
                basis = "per_second"
            # rates (rate_unit) and floor (avic_start) set explicitly, whatever RNNParams' defaults are
            rnn = RNNParams(K_d0=self.k, B_d0=self.b, M_d=self.m, eta=eta, momentum=mom,
                            damping_floor=self.damping_floor, n_in=self.n_in, rate_basis=basis,
                            floor_reference=self.floor_reference, seed=rnn_seed)
            law_kind, law_kw = self._avic_law()
            ctrl = make_force_controller(law_kind, dt, estimator=est, rnn=rnn, **law_kw)
        else:
            ctrl = make_force_controller(kind, dt, impedance=ImpedanceParams(m=self.m, b=self.b, k=self.k),
                                         estimator=est)
        if self.stiffness_entry:
            ctrl = StiffnessEntry(ctrl)
        return ctrl


def _lambdas(conv: str, units: str) -> tuple:
    if units == "m":
        return LAMBDAS
    s = 1e6  # gamma_b, gamma_k x 1e6
    lb, lk, lt = LAMBDAS
    return (lb / s, lk / s, lt) if conv == "inverse" else (lb * s, lk * s, lt)


def force_setup(reading: Reading, cal: dict) -> ForceSetup:
    r = reading.as_dict()
    conv = r["gain57"]
    c = cal["conventions"][conv]
    m = float(r["target_inertia"])
    return ForceSetup(conv=conv, m=m, b=float(c["b"]) * math.sqrt(m), k=float(c["k"]), x_e0=float(c["x_e0"]),
                      k_e0=float(c.get("k_e0", 3000.0)), lambdas=_lambdas(conv, r["regressor_units"]),
                      eta=float(r["avic_eta"]), per_second=r["rate_unit"] == "per_second",
                      damping_floor=AVIC_START[r["avic_start"]][0], floor_reference=AVIC_START[r["avic_start"]][1],
                      n_in=N_IN[r["avic_input"]], stiffness_entry=r["xd_entry"] == "stiffness",
                      loss=r["avic_loss"], activation=r["activation"], net_input=r["avic_input"],
                      outputs=r["avic_outputs"])


def nftsmc_overrides(reading: Reading) -> dict:
    """Keyword overrides of ``NFTSMCParams.paper_fig8`` under ``reading`` (empty for the literal reading)."""
    r = reading.as_dict()
    out = {}
    if r["conv13"] == "reciprocal":
        out["convention"] = "reciprocal"
    if r["nftsmc_fig8"] == "m1_n1_h0.1":
        out.update(m=1.0, n=1.0, h=0.1)
    return out


def dob_beta(reading: Reading):
    """The decay rate beta of ``DOBParams.from_bounds`` under ``reading`` (None: the literal Y = 20 I)."""
    opt = reading["dob_gain"]
    return None if opt == "Y20" else float(opt[len("beta"):])
