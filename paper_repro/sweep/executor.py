"""The sweep's executors: the shared ones of :mod:`paper_repro.executor` (serial or dask).

``make_executor("serial" | "dask", jobs, scheduler)``: with no scheduler, dask starts a
``LocalCluster(n_workers=jobs, threads_per_worker=1, processes=True)``; a scheduler address
(``"tcp://host:8786"``) connects a ``Client`` to a separately started cluster
(``dask scheduler`` + ``dask worker ADDRESS``, with the repository on ``PYTHONPATH``).  Each
worker reports its code version before it gets work and is refused by name when it runs other
code; no worker within ``worker_timeout`` seconds, or none left mid-sweep, stops the sweep with
one line (``ClusterError``).
"""
from __future__ import annotations

import paper_repro.executor as _executor
from core.errors import InvalidParameter
from paper_repro.executor import ROOT, WORKER_TIMEOUT, ClusterError, DaskExecutor, SerialExecutor
from paper_repro.executor import make_executor as _make
from paper_repro.sweep.cache import code_version

__all__ = ["SerialExecutor", "DaskExecutor", "make_executor", "ROOT", "ClusterError", "WORKER_TIMEOUT"]


def make_executor(backend: str, jobs: int = 1, scheduler: str | None = None, worker_timeout: float | None = None,
                  timeout: float | None = None):
    """``backend`` in {"serial", "dask"}; a scheduler address implies dask.  Every dask worker reports its
    code version (``engine.code_version``, the cache key) before it gets work; another one is refused.
    ``timeout``/``worker_timeout`` None: ``paper_repro.executor.CONNECT_TIMEOUT``/``WORKER_TIMEOUT`` (read now)."""

    if scheduler is not None:
        backend = "dask"
    if backend not in ("serial", "dask"):
        raise InvalidParameter("executor", backend, "'serial' or 'dask'")
    if backend == "serial":
        return _make("serial", jobs)
    return _make("dask", jobs, scheduler, timeout=_executor.CONNECT_TIMEOUT if timeout is None else timeout,
                 worker_timeout=_executor.WORKER_TIMEOUT if worker_timeout is None else worker_timeout,
                 version=code_version)
