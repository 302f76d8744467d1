"""One model's kernels: the computation-frame tree, the backend, argument checks."""

from __future__ import annotations

import weakref

import jax
import jax.numpy as jnp

from lietorch_cartan.dynamics._fast import native
from lietorch_cartan.dynamics._fast.programs import BACKENDS, Program, runner
from lietorch_cartan.dynamics._fast.tree import tree_from_model


def resolve_backend(backend: str) -> str:
    """``"auto"``: native on CPU when a C++ compiler is found, else xla."""
    if backend == "auto":
        return "native" if jax.default_backend() == "cpu" and native.available() else "xla"
    if backend not in BACKENDS:
        raise ValueError(f"unknown backend {backend!r}; choose from {('auto',) + BACKENDS}")
    return backend


class Engine:
    def __init__(self, model, gravity, backend: str):
        g = tuple(float(x) for x in gravity)
        if len(g) != 3:
            raise ValueError(f"gravity must be a 3-vector, got {gravity!r}")
        self.tree = tree_from_model(model)
        self.gravity = g
        self.backend = resolve_backend(backend)
        self.names = model.joint_names
        self._runners: dict[str, object] = {}
        self.functions: dict | None = None  # batched.py's differentiable wrappers

    @property
    def n(self) -> int:
        return self.tree.n

    def check(self, **xs):
        """The inputs as arrays (n, *batch) of one float dtype (ValueError/TypeError naming
        the offending argument)."""
        arrays = {k: jnp.asarray(v) for k, v in xs.items()}
        dtype = jnp.result_type(*arrays.values(), float)
        if dtype not in (jnp.float32, jnp.float64):
            raise TypeError(f"batched dynamics computes in float32 or float64, got {dtype}")
        batch = None
        for k, x in arrays.items():
            if x.ndim < 1 or x.shape[0] != self.n:
                raise ValueError(f"{k} must have shape ({self.n}, *batch) (batch-minor, joints "
                                 f"{self.names}), got {x.shape}")
            if batch is None:
                batch = x.shape[1:]
            elif x.shape[1:] != batch:
                raise ValueError(f"{k} has batch shape {x.shape[1:]}, expected {batch}")
        return [x.astype(dtype) for x in arrays.values()]

    def run(self, program: Program, *xs):
        if program.name not in self._runners:
            self._runners[program.name] = runner(program, self.tree, self.backend)
        return self._runners[program.name](*xs)


_cache: dict[tuple, tuple[weakref.ref, Engine]] = {}


def engine_for(model, gravity, backend: str) -> Engine:
    """The Engine of ``model`` (cached while the model object lives)."""
    key = (id(model), tuple(float(x) for x in gravity), resolve_backend(backend))
    hit = _cache.get(key)
    if hit is not None and hit[0]() is model:
        return hit[1]
    eng = Engine(model, gravity, backend)
    _cache[key] = (weakref.ref(model, lambda _, key=key: _cache.pop(key, None)), eng)
    return eng
