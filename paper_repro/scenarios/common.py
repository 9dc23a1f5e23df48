"""Shared pieces of the scenarios: the result container, parameter choices, plant factory."""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pandas as pd

import backends
from core.force.controllers import make_force_controller
from core.force.params import RNNParams
from core.model import RobotModel
from paper_repro import calibration
from paper_repro.measure import Measurement
from paper_repro.robot_task import pose_home, task_home
from paper_repro.scenarios.context import RunContext, Seeds, as_context
from paper_repro.scenarios.suite import check_claim_id

__all__ = ["Result", "force_controller", "CHOICES", "M", "RunContext", "Seeds", "as_context"]

#: scenario choices stated in REPORT.md
CHOICES: dict[str, str] = {}


@dataclass
class Result:
    traces: dict = field(default_factory=dict)        # name -> DataFrame (t first)
    measurements: list = field(default_factory=list)  # Measurement
    info: dict = field(default_factory=dict)

    def add_trace(self, name: str, df: pd.DataFrame) -> str:
        if df.columns[0] != "t":
            raise ValueError(f"trace {name}: first column must be t")
        self.traces[name] = df
        return name

    def measure(self, claim_id, backend, trace, signals, metric, combine="first", scenario="", controller="",
                label="", variant="primary", scale=1.0, **kwargs) -> None:
        """Record how claim ``claim_id`` (``None``: a cross-simulator number) is measured from ``trace``.

        An id that paper_repro/claims.csv does not define raises ``UnknownClaim``."""
        if claim_id is not None:
            check_claim_id(claim_id, f"Result.measure on {backend!r}")
        if isinstance(signals, str):
            signals = (signals,)
        kw = {k: (float(v) if isinstance(v, (np.floating, float, int)) and not isinstance(v, bool) else v)
              for k, v in kwargs.items()}
        self.measurements.append(Measurement(claim_id, backend, trace, tuple(signals), metric, kw, combine,
                                             scenario, controller, label, variant, float(scale)))


M = Measurement


def force_controller(kind: str, dt: float, conv: str = "inverse", cal: dict | None = None, rnn_seed: int = 0):
    """basic / aic / avic with the calibrated impedance and initial estimates (same for all three);
    ``rnn_seed``: the network's initial-weight seed (a run's ``paper_repro.seeds.seed(ctx, "network")``)."""
    cal = calibration.load() if cal is None else cal
    imp, est = calibration.params(cal, conv)
    if kind == "avic":
        return make_force_controller("avic", dt, estimator=est,
                                     rnn=RNNParams(K_d0=imp.k, B_d0=imp.b, M_d=imp.m, seed=rnn_seed))
    return make_force_controller(kind, dt, impedance=imp, estimator=est)


def rnn_table(cal: dict | None = None) -> dict:
    """The network parameters we use (the paper's Table 1 is lost): stated as ours."""
    cal = calibration.load() if cal is None else cal
    imp, _ = calibration.params(cal, "inverse")
    p = RNNParams(K_d0=imp.k, B_d0=imp.b, M_d=imp.m)
    keys = ("n_in", "n1", "n2", "centers", "widths", "elu_alpha", "eta", "momentum", "K_min", "K_max", "B_min",
            "B_max", "zeta_min", "damping_floor", "K_d0", "B_d0", "M_d", "df_clip", "delta_max", "u_max", "seed")
    out = {}
    for k in keys:
        v = getattr(p, k)
        out[k] = np.asarray(v).ravel().tolist() if isinstance(v, np.ndarray) else v
    return out


# ------------------------------------------------------------------ your own arm (--robot; paper_repro.robot_task)
def robot_spec(ctx):
    """The ``--robot`` run's :class:`paper_repro.robot_task.RobotSpec`, or None (the project arm)."""
    return as_context(ctx).robot


def robot_model(ctx):
    """The Pinocchio model of the run's robot (the project arm without ``--robot``)."""
    spec = robot_spec(ctx)
    return RobotModel() if spec is None else spec.model()


def make_plant(backend, ctx, **options):
    """``backends.make(backend, **options)`` on the run's robot (and its tool frame)."""
    spec = robot_spec(ctx)
    if spec is None:
        return backends.make(backend, **options)
    return backends.make(backend, robot=spec.plant_urdf, tool_frame=spec.tool_frame, **options)  # derived URDF


def place(ctx, point) -> np.ndarray:
    """A task point of the project arm, placed for the run's robot (itself without ``--robot``)."""
    spec = robot_spec(ctx)
    return np.asarray(point, dtype=float) if spec is None else spec.place(point)


def initial_configuration(task, model, ctx) -> np.ndarray:
    """The task's start pose: ``task.initial_configuration(model)`` on the project arm, CLIK on another."""
    spec = robot_spec(ctx)
    if spec is None:
        return task.initial_configuration(model)
    return task_home(spec, model, task)


def joint_home(ctx, q_home, margin: float, model=None) -> np.ndarray:
    """A joint-space home of the project arm (``q_home``), as the robot's IK pose of the same (placed)
    tool pose, ``margin`` rad inside its joint limits; ``q_home`` itself without ``--robot``."""
    spec = robot_spec(ctx)
    if spec is None:
        return np.asarray(q_home, dtype=float)
    return pose_home(spec, spec.model() if model is None else model, q_home, margin, what="Fig. 8 home")
