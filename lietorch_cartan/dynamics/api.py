"""The dynamics front door: one function per quantity, the implementation chosen by capability.

Every function takes per-sample shapes with any number of leading batch axes
(``q (*batch, nv)`` → ``tau (*batch, nv)``, ``M (*batch, nv, nv)``), composes with ``jit``,
``vmap``, ``grad``, ``jacfwd`` and ``jacrev``, and ``jax.vmap`` of a per-sample call reaches
the same kernel call as the batched one (the kernels' custom batching rule moves the mapped
axis into their batch).

``impl`` picks the implementation:

* ``"reference"``: Colón's Cartan-connection recursions (``rnea``; ``representation`` "so3" or
  "su2"), CRBA and ABA in jax.numpy, per sample (`lietorch_cartan.dynamics.rnea` etc.);
* ``"native"`` (CPU, C++ through XLA FFI), ``"xla"`` (jax.numpy on any device), ``"pallas"``
  (one GPU kernel): the recursions unrolled over the model's topology with its numbers
  folded in (`lietorch_cartan.dynamics._fast`);
* ``"auto"`` (default): a kernel (native on CPU with a compiler, else xla) when the model's
  joint placements are concrete and every option of the call is one the kernels support,
  else the reference.

What each implementation supports (an explicit kernel asked for something it cannot do
raises a ValueError naming the option and ``impl='reference'``):

=====================================  =========  ======  ======  ======
option                                 reference  native  xla     pallas
=====================================  =========  ======  ======  ======
traced masses, coms, inertias          yes        yes⁵    yes⁵    yes⁵
traced joint placements                yes        no      no      no
``external_forces``                    yes        no      no      no
``representation="su2"``               yes        no      no      no
``forward_dynamics(method="crba")``    yes        no      no      no
traced / per-sample gravity            yes        yes¹    yes¹    yes¹
free root joint (floating base)        yes        yes⁴    yes⁴    yes⁴
spherical joints                       yes        yes⁶    yes⁶    yes⁶
float32, float64                       yes        yes     yes     yes
devices                                any        CPU     any     GPU²
derivative order (q, qd, qdd/τ)        any        1³      any     1³
=====================================  =========  ======  ======  ======

¹ values only: differentiating w.r.t. gravity needs the reference. ² off GPU only with
``LIETORCH_CARTAN_PALLAS_INTERPRET=1`` (Pallas' interpreter, for tests). ³ ``rnea`` and
``forward_dynamics`` by their analytical derivative kernels (a second derivative raises a
TypeError naming xla and the reference); ``mass_matrix``'s derivatives, of any order, are the
reference's. ⁴ the kernels of the fixed-base chart with the root at the identity: the base
pose enters only through gravity in the base frame, Rᵀg, which the kernels take as a base
acceleration (so it stays differentiable), and the virtual chain's velocity products are
added (`models.configuration`); the (q, v) derivatives' base columns are formed from M.
⁵ concrete inertial parameters are folded into the kernels; traced ones (``jax.grad`` or
``jax.vmap`` over ``model.mass``/``com``/``inertia``: identification, domain randomisation)
are a kernel input, one kernel per geometry for every mass distribution. First derivatives
w.r.t. them are exact by linearity (τ = Y(q, q̇, q̈) π, the regressor Y from a kernel;
q̈: −M⁻¹ Y(q, q̇, q̈) dπ); ``mass_matrix``'s are the reference's. ⁶ each spherical joint's
placement rotation R₀r̂ (its orientation r̂, derivative stopped) is a kernel input
(`_fast.tree.with_placements`) and its hinge chain Rx Ry Rz has the coordinates θ =
xyz-angles(r̂⁻¹r) — zero, carrying q's derivative — with θ̇ = E(θ)⁻¹ω,
θ̈ = E⁻¹(ω̇ − Ėθ̇) and τ = E⁻ᵀτ_chain (E the chain's body-velocity Jacobian, `_chart_state`):
an exact chart, so derivatives of every order are the reference's; the (q, v) derivatives
of such a model are JVPs through the derivative kernels. A free joint must be the root.

Configurations ``q`` are (*batch, nq) (nq > nv with free or spherical joints: quaternions,
`models.configuration`), velocities, accelerations and forces (*batch, nv); derivatives
w.r.t. q are in tangent coordinates (nv columns: q ⊕ δ, ``configuration.integrate``).
Computation happens in the promoted dtype of the model and the inputs (a float32 state on a
float64 model computes in float64: ``model.astype(jnp.float32)`` for float32 kernels).
"""

from __future__ import annotations

import functools
import math
import weakref
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from lietorch_cartan._internal.small import full_matmul, matvec
from lietorch_cartan.dynamics import aba as _aba
from lietorch_cartan.dynamics import crba as _crba
from lietorch_cartan.dynamics import rnea as _rnea
from lietorch_cartan.dynamics import rollout as _rollout
from lietorch_cartan.dynamics._fast import functions as _kernels
from lietorch_cartan.dynamics._fast.engine import engine_for
from lietorch_cartan.dynamics._fast.programs import BACKENDS
from lietorch_cartan.dynamics._fast.tree import INERTIAL_FIELDS, inertia_rows
from lietorch_cartan.groups import _quaternion as Q
from lietorch_cartan.groups.base import hat3
from lietorch_cartan.models import configuration
from lietorch_cartan.models.model import Model, state_dtype

DEFAULT_GRAVITY = _rnea.DEFAULT_GRAVITY
IMPLS: tuple[str, ...] = ("auto", "reference") + BACKENDS
INTEGRATORS = _rollout.INTEGRATORS


# -- dispatch -----------------------------------------------------------------------------
def _traced(tree) -> bool:
    return any(isinstance(x, jax.core.Tracer) for x in jax.tree.leaves(tree))


_checked: dict[int, weakref.ref] = {}


def _check_model(model: Model) -> None:
    """``model.check()`` once per concrete model object (an ``eqx.tree_at`` edit or a
    stack is a new object, checked again; traced models are not checked): a negative or NaN
    mass raises a ModelError naming the body instead of reaching the recursions."""
    ref = _checked.get(id(model))
    if (ref is not None and ref() is model) or _traced(model):
        return
    model.check()
    key = id(model)
    _checked[key] = weakref.ref(model, lambda _, key=key: _checked.pop(key, None))


def _kernel_backend(name: str, model: Model, impl: str, unsupported: dict[str, bool]):
    """The kernel backend for this call, or None for the reference recursion."""
    if impl not in IMPLS:
        raise ValueError(f"{name}: unknown impl {impl!r}; choose from {IMPLS}")
    if not isinstance(model, Model):
        raise TypeError(f"{name}: model must be a lietorch_cartan.models.Model, got "
                        f"{type(model).__name__}")
    _check_model(model)
    if impl == "reference":
        return None
    reasons = [what for what, present in unsupported.items() if present]
    if any(kind == "free" and first != 0 for kind, first, _ in model.topology.multi_dof):
        reasons.append("a free joint that is not the root (the kernels take a free root "
                       "joint and spherical joints)")
    if _traced((model.joint_rotation, model.joint_translation)):
        reasons.insert(0, "a traced model geometry (derivatives w.r.t. or vmap over joint "
                          "placements; traced masses, centres of mass and inertias are "
                          "kernel inputs)")
    if impl == "auto":
        return None if reasons else "auto"
    if reasons:
        raise ValueError(f"{name}: impl={impl!r} does not support {reasons[0]}; "
                         "impl='reference' does")
    return impl


def _inputs(name: str, model: Model, **xs):
    """The state arguments as arrays of one float dtype (integers promoted, half precision
    refused) and their common batch shape (configurations ``q``/``q0`` (*batch, nq), the
    others (*batch, nv), broadcast against each other); ValueError/TypeError naming the
    argument."""
    arrays = {k: jnp.asarray(v) for k, v in xs.items()}
    for k, x in arrays.items():
        n = model.nq if k in ("q", "q0") else model.nv
        if x.ndim < 1 or x.shape[-1] != n:
            what = "nq" if n != model.nv else "nv"
            raise ValueError(f"{name}: {k} must have shape (*batch, {n}) ({what}) for joints "
                             f"{[u[0] for u in model.topology.joint_units]}, got {x.shape}")
        if not (jnp.issubdtype(x.dtype, jnp.floating) or jnp.issubdtype(x.dtype, jnp.integer)):
            raise TypeError(f"{name}: {k} must be real, got dtype {x.dtype}")
        if jnp.issubdtype(x.dtype, jnp.floating) and jnp.finfo(x.dtype).bits < 32:
            raise TypeError(f"{name}: {k} is {x.dtype}; dynamics compute in float32 or float64 "
                            "(integers are promoted, half precision is refused)")
    dtype = state_dtype(model, *arrays.values())
    if dtype not in (jnp.float32, jnp.float64):
        raise TypeError(f"{name}: dynamics compute in float32 or float64, got {dtype} "
                        f"(from {', '.join(f'{k}: {x.dtype}' for k, x in arrays.items())})")
    try:
        batch = jnp.broadcast_shapes(*(x.shape[:-1] for x in arrays.values()))
    except ValueError:
        raise ValueError(f"{name}: batch shapes do not broadcast: " + ", ".join(
            f"{k} {x.shape}" for k, x in arrays.items())) from None
    return [x.astype(dtype) for x in arrays.values()], batch, dtype


def _gravity(name: str, gravity, batch, dtype):
    """((folded, g), batch): ``folded`` gravity's floats when concrete and shared by all
    samples (folded into the kernels), else None; g the gravity array (3,) or (*batch, 3);
    the batch shape joined with gravity's."""
    g = jnp.asarray(gravity, dtype)
    if g.ndim < 1 or g.shape[-1] != 3:
        raise ValueError(f"{name}: gravity must have shape (3,) or (*batch, 3), got {g.shape}")
    try:
        batch = jnp.broadcast_shapes(g.shape[:-1], batch)
    except ValueError:
        raise ValueError(f"{name}: gravity {g.shape} does not broadcast with the batch "
                         f"{batch}") from None
    if g.ndim == 1 and not isinstance(gravity, jax.core.Tracer):
        try:
            return (tuple(float(x) for x in np.asarray(gravity, np.float64)), g), batch
        except jax.errors.TracerArrayConversionError:
            pass
    return (None, g), batch


def _flat(x, batch, core: int = 1):
    """x (*batch', *core) broadcast to (*batch, *core), as (N, *core)."""
    shape = x.shape[x.ndim - core:]
    return jnp.broadcast_to(x, batch + shape).reshape((math.prod(batch),) + shape)


def _traced_inertia(model: Model) -> bool:
    """Whether the inertial parameters are traced (then a kernel input, not folded)."""
    return _traced([getattr(model, f) for f in INERTIAL_FIELDS])


def _engine_inputs(backend, model, gravity, batch, dtype, placements=None):
    """(the engine of ``model`` — its chart when it has free or spherical joints —, the
    inputs after the states: inertial parameters (N, 10 nb) when traced, the spherical
    joints' placement rows (N, 9 per joint; `_chart_state`), gravity (N, 3) when not
    folded)."""
    folded, g = gravity
    traced = _traced_inertia(model)
    chart = _kernel_model(model) if _floating(model) else model
    eng = engine_for(chart, folded, backend, inertia_input=traced, free_root=_free_root(model),
                     placed=tuple(first for first, _, _ in _balls(model)))
    extra = [_flat(inertia_rows(model, dtype), batch)] if traced else []
    if placements is not None:
        extra.append(_flat(jax.lax.stop_gradient(placements), batch))
    return eng, extra + ([] if folded is not None else [_flat(g, batch)])


def _kernel_call(backend, model, gravity, batch, function: str, *xs, placements=None):
    """Run the kernel ``function`` on the states xs (*batch, nv, or nb on a chart) with
    ``gravity`` (folded, g) of `_gravity` (None for a function without gravity) and the
    spherical joints' ``placements``: outputs (*batch, ...)."""
    eng, extra = _engine_inputs(backend, model, gravity if gravity is not None else
                                (DEFAULT_GRAVITY, None), batch, xs[0].dtype, placements)
    out = _kernels.functions(eng)[function](*[_flat(x, batch) for x in xs], *extra)
    return jax.tree.map(lambda o: o.reshape(batch + o.shape[1:]), out)


def _reference_call(f, batch, args, cores):
    """``f`` per sample over the leading ``batch`` axes of ``args`` (core ranks ``cores``;
    None for an argument shared by all samples)."""
    if not batch:
        return f(*args)
    flat = [a if c is None else _flat(a, batch, c) for a, c in zip(args, cores)]
    out = jax.vmap(f, in_axes=[None if c is None else 0 for c in cores])(*flat)
    return jax.tree.map(lambda o: o.reshape(batch + o.shape[1:]), out)


def _per_sample_gravity(g):
    return 1 if g.ndim > 1 else None


# -- free and spherical joints on the kernels ----------------------------------------------
_kernel_models: dict[int, tuple[weakref.ref, Model]] = {}


def _floating(model: Model) -> bool:
    """Whether the model has free or spherical joints (the kernels run on its chart)."""
    return bool(model.topology.multi_dof)


def _free_root(model: Model) -> bool:
    return any(kind == "free" for kind, _, _ in model.topology.multi_dof)


def _balls(model: Model):
    """(first body, velocity slice, q slice) of each spherical joint."""
    return [(first, vs, qs) for kind, first, vs, qs in configuration._multi(model)
            if kind == "spherical"]


def _root_chart(model: Model) -> Model:
    """The chart of ``model`` at its neutral configuration, a free root at the identity."""
    with jax.ensure_compile_time_eval():  # concrete also when first asked inside a trace
        chart, _ = configuration.chart(model, configuration.neutral(model))
        if not _free_root(model):
            return chart
        return configuration.replace_unchecked(
            chart, joint_rotation=chart.joint_rotation.at[0].set(
                jnp.asarray([1.0, 0.0, 0.0, 0.0], chart.joint_rotation.dtype)),
            joint_translation=chart.joint_translation.at[0].set(0.0))


def _kernel_model(model: Model) -> Model:
    """The fixed-base chart on which the kernels run (cached per model object; module
    docstring, ⁴ and ⁶); with traced inertial parameters, the chart of the geometry (its
    inertial parameters zero: an input)."""
    if _traced_inertia(model):  # a new object every trace: not cached
        nb = model.topology.nb
        return _root_chart(configuration.replace_unchecked(
            model, mass=np.zeros(nb), com=np.zeros((nb, 3)), inertia=np.zeros((nb, 3, 3))))
    hit = _kernel_models.get(id(model))
    if hit is not None and hit[0]() is model:
        return hit[1]
    chart = _root_chart(model)
    key = id(model)
    _kernel_models[key] = (weakref.ref(model, lambda _, key=key: _kernel_models.pop(key, None)),
                           chart)
    return chart


_ZERO_GRAVITY = ((0.0, 0.0, 0.0), None)


def _chart_gravity(model: Model, g):
    """The kernels' gravity on the chart: none with a free root (it is the base
    acceleration −Rᵀg), else ``g`` (`_gravity`'s (folded, array))."""
    return _ZERO_GRAVITY if _free_root(model) else g


def _xyz_angles(R):
    """(a, b, c) (..., 3) with R = Rx(a) Ry(b) Rz(c) (..., 3, 3), near the identity."""
    return jnp.stack([jnp.arctan2(-R[..., 1, 2], R[..., 2, 2]),
                      jnp.arctan2(R[..., 0, 2], jnp.hypot(R[..., 1, 2], R[..., 2, 2])),
                      jnp.arctan2(-R[..., 0, 1], R[..., 0, 0])], -1)


def _chain_jacobian(theta):
    """E(θ) (..., 3, 3): the body angular velocity ω = E θ̇ of the virtual chain
    Rx(θ₀) Ry(θ₁) Rz(θ₂) (columns Rz(θ₂)ᵀRy(θ₁)ᵀeₓ, Rz(θ₂)ᵀe_y, e_z; E(0) = 1)."""
    sb, cb = jnp.sin(theta[..., 1]), jnp.cos(theta[..., 1])
    sc, cc = jnp.sin(theta[..., 2]), jnp.cos(theta[..., 2])
    zero, one = jnp.zeros_like(sb), jnp.ones_like(sb)
    cols = (jnp.stack([cb * cc, -cb * sc, sb], -1), jnp.stack([sc, cc, zero], -1),
            jnp.stack([zero, zero, one], -1))
    return jnp.stack(cols, -1)


class _Chart(NamedTuple):
    """A state of a model with free or spherical joints on its kernels' chart: coordinates
    q (*batch, nb), velocities qd (*batch, nv), the spherical joints' placement rows
    (*batch, 9 k) or None, gravity in the base frame (*batch, 3) (zero without a free
    root), the chain Jacobians E (*batch, k, 3, 3) and the velocity products c (*batch, nv):
    chart accelerations q̈_c = E⁻¹(a − c) − (g_b, 0, …), forces τ_c = Eᵀ τ (per spherical
    joint; E = 1 and the free root's `configuration.velocity_products` elsewhere)."""
    q: jax.Array
    qd: jax.Array
    placements: jax.Array | None
    g_base: jax.Array
    E: jax.Array | None
    c: jax.Array


@functools.partial(jax.jit, static_argnames=("batch",))  # one fused program, not eager ops
def _chart_state(model: Model, q, qd, g, batch) -> _Chart:
    """The kernels' chart of the states (q (*batch, nq), qd (*batch, nv)) and gravity g.

    Free root: its six coordinates zero, the root at the identity, gravity Rᵀg (module
    docstring, ⁴). Spherical joint with orientation r: its placement rotation (the kernels'
    input) the constant R₀ r̂, r̂ = r/|r| with its derivative stopped, and its chain
    coordinates θ = xyz-angles(r̂⁻¹ r/|r|) — zero, but carrying q's derivative — with
    velocities θ̇ = E(θ)⁻¹ω (⁶): the chart is a diffeomorphism near r̂, so derivatives of any
    order are exact."""
    dtype = q.dtype
    q = jnp.broadcast_to(q, batch + q.shape[-1:])
    qd = jnp.broadcast_to(qd, batch + qd.shape[-1:])
    bodies, qi = configuration._one_dof_indices(model)
    qc = jnp.zeros(batch + (model.topology.nb,), dtype).at[..., bodies].set(q[..., qi])
    g = jnp.broadcast_to(g, batch + (3,))
    c = configuration.velocity_products(model, qd)
    if _free_root(model):
        rotation = Q.qmul(model.joint_rotation[0].astype(dtype), configuration._unit(q[..., 3:7]))
        g = Q.qrotate(Q.qconj(rotation), g)
    else:
        g = jnp.zeros_like(g)
    balls = _balls(model)
    if not balls:
        return _Chart(qc, qd, None, g, None, c)
    placements, Es = [], []
    for first, vs, qs in balls:
        r = configuration._unit(q[..., qs])
        r_ref = jax.lax.stop_gradient(r)
        theta = _xyz_angles(Q.quat_to_matrix(Q.qmul(Q.qconj(r_ref), r)))
        qc = qc.at[..., first:first + 3].set(theta)
        placements.append(Q.quat_to_matrix(Q.qmul(model.joint_rotation[first].astype(dtype),
                                                  r_ref)).reshape(batch + (9,)))
        E = _chain_jacobian(theta)
        thd = jnp.linalg.solve(E, qd[..., vs, None])[..., 0]
        qd = qd.at[..., vs].set(thd)
        # c = Ė θ̇, the time derivative of E along θ̇ applied to θ̇ (the spin products at θ = 0)
        c = c.at[..., vs].set(jax.jvp(lambda th: matvec(_chain_jacobian(th), thd),
                                      (theta,), (thd,))[1])
        Es.append(E)
    return _Chart(qc, qd, jnp.concatenate(placements, -1), g, jnp.stack(Es, -3), c)


def _chain_map(model: Model, st: _Chart, x, inverse: bool, transpose: bool):
    """x (*batch, nv) with each spherical joint's block b mapped by E, E⁻¹, Eᵀ or E⁻ᵀ."""
    def one(k, b):
        E = st.E[..., k, :, :]
        E = jnp.swapaxes(E, -1, -2) if transpose else E
        return jnp.linalg.solve(E, b[..., None])[..., 0] if inverse else matvec(E, b)

    x = jnp.broadcast_to(x, st.c.shape)
    for k, (_, vs, _) in enumerate(_balls(model)):
        x = x.at[..., vs].set(one(k, x[..., vs]))
    return x


@jax.jit
def _to_chart_acceleration(model: Model, st: _Chart, a):
    """q̈_c = E⁻¹(a − c) − (g_b, 0, …) (*batch, nv)."""
    x = _chain_map(model, st, a - st.c, inverse=True, transpose=False)
    return x.at[..., :3].add(-st.g_base) if _free_root(model) else x


@jax.jit
def _from_chart_acceleration(model: Model, st: _Chart, x):
    """a = E (q̈_c + (g_b, 0, …)) + c (*batch, nv)."""
    if _free_root(model):
        x = x.at[..., :3].add(st.g_base)
    return _chain_map(model, st, x, inverse=False, transpose=False) + st.c


@jax.jit
def _from_chart_force(model: Model, st: _Chart, tau_c):
    """τ = E⁻ᵀ τ_c (*batch, nv)."""
    return _chain_map(model, st, tau_c, inverse=True, transpose=True)


@jax.jit
def _to_chart_force(model: Model, st: _Chart, tau):
    """τ_c = Eᵀ τ (*batch, nv)."""
    return _chain_map(model, st, tau, inverse=False, transpose=True)


def _tangent_jacobians(f, x0s, batch):
    """(∂f/∂x₀, ∂f/∂x₁, …) (*batch, m, n) of f(*xs) → (*batch, m) at x0s (*batch, n each),
    one JVP per direction, vmapped (the kernels' derivative call is made once)."""
    n = x0s[0].shape[-1]
    basis = jnp.eye(len(x0s) * n, dtype=x0s[0].dtype).reshape(-1, len(x0s), n)
    cols = jax.vmap(lambda e: jax.jvp(f, x0s, tuple(
        jnp.broadcast_to(e[i], batch + (n,)) for i in range(len(x0s))))[1])(basis)
    cols = jnp.moveaxis(cols, 0, -1)  # (*batch, m, k n)
    return tuple(cols[..., i * n:(i + 1) * n] for i in range(len(x0s)))


def _base_products_jacobian(model: Model, qd):
    """∂c/∂v of the free root's block (*batch, 6, 6) at velocities qd (*batch, nv)."""
    one = jax.jacfwd(lambda v: configuration.velocity_products(model, v)[:6])
    return jnp.vectorize(lambda v: one(v)[:, :6], signature="(n)->(k,k)")(qd)


@jax.jit
def _floating_rnea_jacobians(model: Model, dq, dv, M, g_base, qd):
    """The chart's (∂τ/∂q, ∂τ/∂v) → the free-root model's: the base is translation
    invariant, and rotating it by δ turns Rᵀg by g_b × δ (a base acceleration −g_b), so
    ∂τ/∂δ = −M[:, :3] ĝ_b; the velocity products: ∂τ/∂v −= M ∂c/∂v."""
    dq = dq.at[..., :3].set(0.0).at[..., 3:6].set(-full_matmul(M[..., :, :3], hat3(g_base)))
    return dq, dv.at[..., :6].add(-full_matmul(M[..., :, :6], _base_products_jacobian(model, qd)))


@jax.jit
def _floating_forward_dynamics_jacobians(model: Model, dq, dv, g_base, qd):
    """As `_floating_rnea_jacobians` for q̈ = q̈_chart + c(v) + (g_b, 0, …)."""
    dq = dq.at[..., :6].set(0.0).at[..., :3, 3:6].set(hat3(g_base))
    return dq, dv.at[..., :6, :6].add(_base_products_jacobian(model, qd))


def _reference_with_forces(one, batch, states, g, external_forces):
    """``one(*states, g, fext)`` per sample: states (*batch, nv), gravity (3,) or (*batch, 3),
    ``external_forces`` None, (nb, 6) shared or (*batch, nb, 6)."""
    fext = None if external_forces is None else jnp.asarray(external_forces)
    return _reference_call(one, batch, (*states, g, fext), (
        1, 1, 1, _per_sample_gravity(g), None if fext is None or fext.ndim <= 2 else 2))


# -- the quantities -----------------------------------------------------------------------
def rnea(model: Model, q, qd, qdd, gravity=DEFAULT_GRAVITY, external_forces=None,
         representation: str = "so3", *, impl: str = "auto"):
    """Joint forces τ (*batch, nv) = M(q) q̈ + C(q, q̇) q̇ + g(q) − Σ Jᵀ f_ext at the states
    (q, qd, qdd) (*batch, nv) (Colón Thms. 2–3: Cartan connections outward, Newton–Euler in
    su(2) ⊕ su(2) inward; Featherstone Table 5.1 in the kernels). ``gravity`` (3,) or
    (*batch, 3) in world coordinates; ``external_forces`` (*batch, nb, 6) body wrenches
    (torque, force) or None; ``representation`` the algebra of the reference recursion."""
    backend = _kernel_backend("rnea", model, impl, {
        "external_forces": external_forces is not None,
        f"representation={representation!r}": representation != "so3"})
    (q, qd, qdd), batch, dtype = _inputs("rnea", model, q=q, qd=qd, qdd=qdd)
    g, batch = _gravity("rnea", gravity, batch, dtype)
    if backend is not None and _floating(model):
        st = _chart_state(model, q, qd, g[1], batch)
        tau = _kernel_call(backend, model, _chart_gravity(model, g), batch, "rnea", st.q, st.qd,
                           _to_chart_acceleration(model, st, qdd), placements=st.placements)
        return _from_chart_force(model, st, tau)
    if backend is not None:
        return _kernel_call(backend, model, g, batch, "rnea", q, qd, qdd)

    def one(q, qd, qdd, g, fext):
        return _rnea.rnea(model, q, qd, qdd, g, fext, representation=representation)

    return _reference_with_forces(one, batch, (q, qd, qdd), g[1], external_forces)


def bias_forces(model: Model, q, qd, gravity=DEFAULT_GRAVITY, external_forces=None,
                representation: str = "so3", *, impl: str = "auto"):
    """h(q, q̇) = C(q, q̇) q̇ + g(q) − Σ Jᵀ f_ext = rnea(q, q̇, 0), (*batch, nv)."""
    qd = jnp.asarray(qd)
    return rnea(model, q, qd, jnp.zeros(qd.shape[-1:], qd.dtype), gravity, external_forces,
                representation, impl=impl)


def gravity_torques(model: Model, q, gravity=DEFAULT_GRAVITY, *, impl: str = "auto"):
    """g(q) (*batch, nv): the joint forces holding the robot still against ``gravity``.
    The reference computes it from composite masses and centres of mass (independently of
    the RNEA), the kernels as rnea(q, 0, 0)."""
    backend = _kernel_backend("gravity_torques", model, impl, {})
    (q,), batch, dtype = _inputs("gravity_torques", model, q=q)
    g, batch = _gravity("gravity_torques", gravity, batch, dtype)
    if backend is not None:
        zero = jnp.zeros((model.nv,), dtype)
        if _floating(model):
            return rnea(model, q, zero, zero, g[1], impl=impl)
        return _kernel_call(backend, model, g, batch, "rnea", q, zero, zero)
    return _reference_call(lambda q, g: _crba.gravity_torques(model, q, g), batch, (q, g[1]),
                           (1, _per_sample_gravity(g[1])))


def mass_matrix(model: Model, q, *, impl: str = "auto"):
    """M(q) (*batch, nv, nv), symmetric positive definite (composite rigid bodies, Featherstone
    Table 6.2)."""
    backend = _kernel_backend("mass_matrix", model, impl, {})
    (q,), batch, dtype = _inputs("mass_matrix", model, q=q)

    def with_parameters(inertial):  # the model with (mass, com, inertia) as explicit arguments
        mass, com, inertia = inertial  # I through its symmetric part, as the other kernels
        return configuration.replace_unchecked(model, mass=mass, com=com, inertia=0.5 * (
            inertia + jnp.swapaxes(inertia, -1, -2)))

    def reference(q, *inertial):
        m = with_parameters(inertial) if inertial else model
        return _reference_call(lambda q: _crba.mass_matrix(m, q), batch, (q,), (1,))

    if backend is None:
        return reference(q)

    @jax.custom_jvp
    def kernel(q, *inertial):
        m = with_parameters(inertial) if inertial else model
        if not _floating(model):
            return _kernel_call(backend, m, None, batch, "mass_matrix", q)[0]
        st = _chart_state(m, q, jnp.zeros((model.nv,), dtype), jnp.zeros((3,), dtype), batch)
        M = _kernel_call(backend, m, None, batch, "mass_matrix", st.q,
                         placements=st.placements)[0]
        if st.E is None:
            return M
        T = jnp.broadcast_to(jnp.eye(model.nv, dtype=dtype), M.shape)  # θ̇ = T v: E⁻¹ blocks
        for k, (_, vs, _) in enumerate(_balls(model)):
            T = T.at[..., vs, vs].set(jnp.linalg.inv(st.E[..., k, :, :]))
        return full_matmul(full_matmul(jnp.swapaxes(T, -1, -2), M), T)

    @kernel.defjvp
    def _jvp(primals, tangents):  # the kernels have no ∂M; the reference's, any order
        return kernel(*primals), jax.jvp(reference, primals, tangents)[1]

    # traced inertial parameters are explicit arguments (a custom_jvp differentiates those)
    return kernel(q, *(getattr(model, f) for f in INERTIAL_FIELDS)) if _traced_inertia(model) \
        else kernel(q)


def forward_dynamics(model: Model, q, qd, tau, gravity=DEFAULT_GRAVITY, external_forces=None,
                     method: str = "aba", *, impl: str = "auto"):
    """Joint accelerations q̈ (*batch, nv) = M(q)⁻¹ (τ − h(q, q̇) + Σ Jᵀ f_ext) (articulated
    bodies, Featherstone Table 7.1); ``method`` of the reference: ``"aba"`` or ``"crba"``
    (Cholesky solve with the CRBA mass matrix and the RNEA bias)."""
    if method not in _aba.METHODS:
        raise ValueError(f"forward_dynamics: method must be one of {_aba.METHODS}, got {method!r}")
    backend = _kernel_backend("forward_dynamics", model, impl, {
        "external_forces": external_forces is not None, f"method={method!r}": method != "aba"})
    (q, qd, tau), batch, dtype = _inputs("forward_dynamics", model, q=q, qd=qd, tau=tau)
    g, batch = _gravity("forward_dynamics", gravity, batch, dtype)
    if backend is not None and _floating(model):
        st = _chart_state(model, q, qd, g[1], batch)
        a = _kernel_call(backend, model, _chart_gravity(model, g), batch, "forward_dynamics",
                         st.q, st.qd, _to_chart_force(model, st, tau), placements=st.placements)
        return _from_chart_acceleration(model, st, a)
    if backend is not None:
        return _kernel_call(backend, model, g, batch, "forward_dynamics", q, qd, tau)

    def one(q, qd, tau, g, fext):
        return _aba.forward_dynamics(model, q, qd, tau, g, fext, method=method)

    return _reference_with_forces(one, batch, (q, qd, tau), g[1], external_forces)


def rnea_derivatives(model: Model, q, qd, qdd, gravity=DEFAULT_GRAVITY, *, impl: str = "auto"):
    """(∂τ/∂q, ∂τ/∂qd, M), each (*batch, nv, nv) with J[..., i, j] = ∂τ_i/∂x_j, at the
    states (q, qd, qdd) (*batch, nv): Pinocchio's ``computeRNEADerivatives``. The kernels
    compute them analytically (sparse forward mode, `_fast.functions`), the reference by
    ``jax.jacfwd``."""
    backend = _kernel_backend("rnea_derivatives", model, impl, {})
    (q, qd, qdd), batch, dtype = _inputs("rnea_derivatives", model, q=q, qd=qd, qdd=qdd)
    g, batch = _gravity("rnea_derivatives", gravity, batch, dtype)
    if backend is not None and _balls(model):  # M = ∂τ/∂q̈ from the same kernel call
        return _tangent_jacobians(lambda d, v, a: rnea(
            model, configuration.integrate(model, q, d), v, a, g[1], impl=backend),
            (jnp.zeros(batch + (model.nv,), dtype), *(jnp.broadcast_to(x, batch + x.shape[-1:])
                                                       for x in (qd, qdd))), batch)
    if backend is not None and _floating(model):
        st = _chart_state(model, q, qd, g[1], batch)
        dq, dv, M = _kernel_call(backend, model, _ZERO_GRAVITY, batch, "rnea_jacobians", st.q,
                                 st.qd, _to_chart_acceleration(model, st, qdd))[1:]
        return (*_floating_rnea_jacobians(model, dq, dv, M, st.g_base, qd), M)
    if backend is not None:
        return _kernel_call(backend, model, g, batch, "rnea_jacobians", q, qd, qdd)[1:]

    def one(q, qd, qdd, g):
        tangent = jnp.zeros((model.nv,), qd.dtype)
        dq, dv = jax.jacfwd(lambda d, b: _rnea.rnea(
            model, configuration.integrate(model, q, d), b, qdd, g), (0, 1))(tangent, qd)
        return dq, dv, _crba.mass_matrix(model, q)

    return _reference_call(one, batch, (q, qd, qdd, g[1]), (1, 1, 1, _per_sample_gravity(g[1])))


def forward_dynamics_derivatives(model: Model, q, qd, tau, gravity=DEFAULT_GRAVITY, *,
                                 impl: str = "auto"):
    """(∂q̈/∂q, ∂q̈/∂qd, M⁻¹), each (*batch, nv, nv), at (q, qd, τ) (*batch, nv): Pinocchio's
    ``computeABADerivatives`` (Carpentier & Mansard §IV: ∂q̈/∂x = −M⁻¹ ∂τ/∂x)."""
    backend = _kernel_backend("forward_dynamics_derivatives", model, impl, {})
    (q, qd, tau), batch, dtype = _inputs("forward_dynamics_derivatives", model, q=q, qd=qd,
                                         tau=tau)
    g, batch = _gravity("forward_dynamics_derivatives", gravity, batch, dtype)
    if backend is not None and _balls(model):
        return _tangent_jacobians(lambda d, v, t: forward_dynamics(
            model, configuration.integrate(model, q, d), v, t, g[1], impl=backend),
            (jnp.zeros(batch + (model.nv,), dtype), *(jnp.broadcast_to(x, batch + x.shape[-1:])
                                                       for x in (qd, tau))), batch)
    if backend is not None and _floating(model):
        st = _chart_state(model, q, qd, g[1], batch)
        dq, dv, Minv = _kernel_call(backend, model, _ZERO_GRAVITY, batch,
                                    "forward_dynamics_jacobians", st.q, st.qd, tau)[1:]
        return (*_floating_forward_dynamics_jacobians(model, dq, dv, st.g_base, qd), Minv)
    if backend is not None:
        return _kernel_call(backend, model, g, batch, "forward_dynamics_jacobians",
                            q, qd, tau)[1:]

    def one(q, qd, tau, g):
        f = lambda d, b: _aba.forward_dynamics(  # noqa: E731
            model, configuration.integrate(model, q, d), b, tau, g)
        dq, dv = jax.jacfwd(f, (0, 1))(jnp.zeros((model.nv,), qd.dtype), qd)
        return dq, dv, jnp.linalg.inv(_crba.mass_matrix(model, q))

    return _reference_call(one, batch, (q, qd, tau, g[1]), (1, 1, 1, _per_sample_gravity(g[1])))


def rollout(model: Model, q0, qd0, tau, dt, integrator: str = "semi_implicit_euler",
            gravity=DEFAULT_GRAVITY, *, free_joints: str = "lie", impl: str = "auto"):
    """Fixed-step simulation from q0 (*batch, nq), qd0 (*batch, nv) under torques ``tau``
    (*batch, T, nv), ``tau[..., k, :]`` held over [k·dt, (k+1)·dt]: (q (*batch, T+1, nq),
    qd (*batch, T+1, nv)), row 0 the start (free and spherical joints on their groups,
    `lietorch_cartan.dynamics.rollout`). ``integrator`` ``"semi_implicit_euler"`` or
    ``"rk4"``: MuJoCo's ``mjINT_EULER``
    and ``mjINT_RK4`` operation for operation (`lietorch_cartan.dynamics.rollout`);
    ``free_joints``: ``"lie"`` (free and spherical joints stepped on their groups) or
    ``"mujoco"`` (semi-implicit Euler in MuJoCo's coordinates, as ``mj_step`` does: its
    states to rounding). Differentiable in (q0, qd0, tau), and on the reference in dt, gravity and the
    model."""
    if integrator not in INTEGRATORS:
        raise ValueError(f"rollout: integrator must be one of {INTEGRATORS}, got {integrator!r}")
    _rollout.stepping_check(free_joints, integrator)
    backend = _kernel_backend("rollout", model, impl, {})
    tau = jnp.asarray(tau)
    if tau.ndim < 2 or tau.shape[-1] != model.nv:
        raise ValueError(f"rollout: tau must have shape (*batch, T, {model.nv}) (one torque "
                         f"per step, joints {model.joint_names}), got {tau.shape}")
    (q0, qd0), batch, dtype = _inputs("rollout", model, q0=q0, qd0=qd0)
    try:
        batch = jnp.broadcast_shapes(batch, tau.shape[:-2])
    except ValueError:
        raise ValueError(f"rollout: tau's batch shape {tau.shape[:-2]} does not broadcast with "
                         f"the states' {batch}") from None
    tau = tau.astype(dtype)
    g, batch = _gravity("rollout", gravity, batch, dtype)
    if backend is None:
        def one(q0, qd0, tau, g):
            return _rollout.rollout(model, q0, qd0, tau, dt, integrator, g,
                                    free_joints=free_joints)

        return _reference_call(one, batch, (q0, qd0, tau, g[1]),
                               (1, 1, 2, _per_sample_gravity(g[1])))
    gv = g[1]
    steps = jnp.moveaxis(jnp.broadcast_to(tau, batch + tau.shape[-2:]).reshape(
        (-1,) + tau.shape[-2:]), 1, 0)  # (T, N, nv)
    if _floating(model):
        flat_g = _flat(gv, batch)

        def fd(q, qd, t):
            return forward_dynamics(model, q, qd, t, flat_g, impl=backend)
    else:
        eng, extra = _engine_inputs(backend, model, g, batch, dtype)
        fd_kernel = _kernels.functions(eng)["forward_dynamics"]

        def fd(q, qd, t):
            return fd_kernel(q, qd, t, *extra)
    qs, qds = _rollout.stepped(integrator, free_joints, model, fd, _flat(q0, batch),
                               _flat(qd0, batch), steps, jnp.asarray(dt, dtype))
    return tuple(jnp.moveaxis(x, 0, 1).reshape(batch + x.shape[:1] + x.shape[2:])
                 for x in (qs, qds))
