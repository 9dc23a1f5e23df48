"""Position loop of the controller core: NDOB (5)-(11), NFTSMC (12)-(25), baselines, Fig. 7 surfaces."""
from core.position.baselines import PIDState, pid_torque, smc_surface, smc_switch, smc_torque
from core.position.nftsmc import (
    nftsmc_accel,
    nftsmc_equivalent_accel,
    nftsmc_equivalent_torque,
    nftsmc_reaching_accel,
    nftsmc_sdot,
    nftsmc_surface,
    nftsmc_torque,
)
from core.position.observer import DOBState, dob_estimate, dob_init, dob_lyapunov, dob_update

__all__ = [
    "DOBState", "dob_init", "dob_estimate", "dob_update", "dob_lyapunov",
    "nftsmc_surface", "nftsmc_sdot", "nftsmc_equivalent_accel", "nftsmc_reaching_accel",
    "nftsmc_accel", "nftsmc_equivalent_torque", "nftsmc_torque",
    "PIDState", "pid_torque", "smc_surface", "smc_switch", "smc_torque",
]
