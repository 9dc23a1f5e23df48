"""A tolerance spec of claims.csv (``rel:0.1``, ``range:a:b``, ...) and the registry's error: a leaf
module, so that the registry (which checks every row against the tolerance rule on load) and the
tolerance rule (which compares specs) both import it without importing each other."""
from __future__ import annotations

__all__ = ["RegistryError", "parse_tolerance"]


class RegistryError(ValueError):
    pass


def parse_tolerance(spec: str) -> tuple[str, tuple[float, ...]]:
    """``"rel:0.1"`` -> ("rel", (0.1,)); raises RegistryError on a malformed spec."""
    parts = spec.split(":")
    op = parts[0]
    arity = {"rel": 1, "abs": 1, "factor": 1, "lt": 1, "le": 1, "gt": 1, "ge": 1, "range": 2, "none": 0}
    if op not in arity or len(parts) - 1 != arity[op]:
        raise RegistryError(f"bad tolerance {spec!r}")
    try:
        vals = tuple(float(p) for p in parts[1:])
    except ValueError:
        raise RegistryError(f"bad tolerance {spec!r}") from None
    return op, vals
