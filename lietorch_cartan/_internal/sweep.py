"""Level-by-level sweeps over a kinematic tree, each one ``lax.scan`` (private).

The recursions of the toolkit visit a tree outward (parents before children) or inward
(children before parents). The bodies of one depth are independent, so a sweep processes a
whole *level* per scan step, vectorised over the level. Levels are padded to a common width
W with a dummy body, so the compiled program does not grow with the number of bodies, and the
data is laid out level-major, (depth, W, ...), so that a step needs no scatter: it reads its
parents from the previous level (a W-gather) and, inward, sends contributions to the parent
level through a constant 0/1 incidence matrix.

Per-body inputs are given as (nb + 1, ...) arrays: the nb bodies and one dummy row
(``pad``), which the padding slots read; choose its values so that the dummy's arithmetic stays
finite (an identity rotation, a unit inertia), so that values and gradients stay finite.
"""

from __future__ import annotations

import functools

import jax
import jax.numpy as jnp
import numpy as np

from lietorch_cartan.models.model import Topology


@functools.lru_cache(maxsize=256)
def schedule(top: Topology):
    """Static level data: ``rows`` (D, W) body index per slot (nb for padding), ``parent``
    (D, W) slot of the parent in the previous level (0 for roots and padding), ``incidence``
    (D, W, W) with incidence[d, p, c] = 1 iff slot c of level d hangs from slot p of level
    d − 1 (level 0 sends nothing), ``flat`` (nb,) the position d·W + slot of each body."""
    nb, levels = top.nb, top.levels
    depth, width = max(len(levels), 1), max((len(lv) for lv in levels), default=1)
    rows = np.full((depth, width), nb, dtype=np.int32)
    parent = np.zeros((depth, width), dtype=np.int32)
    incidence = np.zeros((depth, width, width))
    slot = np.zeros(nb, dtype=np.int32)
    for d, lv in enumerate(levels):
        rows[d, : len(lv)] = lv
        slot[lv] = np.arange(len(lv))
        if d > 0:
            parent[d, : len(lv)] = slot[top.parent_array[lv]]
            incidence[d, parent[d, : len(lv)], np.arange(len(lv))] = 1.0
    flat = top.depth * width + slot
    return rows, parent, incidence, flat


def pad(x, fill):
    """Append the dummy row (``fill`` broadcast to a row of x) to a per-body (nb, ...) x."""
    x = jnp.asarray(x)
    row = jnp.broadcast_to(jnp.asarray(fill, x.dtype), (1,) + x.shape[1:])
    return jnp.concatenate([x, row], axis=0)


def _by_level(top: Topology, padded):
    rows = jnp.asarray(schedule(top)[0])
    return jax.tree_util.tree_map(lambda x: x[rows], padded)


def _by_body(top: Topology, levelled):
    flat = jnp.asarray(schedule(top)[3])
    return jax.tree_util.tree_map(
        lambda y: y.reshape((-1,) + y.shape[2:])[flat], levelled)


def outward(top: Topology, step, base, inputs):
    """Parents before children: ``values_i = step(values_parent, inputs_i)`` vectorised over
    a level. ``base``: the base's values (a pytree of single-body arrays); ``inputs``: pytree
    of padded (nb + 1, ...) arrays. Returns the values of all bodies, (nb, ...) leaves."""
    _, parent, _, _ = schedule(top)
    width = parent.shape[1]
    carry = jax.tree_util.tree_map(lambda b: jnp.broadcast_to(b, (width,) + b.shape), base)

    def body(prev, xs):
        pslot, x = xs
        new = step(jax.tree_util.tree_map(lambda c: c[pslot], prev), x)
        return new, new

    _, ys = jax.lax.scan(body, carry, (jnp.asarray(parent), _by_level(top, inputs)))
    return _by_body(top, ys)


def inward(top: Topology, step, inputs, zero):
    """Children before parents: ``outputs_i, send_i = step(inputs_i, received_i)`` with
    ``received_i`` the sum of ``send`` over the children of i (``zero`` for leaves: a pytree
    of single-body arrays shaped like ``send``). Returns ``outputs`` of all bodies."""
    _, _, incidence, _ = schedule(top)
    width = incidence.shape[1]
    carry = jax.tree_util.tree_map(lambda z: jnp.broadcast_to(z, (width,) + z.shape), zero)

    def body(received, xs):
        A, x = xs
        out, send = step(x, received)
        to_parents = jax.tree_util.tree_map(
            lambda s: jnp.sum(A.reshape(A.shape + (1,) * (s.ndim - 1)).astype(s.dtype)
                              * s[None], axis=1), send)
        return to_parents, out

    _, ys = jax.lax.scan(body, carry, (jnp.asarray(incidence), _by_level(top, inputs)),
                         reverse=True)
    return _by_body(top, ys)
