"""Grinding process model (engine-neutral): Preston removal map, depth profile, process disturbances.

``preston``: :class:`PrestonParams`, :class:`RemovalGrid`, :func:`removal_map`;
``profile``: centre-line profile, over/under-grinding lengths, roughness proxy and hook,
profile metrics; ``disturbances``: :class:`ProcessDisturbance`, :class:`ProcessSurface`;
``spindle``: :class:`Spindle` (speed -> spindle-vibration frequency); ``signals``: domain/vibration metrics.
No simulator, no ``backends``, no ``paper_repro`` import (docs/RECONSTRUCTION.md, last section).
"""
from core.process.disturbances import PathCoordinate, ProcessDisturbance, ProcessSurface
from core.process.preston import (
    K_P_BAND,
    K_P_DEFAULT,
    K_P_RANGE,
    PrestonParams,
    RemovalGrid,
    patch_size,
    peripheral_speed,
    relative_speed,
    removal_map,
    removal_rate,
    removed_volume,
)
from core.process.profile import (
    ISO4288_SAMPLING_LENGTH,
    PROFILE_METRICS,
    apply_roughness_hook,
    band_lengths,
    centre_profile,
    segment_std,
)
from core.process.spindle import POWER_RANGE_W, RPM_MAX, Spindle

__all__ = ["PrestonParams", "RemovalGrid", "removal_map", "removal_rate", "removed_volume", "patch_size",
           "peripheral_speed", "relative_speed", "K_P_BAND", "K_P_DEFAULT", "K_P_RANGE", "centre_profile",
           "band_lengths", "segment_std", "apply_roughness_hook", "PROFILE_METRICS", "ISO4288_SAMPLING_LENGTH",
           "ProcessDisturbance", "ProcessSurface", "PathCoordinate", "Spindle", "RPM_MAX",
           "POWER_RANGE_W"]
