"""Opt-in progress display of the solvers: a tqdm bar driven from inside the jitted loop by
ordered ``jax.debug.callback`` calls that are dropped under ``jax.vmap`` (a batched solve is
silent), so the display costs nothing when off and never prints once per batch element."""

from __future__ import annotations

import jax
from jax.custom_batching import custom_vmap
from tqdm.auto import tqdm


def _host(fn):
    """(token, *values) -> token, calling fn(*values) on the host when not batched."""
    @custom_vmap
    def call(token, *values):
        jax.debug.callback(fn, *values, ordered=True)
        return token

    @call.def_vmap
    def _batched(axis_size, in_batched, token, *values):  # under vmap: no callback
        return token, in_batched[0]

    return call


class Bar:
    """The display of one solve of at most ``total`` iterations; ``start(token, cost)``,
    ``update(token, it, cost, *fields)`` and ``close(token, it, cost, converged, failed)``
    are called in the traced loop and pass ``token`` through unchanged."""

    def __init__(self, desc: str, total: int, fields: tuple[str, ...]):
        self.desc, self.total, self.fields, self.bar = desc, total, fields, None
        self.start = _host(self._start)
        self.update = _host(self._update)
        self.close = _host(self._close)

    def _start(self, cost):
        self.bar = tqdm(total=self.total, desc=self.desc, unit="it", dynamic_ncols=True)
        self.bar.set_postfix_str(f"cost={float(cost):.6g}")

    def _update(self, it, cost, *values):
        self.bar.n = int(it)
        self.bar.set_postfix_str(f"cost={float(cost):.6g}, " + ", ".join(
            f"{k}={float(v):.2e}" for k, v in zip(self.fields, values)), refresh=False)
        self.bar.refresh()

    def _close(self, it, cost, converged, failed):
        status = "converged" if converged else "failed" if failed else "stopped at max_iter"
        self.bar.n = int(it)
        self.bar.set_postfix_str(f"cost={float(cost):.6g}, {status}", refresh=False)
        self.bar.close()
