"""hfpc-suite's engine-neutral core: control laws, models, metrics, the process model (docs/ARCHITECTURE.md)."""
from core._kernel_cache import ensure_fresh as _ensure_fresh

_ensure_fresh()  # numba's disk cache keyed on the content of every kernel source (core/_kernel_cache.py)
