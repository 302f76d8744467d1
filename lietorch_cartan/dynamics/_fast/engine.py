"""One model's kernels: the computation-frame tree, the backend, the programs' runners.

Engines are keyed by the model's *numbers* (its `Tree`), not the model object: a second
model with the same topology and parameters (a reload, ``eqx.tree_at`` to an equal value)
reuses the compiled kernels, and the number of native libraries loaded into the process is
the number of distinct models. ``gravity`` is folded into the kernels when concrete; a
traced gravity (``None`` here) is a kernel input of 3 rows per sample. An engine with
``inertia_input`` is keyed by the model's geometry alone and takes the inertial parameters
as an input of 10 rows per body (`tree.inertia_rows`): one kernel for every mass
distribution (traced masses: gradients, domain randomisation, identification).
"""

from __future__ import annotations

import functools
import weakref

import jax

from lietorch_cartan.dynamics._fast import native
from lietorch_cartan.dynamics._fast.programs import BACKENDS, Program, runner
from lietorch_cartan.dynamics._fast.tree import Tree, tree_from_model


def resolve_backend(backend: str) -> str:
    """``"auto"``: native on CPU when a C++ compiler is found, else xla."""
    if backend == "auto":
        return "native" if jax.default_backend() == "cpu" and native.available() else "xla"
    if backend not in BACKENDS:
        raise ValueError(f"unknown backend {backend!r}; choose from {('auto',) + BACKENDS}")
    if backend == "native" and not native.available():
        raise ValueError(f"impl='native' needs a C++ compiler ({native._compiler()!r} not found; "
                         "set $CXX); use impl='xla'")
    return backend


class Engine:
    def __init__(self, tree: Tree, gravity: tuple[float, float, float] | None, backend: str,
                 inertia_input: bool = False, free_root: bool = False):
        self.tree = tree
        self.gravity = gravity
        self.backend = backend
        self.inertia_input = inertia_input
        self.free_root = free_root  # a free root's chart: its 6 base coordinates not seeded
        self._runners: dict[str, object] = {}
        self.functions: dict | None = None  # the differentiable wrappers of `functions`

    @property
    def n(self) -> int:
        return self.tree.n

    def run(self, program: Program, *xs):
        """``program``'s outputs (N, *shape) on inputs (N, rows) (gravity last if an input)."""
        if program.name not in self._runners:
            self._runners[program.name] = runner(program, self.tree, self.backend)
        return self._runners[program.name](*xs)


_trees: dict[tuple[int, tuple[int, ...]], tuple[weakref.ref, Tree]] = {}


def model_tree(model, placed: tuple[int, ...] = ()) -> Tree:
    """The `Tree` of ``model`` with the bodies ``placed`` (cached while the model object
    lives)."""
    key = (id(model), placed)
    hit = _trees.get(key)
    if hit is not None and hit[0]() is model:
        return hit[1]
    tree = tree_from_model(model, placed=placed)
    _trees[key] = (weakref.ref(model, lambda _, key=key: _trees.pop(key, None)), tree)
    return tree


@functools.cache
def _engine(tree: Tree, gravity, backend: str, inertia_input: bool, free_root: bool) -> Engine:
    return Engine(tree, gravity, backend, inertia_input, free_root)


def engine_for(model, gravity: tuple[float, float, float] | None, backend: str,
               inertia_input: bool = False, free_root: bool = False,
               placed: tuple[int, ...] = ()) -> Engine:
    """The Engine of ``model``'s numbers (its geometry's when ``inertia_input``),
    ``gravity`` (floats, or None for a kernel input) and the resolved ``backend``;
    ``free_root``: ``model`` is a free root's chart (`dynamics.api`), whose derivative
    kernels leave the six base coordinates' ∂/∂q columns to the caller; ``placed``: the
    bodies whose placement rotation is a kernel input (spherical joints on their chart)."""
    g = None if gravity is None else tuple(float(x) for x in gravity)
    tree = (tree_from_model(model, inertia=False, placed=placed) if inertia_input
            else model_tree(model, placed))
    return _engine(tree, g, resolve_backend(backend), inertia_input, free_root)
