"""core.compile_time counts numba compilations (outermost only) and not calls of compiled kernels."""
import numpy as np
from numba import njit

from core import compile_time


def test_counts_a_compilation_once():
    compile_time.install()
    compile_time.install()  # idempotent: one listener

    @njit
    def inner(x):
        return x * 2.0

    @njit
    def outer(x):
        return inner(x) + 1.0

    s0, k0 = compile_time.seconds(), compile_time.kernels()
    assert outer(np.float64(1.0)) == 3.0
    s1, k1 = compile_time.seconds(), compile_time.kernels()
    assert s1 > s0 and k1 - k0 >= 2  # outer and inner compiled, the time counted once (outermost)
    outer(np.float64(2.0))  # a compiled call: nothing more
    assert compile_time.seconds() == s1 and compile_time.kernels() == k1


def test_a_claim_makes_another_process_wait_for_the_cache_entry(tmp_path, monkeypatch):
    """``claimed`` / ``await_claim``: a kernel claimed by a live process (the cold-start helper) is waited for until
    its cache index appears; without a claim, or once the kernel is compiled here, there is no wait."""
    import os
    import subprocess
    import sys
    import types

    from core import compile_time as ct

    index = tmp_path / "k.nbi"
    disp = types.SimpleNamespace(overloads={}, _cache=types.SimpleNamespace(
        _cache_file=types.SimpleNamespace(_index_path=str(index))))
    assert ct.await_claim(disp) == 0.0  # no claim
    with ct.claimed(disp):
        assert (tmp_path / "k.nbi.claim").read_text() == str(os.getpid())
        assert ct.await_claim(disp) < 0.1  # our own claim: no wait
    assert not (tmp_path / "k.nbi.claim").exists()
    # another live process holds the claim and writes the index after ~0.5 s
    other = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(30)"])
    try:
        (tmp_path / "k.nbi.claim").write_text(str(other.pid))
        writer = subprocess.Popen([sys.executable, "-c", f"import time; time.sleep(0.5); open({str(index)!r}, 'w')"])
        waited = ct.await_claim(disp)
        writer.wait()
        assert index.exists() and 0.3 < waited < 20
        index.unlink()
        disp.overloads["sig"] = object()  # compiled here already: no wait
        assert ct.await_claim(disp) == 0.0
    finally:
        other.kill()
        other.wait()
    disp.overloads.clear()
    assert ct.await_claim(disp) < 0.1  # the claimer is dead: no wait
    with ct.claimed(disp):  # a dead process's claim is taken over
        assert (tmp_path / "k.nbi.claim").read_text() == str(os.getpid())
