"""pytest configuration of the reproduction checks (``python -m pytest paper_repro``)."""
import os

os.environ.setdefault("MPLBACKEND", "Agg")
