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
