"""Small compiled pieces of the AVIC network variants (issue 8: the ``activation`` axis), and their numpy twins.

First hidden layer (61), one forward and one backward piece per reading of "c_i, b_i are the
height and width parameters of the activation function" (``s_i = |x - c_i|^2``, ``b_i`` the width):

============== ===================================== ============================================
activation     h_i(x)                                reading
============== ===================================== ============================================
gauss_centre   exp(-s_i / 2 b_i^2)                   c_i the centre (today's kernel:
                                                     :func:`core.force.rnn_kernels.gauss_hidden`)
gauss_amplitude c_i1 exp(-|x|^2 / 2 b_i^2)           c_i read literally as the height (the first
                                                     column of the c slot; others unused)
cauchy         1 / (1 + s_i / b_i^2)                 the inverse-proportional kernel of "the force
                                                     error is inversely proportional to ..."
rising         1 - exp(-s_i / 2 b_i^2)               the unit rises with the distance from its
                                                     centre (with |dF| for c_i = 0)
============== ===================================== ============================================

A backward piece reads dL/dh_i from the b slots of ``grad`` (where
:func:`core.force.rnn_kernels.layer2_grad` leaves it) and writes the c and b slots, as
:func:`core.force.rnn_kernels.gauss_hidden_grad` does for the Gaussian.  The numpy twins
(``HIDDEN_NUMPY``) give the initialisation (:func:`core.force.rnn_init.init_theta`) the same layer.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from core.force.rnn_init import gauss_hidden_numpy
from core.force.rnn_kernels import _layout

__all__ = ["ACTIVATIONS", "gauss_amplitude_hidden", "gauss_amplitude_grad", "cauchy_hidden", "cauchy_grad",
           "rising_hidden", "rising_grad", "HIDDEN_NUMPY"]

ACTIVATIONS = ("gauss_centre", "gauss_amplitude", "cauchy", "rising")


@njit(cache=True, inline="always")
def _dist2(theta, x, i, n_in):
    s = 0.0
    for d in range(n_in):
        u = x[d] - theta[i * n_in + d]
        s += u * u
    return s


@njit(cache=True, inline="always")
def _norm2(x, n_in):
    s = 0.0
    for d in range(n_in):
        s += x[d] * x[d]
    return s


# ----------------------------------------------------------------------------- gauss_amplitude
@njit(cache=True)
def gauss_amplitude_hidden(cfg, theta, x, h):
    """``h_i = c_i exp(-|x|^2 / (2 b_i^2))``, c_i the height (c slot, first column)."""
    n_in, n1, _, ob, _, _, _, _, _ = _layout(cfg)
    s = _norm2(x, n_in)
    for i in range(n1):
        bw = theta[ob + i]
        h[i] = theta[i * n_in] * math.exp(-s / (2.0 * (bw * bw)))


@njit(cache=True)
def gauss_amplitude_grad(cfg, theta, x, h, grad):
    n_in, n1, _, ob, _, _, _, _, _ = _layout(cfg)
    s = _norm2(x, n_in)
    for i in range(n1):
        gh = grad[ob + i]
        bw = theta[ob + i]
        g = math.exp(-s / (2.0 * (bw * bw)))
        grad[i * n_in] = gh * g
        for d in range(1, n_in):
            grad[i * n_in + d] = 0.0
        grad[ob + i] = gh * theta[i * n_in] * g * s / (bw * bw * bw)


# ----------------------------------------------------------------------------- cauchy
@njit(cache=True)
def cauchy_hidden(cfg, theta, x, h):
    """``h_i = 1 / (1 + |x - c_i|^2 / b_i^2)``."""
    n_in, n1, _, ob, _, _, _, _, _ = _layout(cfg)
    for i in range(n1):
        bw = theta[ob + i]
        h[i] = 1.0 / (1.0 + _dist2(theta, x, i, n_in) / (bw * bw))


@njit(cache=True)
def cauchy_grad(cfg, theta, x, h, grad):
    n_in, n1, _, ob, _, _, _, _, _ = _layout(cfg)
    for i in range(n1):
        gh = grad[ob + i]
        bw = theta[ob + i]
        hh = h[i] * h[i]
        s = 0.0
        for d in range(n_in):
            u = x[d] - theta[i * n_in + d]
            s += u * u
            grad[i * n_in + d] = gh * 2.0 * hh * u / (bw * bw)
        grad[ob + i] = gh * 2.0 * hh * s / (bw * bw * bw)


# ----------------------------------------------------------------------------- rising
@njit(cache=True)
def rising_hidden(cfg, theta, x, h):
    """``h_i = 1 - exp(-|x - c_i|^2 / (2 b_i^2))``."""
    n_in, n1, _, ob, _, _, _, _, _ = _layout(cfg)
    for i in range(n1):
        bw = theta[ob + i]
        h[i] = -math.expm1(-_dist2(theta, x, i, n_in) / (2.0 * (bw * bw)))


@njit(cache=True)
def rising_grad(cfg, theta, x, h, grad):
    n_in, n1, _, ob, _, _, _, _, _ = _layout(cfg)
    for i in range(n1):
        gh = grad[ob + i]
        bw = theta[ob + i]
        s = 0.0
        for d in range(n_in):
            u = x[d] - theta[i * n_in + d]
            s += u * u
        g = math.exp(-s / (2.0 * (bw * bw)))
        for d in range(n_in):
            grad[i * n_in + d] = -gh * g * (x[d] - theta[i * n_in + d]) / (bw * bw)
        grad[ob + i] = -gh * g * s / (bw * bw * bw)


# ----------------------------------------------------------------------------- numpy twins (initialisation)
def _gauss_amplitude_numpy(x, c, bw):
    return c[:, 0] * np.exp(-np.sum(x * x, axis=-1)[..., None] / (2.0 * bw * bw))


def _cauchy_numpy(x, c, bw):
    return 1.0 / (1.0 + np.sum((x[..., None, :] - c) ** 2, axis=-1) / (bw * bw))


def _rising_numpy(x, c, bw):
    return -np.expm1(-np.sum((x[..., None, :] - c) ** 2, axis=-1) / (2.0 * bw * bw))


#: activation -> numpy first layer ``(x (..., n_in), c (n1, n_in), b (n1,)) -> h (..., n1)``
HIDDEN_NUMPY = {"gauss_centre": gauss_hidden_numpy, "gauss_amplitude": _gauss_amplitude_numpy,
                "cauchy": _cauchy_numpy, "rising": _rising_numpy}
