"""Value checks of group inputs and the opt-in debug mode (one mechanism for the package).

Two kinds of problem, two answers:

- **Static** (shape, dtype): always a ``ValueError``/``TypeError`` at trace time naming the
  argument (``base.as_real``). Integer and boolean input is promoted to the default float dtype;
  float16/bfloat16 and complex input are refused (``TypeError``).
- **Values** (non-finite numbers, a quaternion that is not unit beyond tolerance, a matrix that
  is not a rotation or is a reflection, a bad homogeneous row): the checked constructors
  (``SO3.from_quaternion``, ``from_matrix`` of every group, ``DualQuaternion.from_quaternions``,
  ``SE2.from_unit_complex``) raise a ``ValueError`` at once when their input is concrete (not
  traced). Traced values cannot be inspected at trace time; for them, and for non-finite input
  to *every* public group function, turn on the debug mode::

      with lietorch_cartan.groups.debug():          # or groups.set_debug(True)
          jax.jit(f)(x)                             # checks run inside the compiled code

  which wraps the checked arrays in ``equinox.error_if`` (an ``EqxRuntimeError`` names the
  argument and what is wrong). Off (the default) nothing is added to the traced program: it is
  identical to a program without checks. The flag is read when a function is traced: the
  group operations key their compilation cache on it, but a function *you* jitted keeps the
  behaviour it was traced with — set the flag before its first call (or re-jit it).

The raw constructors ``SO3(wxyz)``, ``SE3(rotation, t)``, ``DualQuaternion(real, dual)``,
``SE2(z, t)`` check shapes and dtypes only (they are the fast path used inside the package and
accept e.g. scaled quaternions for ``normalize``).
"""

from __future__ import annotations

import contextlib

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

__all__ = ["debug", "debug_enabled", "default_atol", "set_debug"]

_DEBUG = False


def set_debug(enabled: bool) -> None:
    """Turn the debug mode (value checks under jit, ``equinox.error_if``) on or off."""
    global _DEBUG
    _DEBUG = bool(enabled)


def debug_enabled() -> bool:
    """Whether the debug mode is on."""
    return _DEBUG


@contextlib.contextmanager
def debug(enabled: bool = True):
    """Context manager: the debug mode on (or off) inside the block, restored after."""
    previous = _DEBUG
    set_debug(enabled)
    try:
        yield
    finally:
        set_debug(previous)


def default_atol(dtype) -> float:
    """The tolerance of the unit-norm / orthogonality checks: max(1e-6, 1000 eps) —
    1e-6 in float64, 1.2e-4 in float32."""
    return max(1e-6, 1000.0 * float(jnp.finfo(dtype).eps))


def _is_traced(x) -> bool:
    return isinstance(x, jax.core.Tracer)


def check_values(arrays, problems, name: str):
    """``arrays`` (a tuple), each checked against ``problems``.

    ``problems`` is a list of ``(bad, what)``: ``bad(xp, *arrays)`` → boolean array over the
    batch, True where the value is wrong (``xp`` is numpy on concrete input, jax.numpy under
    tracing), ``what`` a phrase for the message. Concrete input: ``ValueError``
    now, naming ``name``, the problem, how many entries fail and the first one. Traced input:
    ``equinox.error_if`` in debug mode, unchanged otherwise. Returns ``arrays``.
    """
    arrays = tuple(arrays)
    if not any(_is_traced(a) for a in arrays):
        host = tuple(np.asarray(a) for a in arrays)
        for bad, what in problems:
            mask = np.asarray(bad(np, *host))
            if mask.any():
                if mask.ndim == 0:
                    raise ValueError(f"{name}: {what}")
                where = tuple(int(i) for i in np.argwhere(mask)[0])
                raise ValueError(f"{name}: {what} ({int(mask.sum())} of {mask.size} in the "
                                 f"batch; the first at index {where})")
        return arrays
    if not _DEBUG:
        return arrays
    for bad, what in problems:
        pred = jnp.any(bad(jnp, *arrays))
        arrays = tuple(eqx.error_if(a, pred, f"{name}: {what}") for a in arrays)
    return arrays


def nonfinite(xp, *arrays):
    """True over the broadcast batch where a component of any array is NaN or ±Inf."""
    out = False
    for a in arrays:
        out = out | ~xp.all(xp.isfinite(a), axis=-1)
    return out


#: the ``problems`` entry of a finiteness check
FINITE = (nonfinite, "non-finite value (NaN or Inf)")


def debug_finite(x, name: str):
    """In debug mode: ``x`` with a check that it is finite (concrete: ValueError now; traced:
    ``equinox.error_if``). Off: ``x`` untouched."""
    if not _DEBUG:
        return x
    (x,) = check_values((x,), [(lambda xp, a: ~xp.all(xp.isfinite(a)), FINITE[1])], name)
    return x
