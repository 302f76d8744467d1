"""Numerical derivatives of sampled signals: Savitzky–Golay filters and central differences.

``savgol_filter`` is a JAX implementation of ``scipy.signal.savgol_filter`` with the same
arguments (window_length, polyorder, deriv, delta, axis, mode, cval) and the same results
(tests/test_mocap.py: every mode and derivative order to 1e-12). The coefficients are the
least-squares polynomial fit computed here with NumPy (static arguments); ``delta`` may be
traced. Modes 'mirror', 'nearest', 'wrap', 'constant' extend the signal as
``scipy.ndimage`` does ('mirror' = d c b | a b c d | c b a), 'interp' fits a polynomial of
degree ``polyorder`` to the first and last ``window_length`` samples and evaluates it for
the ``window_length // 2`` outputs at each end.

``central_difference`` is the two-sided Euler formula of Lasenby et al. eq. 55,
(x_{k+1} − x_{k−1})/2P and (x_{k+1} − 2x_k + x_{k−1})/P², with second-order one-sided
formulas at the two ends (the notes leave the ends open).
"""

from __future__ import annotations

import functools
import math

import jax.numpy as jnp
import numpy as np

MODES = ("mirror", "constant", "nearest", "wrap", "interp")
_PAD = {"mirror": "reflect", "constant": "constant", "nearest": "edge", "wrap": "wrap"}


def _check(window_length, polyorder, deriv, mode):
    for name, v in (("window_length", window_length), ("polyorder", polyorder), ("deriv", deriv)):
        if not isinstance(v, (int, np.integer)) or isinstance(v, bool):
            raise TypeError(f"savgol_filter: {name} must be an int, got {v!r}")
    if window_length < 1:
        raise ValueError(f"savgol_filter: window_length must be positive, got {window_length}")
    if not 0 <= polyorder < window_length:
        raise ValueError(f"savgol_filter: polyorder must be in [0, window_length), got {polyorder}")
    if deriv < 0:
        raise ValueError(f"savgol_filter: deriv must be nonnegative, got {deriv}")
    if mode not in MODES:
        raise ValueError(f"savgol_filter: mode must be one of {MODES}, got {mode!r}")


def _fit_matrix(t: np.ndarray, t_eval: np.ndarray, polyorder: int, deriv: int) -> np.ndarray:
    """Rows: weights giving the deriv-th derivative at t_eval of the LS polynomial on t.

    The fit is done in the centred, scaled variable s = (t − t̄)/h (well conditioned), and
    the derivative rescaled by h^−deriv.
    """
    centre = 0.5 * (t[0] + t[-1])
    h = max(0.5 * (t[-1] - t[0]), 1.0)
    s, s_eval = (t - centre) / h, (t_eval - centre) / h
    A = s[:, None] ** np.arange(polyorder + 1)[None, :]
    pinv = np.linalg.pinv(A)  # (polyorder+1, len(t))
    p = np.arange(polyorder + 1)
    falling = np.array([math.perm(int(k), deriv) for k in p], dtype=float)  # k!/(k−d)!
    powers = np.clip(p - deriv, 0, None)
    V = falling[None, :] * s_eval[:, None] ** powers[None, :]
    return (V @ pinv) / h**deriv


@functools.cache
def savgol_weights(window_length: int, polyorder: int, deriv: int):
    """(centre weights (window_length,), left-edge (half, window), right-edge (half, window),
    offset) for delta = 1; output i = Σⱼ w[j] x[i + j − offset] in the interior."""
    half = window_length // 2
    pos = half - 0.5 if window_length % 2 == 0 else half
    t = np.arange(window_length, dtype=float)
    centre = _fit_matrix(t - pos, np.zeros(1), polyorder, deriv)[0]
    left = _fit_matrix(t, np.arange(half, dtype=float), polyorder, deriv)
    right = _fit_matrix(t, np.arange(window_length - half, window_length, dtype=float),
                        polyorder, deriv)
    offset = half if window_length % 2 else half - 1
    return centre, left, right, offset


def savgol_filter(x, window_length: int, polyorder: int, deriv: int = 0, delta=1.0,
                  axis: int = -1, mode: str = "interp", cval: float = 0.0):
    """Savitzky–Golay filter of x along ``axis``, as ``scipy.signal.savgol_filter``."""
    _check(window_length, polyorder, deriv, mode)
    x = jnp.asarray(x)
    if not jnp.issubdtype(x.dtype, jnp.floating):
        x = x.astype(jnp.float64)
    x = jnp.moveaxis(x, axis, -1)
    n = x.shape[-1]
    scale = 1.0 / jnp.asarray(delta, x.dtype) ** deriv
    if deriv > polyorder:
        return jnp.moveaxis(jnp.zeros_like(x), -1, axis)
    centre, left, right, offset = savgol_weights(window_length, polyorder, deriv)
    before, after = offset, window_length - 1 - offset
    if mode == "interp":
        if window_length > n:
            raise ValueError("savgol_filter: with mode='interp', window_length must be at most "
                             f"the length of x along axis ({n}), got {window_length}")
        xp = jnp.pad(x, [(0, 0)] * (x.ndim - 1) + [(before, after)])
    elif mode == "constant":
        xp = jnp.pad(x, [(0, 0)] * (x.ndim - 1) + [(before, after)], constant_values=cval)
    else:
        xp = jnp.pad(x, [(0, 0)] * (x.ndim - 1) + [(before, after)], mode=_PAD[mode])
    c = jnp.asarray(centre, x.dtype)
    y = sum(c[j] * xp[..., j:j + n] for j in range(window_length))
    if mode == "interp":
        half = window_length // 2
        head = jnp.einsum("ij,...j->...i", jnp.asarray(left, x.dtype), x[..., :window_length])
        tail = jnp.einsum("ij,...j->...i", jnp.asarray(right, x.dtype), x[..., n - window_length:])
        y = jnp.concatenate([head, y[..., half:n - half], tail], axis=-1) if half else y
    return jnp.moveaxis(y * scale, -1, axis)


def central_difference(x, dt, deriv: int = 1, axis: int = 0):
    """First or second derivative by central differences (eq. 55), second order everywhere.

    Interior: (x_{k+1} − x_{k−1})/(2 dt) and (x_{k+1} − 2x_k + x_{k−1})/dt². Ends: the
    one-sided formulas (−3x₀ + 4x₁ − x₂)/(2 dt) and (2x₀ − 5x₁ + 4x₂ − x₃)/dt² (mirrored).
    """
    if deriv not in (1, 2):
        raise ValueError(f"central_difference: deriv must be 1 or 2, got {deriv!r}")
    x = jnp.moveaxis(jnp.asarray(x), axis, 0)
    need = 3 if deriv == 1 else 4
    if x.shape[0] < need:
        raise ValueError(f"central_difference: need at least {need} samples, got {x.shape[0]}")
    dt = jnp.asarray(dt, x.dtype)
    if deriv == 1:
        mid = (x[2:] - x[:-2]) / (2 * dt)
        first = (-3 * x[0] + 4 * x[1] - x[2]) / (2 * dt)
        last = (3 * x[-1] - 4 * x[-2] + x[-3]) / (2 * dt)
    else:
        mid = (x[2:] - 2 * x[1:-1] + x[:-2]) / dt**2
        first = (2 * x[0] - 5 * x[1] + 4 * x[2] - x[3]) / dt**2
        last = (2 * x[-1] - 5 * x[-2] + 4 * x[-3] - x[-4]) / dt**2
    return jnp.moveaxis(jnp.concatenate([first[None], mid, last[None]], axis=0), 0, axis)
