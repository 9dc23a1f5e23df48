"""Property 12: every public parameter constructor rejects invalid values with
:class:`core.errors.InvalidParameter` whose message names the parameter.

Invalid values are generated per field from its documented domain: NaN/inf, values
outside the range (open or closed ends), wrong types (str, None where not optional,
bool, containers), wrong shapes for vector fields, one bad entry inside a vector,
unknown choices for string options, non-integers for integer fields.

Regression cases of bugs these campaigns found (now fixed): integers too large
for a float (``10**400``) used to raise ``OverflowError``, complex arrays were
silently accepted, non-numeric tau/wrench/Y raised a bare ValueError.
"""
from __future__ import annotations

import dataclasses
import math
import warnings

import numpy as np
import pytest
from hypothesis import assume, example, given
from hypothesis import strategies as st
from strategies import budget

from backends.base import Contact
from backends.reference.force1d import EnvironmentEvent, Ramp, SensorModel, ServoModel
from core.errors import InvalidParameter
from core.force.contact import Plane
from core.force.params import ContactParams, EstimatorParams, ImpedanceParams, KalmanEstimatorParams, RNNParams
from core.params import DOBParams, NFTSMCParams, PIDParams, SMCParams
from core.plant_models import FrictionParams, SensorParams
from core.runner import Disturbance

INF = math.inf
PLANE = Plane([0.0, 0.0, 0.0], [0.0, 0.0, -1.0])


def R(lo=None, hi=None, lo_open=True, hi_open=True, optional=False):
    return ("real", lo, hi, lo_open, hi_open, optional)


def RI(lo):
    """A real in (lo, +inf], +inf included (e.g. a range that inf turns off)."""
    return ("real_inf", lo)


def V(n, lo=None, hi=None, lo_open=True, hi_open=True):
    return ("vec", n, lo, hi, lo_open, hi_open)


def I(lo, hi=None):  # noqa: E743
    return ("int", lo, hi)


def C(*allowed):
    return ("choice", allowed)


#: constructor -> (valid base keywords, {field: domain})
SPECS = {
    NFTSMCParams: (dict(gamma1=3.0, gamma2=1.5, K1=1.0, K2=1.0), {
        "gamma1": V(6, 1.5), "gamma2": V(6, 1.0, 2.0), "K1": V(6, 0.0), "K2": V(6, 0.0), "m": V(6, 0.0),
        "n": V(6, 0.0), "h": V(6, 0.0, 1.0), "kappa": V(6, 0.0, 1.0), "phi": V(6, 0.0), "dof": I(1),
        "convention": C("literal", "reciprocal"), "switching": C("fal", "sig", "sgn")}),
    DOBParams: (dict(), {"Y": V(6, 0.0), "dof": I(1), "method": C("implicit", "exact", "euler")}),
    PIDParams: (dict(Kp=1.0, Kd=1.0), {"Kp": V(6, 0.0), "Kd": V(6, 0.0), "Ki": V(6, 0.0, lo_open=False),
                                       "dof": I(1)}),
    SMCParams: (dict(), {"c": V(6, 0.0), "h": V(6, 0.0), "delta": V(6, 0.0), "phi": V(6, 0.0),
                         "kappa": V(6, 0.0, 1.0), "dof": I(1), "switching": C("sgn", "sat", "atan", "tanh",
                                                                              "theta", "fal")}),
    FrictionParams: (dict(), {"f_c": V(6, 0.0, lo_open=False), "f_v": V(6, 0.0, lo_open=False),
                              "f_o": V(6, 0.0, lo_open=False), "eps": R(0.0), "dof": I(1, 64)}),
    SensorParams: (dict(), {"noise_std": R(0.0, lo_open=False), "resolution": R(0.0, lo_open=False),
                            "delay_steps": I(0, 1000), "seed": I(0), "force_range": RI(0.0)}),
    ContactParams: (dict(), {"k_e": R(0.0), "b_e": R(0.0, lo_open=False), "x_e": R()}),
    ImpedanceParams: (dict(), {"m": R(0.0), "b": R(0.0, lo_open=False), "k": R(0.0, lo_open=False)}),
    EstimatorParams: (dict(), {"lambdas": V(3, 0.0), "gain_convention": C("inverse", "direct"), "b_e0": R(),
                               "k_e0": R(100.0, lo_open=False), "x_e0": R(), "k_min": R(0.0, 3000.0, hi_open=False),
                               "contact_threshold": R(0.0, lo_open=False)}),
    KalmanEstimatorParams: (dict(), {"q_std": V(3, 0.0, lo_open=False), "r_std": R(0.0), "p0_std": V(3, 0.0)}),
    RNNParams: (dict(), {
        "n_in": I(1, 2), "n1": I(1, 64), "n2": I(1, 64), "widths": V(5, 0.0), "elu_alpha": R(0.0),
        "eta": R(0.0, lo_open=False), "momentum": R(0.0, lo_open=False), "K_min": R(0.0, 100.0, hi_open=False),
        "rate_basis": C("per_second", "per_step"), "floor_reference": C("initial", "absolute"),
        "K_max": R(100.0, lo_open=False), "B_min": R(0.0, 60.0, hi_open=False), "B_max": R(60.0, lo_open=False),
        "zeta_min": R(0.0, lo_open=False), "damping_floor": C("closed_loop", "impedance", "none"),
        "K_d0": R(1.0, 1000.0, False, False), "B_d0": R(10.0, 500.0, False, False), "M_d": R(0.0),
        "df_clip": R(0.0), "delta_max": R(0.0), "w_max": R(0.5, lo_open=False), "wo_max": R(0.0),
        "u_max": R(0.0, 1.0, lo_open=False), "width_min": R(0.0), "init_scale": R(0.0, 10.0, hi_open=False),
        "seed": I(0)}),
    Disturbance: (dict(t_start=0.0, duration=1.0, tau=np.zeros(6)), {
        "t_start": R(), "duration": R(0.0), "ramp": R(0.0, 0.5, lo_open=False, hi_open=False),
        "wrench": V(6)}),
    Contact: (dict(surface=PLANE), {"k_e": R(0.0), "b_e": R(0.0, lo_open=False), "mode": C("analytic", "native")}),
    Ramp: (dict(v0=0.0), {"v0": R()}),
    EnvironmentEvent: (dict(t0=0.0), {"t0": R(), "duration": R(0.0, lo_open=False), "k_e": R(0.0, optional=True),
                                      "b_e": R(0.0, lo_open=False, optional=True), "x_e": R(optional=True)}),
    SensorModel: (dict(), {"noise_std": R(0.0, lo_open=False), "resolution": R(0.0, lo_open=False),
                           "delay_steps": I(0, 1000), "seed": I(0)}),
    ServoModel: (dict(), {"kind": C("ideal", "servo"), "bandwidth_hz": R(0.0), "damping": R(0.0),
                          "load_mass": R(0.0, optional=True)}),
}


def _init_fields(cls) -> set[str]:
    return {f.name for f in dataclasses.fields(cls) if f.init}


# fields that the code no longer has are dropped (the table follows the code as it evolves);
# test_every_field_is_covered fails if the code gains a field this table does not know
SPECS = {cls: (base, {f: d for f, d in fields.items() if f in _init_fields(cls)})
         for cls, (base, fields) in SPECS.items()}
UNCHECKED = {(Disturbance, "tau"), (Contact, "surface"), (Ramp, "changes"), (RNNParams, "centers"),
             (RNNParams, "learn_rbf")}

#: relational constraints: the error may name the partner field instead (documented in PROPERTY_TESTS.md)
PARTNERS = {(EstimatorParams, "k_min"): ("k_e0",), (RNNParams, "K_min"): ("K_max", "K_d0"),
            (RNNParams, "B_min"): ("B_max", "B_d0", "zeta_min"), (RNNParams, "w_max"): ("init_scale",),
            (RNNParams, "K_max"): ("K_d0", "zeta_min"), (RNNParams, "B_max"): ("B_d0", "zeta_min"),
            (RNNParams, "n1"): ("centers",), (RNNParams, "n_in"): ("centers",), (RNNParams, "M_d"): ("zeta_min",),
            (NFTSMCParams, "gamma2"): ("gamma1",), (Disturbance, "duration"): ("ramp",)}
CASES = [(cls, f) for cls, (_, fields) in SPECS.items() for f in fields]
BAD_TYPES = st.sampled_from(["abc", "", object(), {"a": 1}, True, False, complex(1.0, 1.0), b"1", [1.0, "x"]])
NONFINITE = st.sampled_from([math.nan, INF, -INF, np.float64("nan")])


def _outside(lo, hi, lo_open, hi_open):
    """Strategy of reals outside the range (including a closed/open end point)."""
    opts = []
    if lo is not None:
        below = st.floats(max_value=lo, exclude_max=not lo_open, allow_nan=False, allow_infinity=False,
                          min_value=-1e300)
        opts.append(below)
    if hi is not None:
        above = st.floats(min_value=hi, exclude_min=not hi_open, allow_nan=False, allow_infinity=False,
                          max_value=1e300)
        opts.append(above)
    return st.one_of(opts) if opts else st.nothing()


def invalid_values(dom):
    kind = dom[0]
    if kind == "real":
        _, lo, hi, lo_open, hi_open, optional = dom
        types = BAD_TYPES if optional else st.one_of(BAD_TYPES, st.just(None))
        return st.one_of(NONFINITE, _outside(lo, hi, lo_open, hi_open), types,
                         st.just([1.0, 2.0]), st.just(np.array([1.0])))
    if kind == "real_inf":  # +inf is valid: only NaN and -inf are the non-finite bad values
        _, lo = dom
        return st.one_of(st.sampled_from([math.nan, -INF, np.float64("nan")]), _outside(lo, None, True, True),
                         BAD_TYPES, st.just(None), st.just([1.0, 2.0]), st.just(np.array([1.0])))
    if kind == "vec":
        _, n, lo, hi, lo_open, hi_open = dom
        bad_entry = st.one_of(NONFINITE, _outside(lo, hi, lo_open, hi_open))

        @st.composite
        def one_bad(draw):
            v = np.full(n, 0.5 if hi is not None and hi <= 1.0 else (lo + 1.0 if lo is not None else 0.0))
            if lo is not None and hi is not None:
                v[:] = 0.5 * (lo + hi)
            v[draw(st.integers(0, n - 1))] = draw(bad_entry)
            return v

        shapes = st.sampled_from([np.ones(n + 1), np.ones(max(n - 1, 1) if n > 1 else 2), np.ones((2, n)),
                                  np.ones((n, n)), np.ones((n, 1, 1))])
        return st.one_of(one_bad(), bad_entry, shapes,
                         st.sampled_from(["abc", object(), True, [1.0, "x"], {"a": 1}]))
    if kind == "int":
        _, lo, hi = dom
        out = [st.integers(max_value=lo - 1, min_value=lo - 10**6)]
        if hi is not None:
            out.append(st.integers(min_value=hi + 1, max_value=hi + 10**6))
        return st.one_of(*out, st.sampled_from([1.5, "3", True, None, math.nan, np.float64(2.0)]))
    _, allowed = dom
    return st.one_of(st.text(max_size=8).filter(lambda s: s not in allowed), st.sampled_from([None, 1, b"fal"]))


def _not_numeric(value) -> bool:
    try:
        np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        return True
    return False


#: (constructor, field) -> predicate on the value: cases of a known open bug (none at present)
KNOWN_BUGS: dict = {}  # fixed: non-numeric tau/wrench/Y now raise InvalidParameter (regression test below)


def _build(cls, field, value):
    base, _ = SPECS[cls]
    kw = dict(base)
    kw[field] = value
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return cls(**kw)


@pytest.mark.parametrize("cls", list(SPECS), ids=lambda c: c.__name__)
def test_base_keywords_are_valid(cls):
    """Sanity: the base keyword sets used below construct without error."""
    _build(cls, next(iter(SPECS[cls][1])), SPECS[cls][0].get(next(iter(SPECS[cls][1])),
                                                                 getattr(cls(**SPECS[cls][0]),
                                                                         next(iter(SPECS[cls][1])))))


@pytest.mark.parametrize("cls", list(SPECS), ids=lambda c: c.__name__)
def test_every_field_is_covered(cls):
    """The invalid-value table covers every init field of every constructor."""
    missing = _init_fields(cls) - set(SPECS[cls][1]) - {f for c, f in UNCHECKED if c is cls}
    assert not missing, f"{cls.__name__}: no invalid-value domain for {sorted(missing)}"


@budget(ci=600, dev=3000)
@given(st.data())
def test_invalid_parameters_rejected(data):
    """Every constructor in SPECS raises ``InvalidParameter`` naming the field for
    every generated invalid value of that field (all other fields valid).
    Region: all documented domains; excludes ints beyond float range and complex
    arrays (tested separately below)."""
    cls, field = data.draw(st.sampled_from(CASES), label="constructor.field")
    value = data.draw(invalid_values(SPECS[cls][1][field]), label="value")
    bug = KNOWN_BUGS.get((cls, field))
    assume(bug is None or not bug(value))
    with pytest.raises(InvalidParameter) as info:
        _build(cls, field, value)
    names = (field,) + PARTNERS.get((cls, field), ())
    assert any(nm in str(info.value) for nm in names), str(info.value)


@budget(ci=20, dev=50)
@given(st.sampled_from([(c, f) for c, f in CASES if SPECS[c][1][f][0] in ("real", "real_inf", "vec")]),
       st.integers(min_value=2**1024, max_value=2**1100))
@example((ContactParams, "k_e"), 10**400)
@example((SensorParams, "force_range"), 2**1100)  # raised OverflowError (found by hand, 2026-12-15)
def test_huge_int_rejected(case, value):
    """An integer too large for a float (out of range for every real field) must raise
    InvalidParameter.  Counterexample: ``ContactParams(k_e=10**400)`` raises OverflowError."""
    cls, field = case
    with pytest.raises(InvalidParameter):
        _build(cls, field, value)


@budget(ci=20, dev=50)
@given(st.sampled_from([(c, f) for c, f in CASES if SPECS[c][1][f][0] == "vec"]))
@example((NFTSMCParams, "K1"))
def test_complex_vector_rejected(case):
    """A complex array is not a real gain vector.  Counterexample:
    ``NFTSMCParams(K1=np.full(6, 1+1j), ...)`` is accepted with K1 = 1."""
    cls, field = case
    n = SPECS[cls][1][field][1]
    lo = SPECS[cls][1][field][2]
    base = 0.5 if SPECS[cls][1][field][3] is not None else ((lo or 0.0) + 1.0)
    with pytest.raises(InvalidParameter):
        _build(cls, field, np.full(n, base + 1j))


@budget(ci=10, dev=30)
@given(st.sampled_from([(Disturbance, "wrench"), (Disturbance, "tau"), (DOBParams, "Y")]),
       st.sampled_from(["abc", object(), [1.0, "x"], {"a": 1}]))
@example((Disturbance, "wrench"), "abc")
@example((DOBParams, "Y"), "abc")
def test_non_numeric_arrays_rejected(case, value):
    """Non-numeric values for array fields must raise InvalidParameter.  Counterexamples:
    ``Disturbance(0, 1, tau=np.zeros(6), wrench="abc")`` and ``DOBParams(Y="abc")`` raise a
    bare ValueError (``object()`` a TypeError)."""
    cls, field = case
    with pytest.raises(InvalidParameter):
        _build(cls, field, value)
