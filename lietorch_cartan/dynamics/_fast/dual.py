"""Sparse forward-mode scalars: derivatives of the unrolled recursions at trace time.

A ``Dual`` is a primal scalar with a dict of tangents, one per seeded direction; a
direction that a value does not depend on is absent rather than zero. Running an
algorithm of `algorithms` on Duals seeded at q_j and qd_j therefore does work only where
the tree puts it: q_j moves body j's subtree outward and the forces of its support inward
(the sparsity that Carpentier & Mansard's analytical RNEA derivatives exploit, RSS 2018),
and the program emitted is straight-line code with no zero tangent in it.
"""

from __future__ import annotations

from collections.abc import Hashable

import jax

from lietorch_cartan.dynamics._fast import scalar as s


def _tangents(x) -> dict:
    return x.t if isinstance(x, Dual) else {}


def _primal(x):
    return x.v if isinstance(x, Dual) else x


def make(v, t: dict):
    """A Dual, or the primal itself when no tangent survives."""
    t = {k: x for k, x in t.items() if not s.is_zero(x)}
    return Dual(v, t) if t else v


class Dual:
    __slots__ = ("v", "t")

    def __init__(self, v, t: dict):
        self.v, self.t = v, t

    def __add__(self, o):
        t = dict(self.t)
        for k, x in _tangents(o).items():
            t[k] = s.add(t[k], x) if k in t else x
        return make(s.add(self.v, _primal(o)), t)

    __radd__ = __add__

    def __neg__(self):
        return make(-self.v, {k: -x for k, x in self.t.items()})

    def __sub__(self, o):
        return self + (-o if isinstance(o, Dual) else s.sub(0.0, o))

    def __rsub__(self, o):
        return (-self) + o

    def __mul__(self, o):
        if not isinstance(o, Dual):
            return make(s.mul(self.v, o), {k: s.mul(o, x) for k, x in self.t.items()})
        t = {k: s.mul(o.v, x) for k, x in self.t.items()}
        for k, x in o.t.items():
            t[k] = s.add(t[k], s.mul(self.v, x)) if k in t else s.mul(self.v, x)
        return make(s.mul(self.v, o.v), t)

    __rmul__ = __mul__

    def __truediv__(self, o):
        return self * (1.0 / o if not isinstance(o, Dual) else o.reciprocal())

    def __rtruediv__(self, o):
        return self.reciprocal() * o

    def reciprocal(self):
        r = s.div(1.0, self.v)
        r2 = s.mul(r, r)
        return make(r, {k: s.sub(0.0, s.mul(r2, x)) for k, x in self.t.items()})

    def sincos(self):
        sn, c = s.sincos(self.v)
        return (make(sn, {k: s.mul(c, x) for k, x in self.t.items()}),
                make(c, {k: s.sub(0.0, s.mul(sn, x)) for k, x in self.t.items()}))


def seed(values, key: Hashable, index_offset: int = 0):
    """Row i of ``values`` as a Dual with unit tangent in direction (key, i)."""
    return [Dual(values[i], {(key, i + index_offset): 1.0}) for i in range(_len(values))]


def _len(values) -> int:
    return values.shape[0] if hasattr(values, "shape") else len(values)


def tangent(x, key: Hashable):
    """d x / d(direction key) (0.0 when x does not depend on it)."""
    return _tangents(x).get(key, 0.0)


def primal(x):
    return _primal(x)


jax.tree_util.register_pytree_node(
    Dual,
    lambda d: ((d.v, *d.t.values()), tuple(d.t.keys())),
    lambda keys, ch: Dual(ch[0], dict(zip(keys, ch[1:]))),
)
