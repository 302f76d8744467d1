"""What the fast kernels compute, for benchmarks and roofline studies: a kernel's operation
and byte count per sample (`kernel_cost`) and the unrolled scalar program the xla backend runs,
as a plain JAX function without the analytical derivative rule (`unrolled_function`: what
``jax.jacfwd`` makes of the kernel's own program, the comparison the derivative kernels
replace)."""

from __future__ import annotations

import numpy as np

from lietorch_cartan.dynamics._fast import functions as programs
from lietorch_cartan.dynamics._fast.codegen import kernel_source
from lietorch_cartan.dynamics._fast.engine import engine_for
from lietorch_cartan.dynamics._fast.tree import tree_from_model
from lietorch_cartan.dynamics.api import DEFAULT_GRAVITY, _kernel_model
from lietorch_cartan.models import Model

KERNEL_FUNCTIONS = ("rnea", "mass_matrix", "forward_dynamics", "rnea_derivatives",
                    "forward_dynamics_derivatives")


def _program(function: str, gravity, fixed: int):
    g = tuple(float(x) for x in gravity)
    builders = {"rnea": lambda: programs.rnea_program(g),
                "mass_matrix": programs.mass_matrix_program,
                "forward_dynamics": lambda: programs.forward_dynamics_program(g),
                "rnea_derivatives": lambda: programs.rnea_jacobian_program(g, False, fixed),
                "forward_dynamics_derivatives":
                    lambda: programs.forward_dynamics_jacobian_program(g, False, fixed)}
    if function not in builders:
        raise ValueError(f"kernel function {function!r} unknown; one of {KERNEL_FUNCTIONS}")
    return builders[function]()


def kernel_cost(model: Model, function: str, dtype=np.float64,
                gravity=DEFAULT_GRAVITY) -> dict[str, int]:
    """Per sample of ``function``'s kernel on ``model``: ``ops``, the arithmetic operations
    after constant folding (each sin/cos counted as ~25), and ``bytes``, the fewest bytes moved
    (inputs read once, outputs written once) in ``dtype``. Multi-DoF models are counted on
    the fixed-base chart the kernels run (`dynamics.api`)."""
    fixed = 6 if model.topology.multi_dof else 0  # a free root's base: columns from M
    prog = _program(function, gravity, fixed)
    tree = tree_from_model(_kernel_model(model) if model.topology.multi_dof else model)
    src, count = kernel_source(prog, tree, np.dtype(dtype), "k")
    trig = src.count("sin_v(t") + src.count("cos_v(t")
    rows = sum(prog.in_rows(tree)) + sum(int(np.prod(s)) for s in prog.out_shapes(tree))
    return {"ops": count + 25 * trig, "bytes": rows * np.dtype(dtype).itemsize}


def unrolled_function(model: Model, function: str, gravity=DEFAULT_GRAVITY):
    """``f(q (nv,), qd (nv,), x (nv,)) -> (nv,)``: ``function`` ("rnea" or
    "forward_dynamics") of a fixed-base ``model`` as the xla backend's unrolled scalar
    program, differentiable by JAX's own AD (no custom derivative rule)."""
    if function not in ("rnea", "forward_dynamics"):
        raise ValueError(f"unrolled_function: {function!r} unsupported; 'rnea' or "
                         "'forward_dynamics'")
    if model.topology.multi_dof:
        raise ValueError("unrolled_function: fixed-base models with 1-DoF joints only "
                         "(this one has multi-DoF joints)")
    engine = engine_for(model, tuple(float(x) for x in gravity), "xla")
    program = _program(function, gravity, 0)
    return lambda *xs: engine.run(program, *(x[None] for x in xs))[0][0]
