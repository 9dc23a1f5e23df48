"""Force loop of the controller core: contact (38), impedance (39)-(41), adaptive
estimator (47)-(57), recurrent variable-impedance network (60)-(62), controllers.

The paper's force laws are in :mod:`core.force.paper`, the reconstruction variants in
:mod:`core.force.variants`; every law registers itself in :mod:`core.force.registry`
(docs/ARCHITECTURE.md, "Layouts and laws").

See docs/RECONSTRUCTION.md (section F) for every reconstruction choice.
"""
from core.force.contact import InclinedPlane, Plane, SplineSurface, contact_force
from core.force.controllers import (
    AICController,
    AVICController,
    BasicImpedanceController,
    make_force_controller,
)
from core.force.estimator import (
    AdaptiveEnvironmentEstimator,
    EstimatorState,
    KalmanEnvironmentEstimator,
    lyapunov_V,
)
from core.force.impedance import ImpedanceFilter, ImpedanceState
from core.force.params import (
    ContactParams,
    EstimatorParams,
    ImpedanceParams,
    KalmanEstimatorParams,
    RNNParams,
)
from core.force.rnn import ImpedanceRNNLearner, RNNState

__all__ = [
    "ContactParams",
    "ImpedanceParams",
    "EstimatorParams",
    "RNNParams",
    "KalmanEstimatorParams",
    "contact_force",
    "Plane",
    "InclinedPlane",
    "SplineSurface",
    "ImpedanceState",
    "ImpedanceFilter",
    "EstimatorState",
    "AdaptiveEnvironmentEstimator",
    "KalmanEnvironmentEstimator",
    "lyapunov_V",
    "ImpedanceRNN",
    "ImpedanceRNNLearner",
    "RNNState",
    "BasicImpedanceController",
    "AICController",
    "AVICController",
    "PaperLawTwin",
    "make_force_controller",
]


def __getattr__(name: str):
    # the torch-backed names are imported on first use (importing torch is slow)
    if name == "ImpedanceRNN":
        from core.force.rnn_net import ImpedanceRNN
        return ImpedanceRNN
    if name == "PaperLawTwin":
        from core.force.paper.twin import PaperLawTwin
        return PaperLawTwin
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
