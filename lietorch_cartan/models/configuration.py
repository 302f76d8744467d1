"""Configuration manifolds of kinematic trees with free (floating-base) and spherical joints.

Conventions (per joint, `Topology.joint_units`):

* 1-DoF joints: q the angle or displacement, v = q̇.
* ``"spherical"``: q the unit quaternion (w, x, y, z) of the child frame in the joint's
  placement frame; v = ω, the angular velocity in the child (body) frame.
* ``"free"`` (parent the world): q = (p, quaternion w, x, y, z), the body's pose in the
  joint's placement frame (MuJoCo's qpos); v = (v, ω), the body-frame linear velocity of the
  body origin and the body-frame angular velocity: the body twist G⁻¹Ġ with linear first
  (Pinocchio's free-flyer velocity).
* accelerations a = v̇ componentwise (Pinocchio's), generalised forces dual to v (the body
  wrench (force, torque) for a free joint).

The recursions run on the *chart* at q (`chart`): the same tree with each multi-DoF joint's
placement moved to its current pose and its virtual 1-DoF coordinates at zero, where the
virtual velocities are exactly v. The virtual chain's accelerations differ from v̇ by the
velocity products inside the chain (`velocity_products`): for a free joint
(v × ω, ω_y ω_z, −ω_x ω_z, ω_x ω_y), for a spherical joint (ω_y ω_z, −ω_x ω_z, ω_x ω_y).

Every function takes per-sample shapes — q (nq,), v (nv,) — with any leading batch axes
(`leading_batch`). ``integrate``/``difference`` are the exponential and logarithm of each
joint's group on the right (body frame): SE(3) for the free joint by default
(``free="se3"``, Pinocchio's ``integrate``), or R³ × SO(3) (``free="r3so3"``: p + R v dt, R exp(ω dt); MuJoCo's
``mj_integratePos`` in body-frame velocity). Both agree to first order, so derivatives in
tangent coordinates (nv) do not depend on the choice; the chain rule to q is
∂f/∂q = ∂f/∂v · ∂difference(q, ·)/∂q. Quaternions are read normalised (q/|q|: any non-zero
quaternion is accepted by the dynamics) and ``integrate`` returns unit quaternions.
"""

from __future__ import annotations

import dataclasses
import functools

import jax
import jax.numpy as jnp
import numpy as np

from lietorch_cartan.groups import _quaternion as Q
from lietorch_cartan.groups.se3 import SE3
from lietorch_cartan.groups.so3 import SO3
from lietorch_cartan.models.model import MULTI_DOF, Model

FREE_INTEGRATIONS: tuple[str, ...] = ("se3", "r3so3")


def replace_unchecked(model: Model, **fields) -> Model:
    """``model`` with some fields replaced, without the constructor's checks (the chart of
    a checked model is valid by construction; under a trace they would be skipped anyway)."""
    new = object.__new__(Model)
    for f in dataclasses.fields(Model):
        object.__setattr__(new, f.name, fields.get(f.name, getattr(model, f.name)))
    return new


def leading_batch(arrays: int):
    """Decorator: ``fn(model, *xs, *rest)`` written for one sample (its first ``arrays``
    arguments (n,) each, None allowed) applied over any leading batch axes of those
    arguments (broadcast against each other) by ``jax.vmap``; outputs get the batch axes."""
    def wrap(fn):
        @functools.wraps(fn)
        def batched(model, *args, **kwargs):
            xs = [None if x is None else jnp.asarray(x) for x in args[:arrays]]
            rest = args[arrays:]
            try:
                batch = jnp.broadcast_shapes(*(x.shape[:-1] for x in xs if x is not None))
            except ValueError:
                raise ValueError(f"{fn.__name__}: batch shapes do not broadcast: "
                                 f"{[None if x is None else x.shape for x in xs]}") from None
            if not batch or any(x is not None and x.ndim == 0 for x in xs):
                return fn(model, *xs, *rest, **kwargs)
            flat = [None if x is None else jnp.broadcast_to(x, batch + x.shape[-1:]).reshape(
                (-1,) + x.shape[-1:]) for x in xs]
            out = jax.vmap(lambda *x: fn(model, *x, *rest, **kwargs))(*flat)
            return jax.tree.map(lambda o: o.reshape(batch + o.shape[1:]), out)
        return batched
    return wrap


def _multi(model: Model):
    """The multi-DoF units: (kind, first body, velocity slice, q slice)."""
    return [(kind, vs.start, vs, qs) for _, kind, vs, qs in model.topology.joint_units
            if kind in MULTI_DOF]


def _one_dof_indices(model: Model):
    """(bodies, q indices) of the 1-DoF joints."""
    bodies, qi = [], []
    for _, kind, vs, qs in model.topology.joint_units:
        if kind not in MULTI_DOF:
            bodies.append(vs.start)
            qi.append(qs.start)
    return np.asarray(bodies, np.int64), np.asarray(qi, np.int64)


def _unit(quat):
    return quat / jnp.linalg.norm(quat, axis=-1, keepdims=True)


def check_configuration(model: Model, q, name: str = "q"):
    """``q`` as an (nq,) array; ValueError naming ``name`` and the joints on a wrong shape."""
    q = jnp.asarray(q)
    if q.shape != (model.nq,):
        raise ValueError(f"{name} must have shape ({model.nq},) for this model (joints "
                         f"{[u[0] for u in model.topology.joint_units]}), got {q.shape}")
    return q


def chart(model: Model, q):
    """(fixed-base model, virtual coordinates (nb,)) at the configuration q (nq,): each
    multi-DoF joint's placement composed with its current pose, its coordinates zero.
    A model without multi-DoF joints is returned as it is, with q."""
    top = model.topology
    if not top.multi_dof:
        return model, q
    dtype = jnp.result_type(model.dtype, q.dtype)
    bodies, qi = _one_dof_indices(model)
    qv = jnp.zeros((top.nb,), dtype).at[bodies].set(q[qi].astype(dtype))
    rot0 = model.joint_rotation.astype(dtype)
    rot, trans = rot0, model.joint_translation.astype(dtype)
    for kind, first, _, qs in _multi(model):
        x = q[qs].astype(dtype)
        rot = rot.at[first].set(Q.qmul(rot0[first], _unit(x[-4:])))
        if kind == "free":
            trans = trans.at[first].add(Q.qrotate(rot0[first], x[:3]))
    return replace_unchecked(model, topology=top.fixed_base, joint_rotation=rot,
                    joint_translation=trans), qv


def _spin_products(w):
    """(ω_y ω_z, −ω_x ω_z, ω_x ω_y) (..., 3): the virtual revolute chain's velocity products."""
    return jnp.stack([w[..., 1] * w[..., 2], -w[..., 0] * w[..., 2], w[..., 0] * w[..., 1]], -1)


def velocity_products(model: Model, v):
    """c (..., nv): the virtual chains' accelerations minus v̇ at velocities v (..., nv)
    (module docstring; zero for 1-DoF joints): q̈_chart = a − c."""
    c = jnp.zeros_like(v)
    for kind, _, vs, _ in _multi(model):
        x = v[..., vs]
        if kind == "free":
            c = c.at[..., vs].set(jnp.concatenate([Q.cross(x[..., :3], x[..., 3:]),
                                                   _spin_products(x[..., 3:])], -1))
        else:
            c = c.at[..., vs].set(_spin_products(x))
    return c


@leading_batch(2)
def dexp_inverse(model: Model, theta, v):
    """θ̇ (nv,) with q(t) = integrate(q₀, θ(t)) (``free="se3"``) moving at velocity v (nv,)
    at θ (nv,): per joint J_r(θ)⁻¹ v, J_r(θ) = J_l(−θ) the right Jacobian of its group's
    exponential (identity for 1-DoF joints). The stage map of Runge–Kutta–Munthe-Kaas."""
    out = v
    for kind, _, vs, _ in _multi(model):
        t, x = theta[vs], v[vs]
        if kind == "spherical":
            out = out.at[vs].set(SO3.jacobian_left_inverse(-t) @ x)
        else:
            y = SE3.jacobian_left_inverse(-jnp.concatenate([t[3:], t[:3]])) @ jnp.concatenate(
                [x[3:], x[:3]])
            out = out.at[vs].set(jnp.concatenate([y[3:], y[:3]]))
    return out


def _check_free(free: str):
    if free not in FREE_INTEGRATIONS:
        raise ValueError(f"free must be one of {FREE_INTEGRATIONS}, got {free!r}")


def _pose(x):
    """SE3 of a free joint's q (7,) (position, quaternion wxyz; normalised)."""
    return SE3(SO3(_unit(x[3:])), x[:3])


@leading_batch(2)
def integrate(model: Model, q, v, dt=1.0, free: str = "se3"):
    """q ⊕ v·dt (nq,): each joint's group exponential on the right (module docstring);
    q (nq,), v (nv,)."""
    _check_free(free)
    q = check_configuration(model, q)
    v = jnp.asarray(v)
    dtype = jnp.result_type(q.dtype, v.dtype, model.dtype)
    q, step = q.astype(dtype), v.astype(dtype) * jnp.asarray(dt, dtype)
    bodies, qi = _one_dof_indices(model)
    out = q.at[qi].add(step[bodies])
    for kind, _, vs, qs in _multi(model):
        x, d = q[qs], step[vs]
        if kind == "spherical":
            out = out.at[qs].set(_unit(Q.qmul(_unit(x), Q.qexp(d))))
        elif free == "se3":
            g = _pose(x) @ SE3.exp(jnp.concatenate([d[3:], d[:3]]))
            out = out.at[qs].set(jnp.concatenate([g.translation, _unit(g.rotation.wxyz)]))
        else:
            quat = _unit(x[3:])
            out = out.at[qs].set(jnp.concatenate([x[:3] + Q.qrotate(quat, d[:3]),
                                                  _unit(Q.qmul(quat, Q.qexp(d[3:])))]))
    return out


@leading_batch(2)
def difference(model: Model, q0, q1, free: str = "se3"):
    """v (nv,) with ``integrate(model, q0, v, 1, free) == q1``: each joint's group logarithm
    of q0⁻¹ q1 (rotation angles in [0, π])."""
    _check_free(free)
    q0 = check_configuration(model, q0, "q0")
    q1 = check_configuration(model, q1, "q1")
    dtype = jnp.result_type(q0.dtype, q1.dtype, model.dtype)
    q0, q1 = q0.astype(dtype), q1.astype(dtype)
    bodies, qi = _one_dof_indices(model)
    out = jnp.zeros((model.nv,), dtype).at[bodies].set(q1[qi] - q0[qi])
    for kind, _, vs, qs in _multi(model):
        a, b = q0[qs], q1[qs]
        if kind == "spherical":
            out = out.at[vs].set(Q.qlog(Q.qmul(Q.qconj(_unit(a)), _unit(b)), fold=True))
        elif free == "se3":
            xi = (_pose(a).inverse() @ _pose(b)).log()
            out = out.at[vs].set(jnp.concatenate([xi[3:], xi[:3]]))
        else:
            qa = Q.qconj(_unit(a[3:]))
            out = out.at[vs].set(jnp.concatenate([
                Q.qrotate(qa, b[:3] - a[:3]), Q.qlog(Q.qmul(qa, _unit(b[3:])), fold=True)]))
    return out


def _group_blocks(model: Model, q, d, block):
    """(nv, nv) block-diagonal: 1 for 1-DoF joints, ``block(group, joint q, its d)`` (in the
    group's tangent order; reordered to (linear, angular) for a free joint) for the others."""
    out = jnp.eye(model.nv, dtype=d.dtype)
    for kind, _, vs, qs in _multi(model):
        if kind == "spherical":
            out = out.at[vs, vs].set(block(SO3, q[qs], d[vs]))
        else:
            x = d[vs]
            m = block(SE3, q[qs], jnp.concatenate([x[3:], x[:3]]))  # (ω, v) order
            perm = np.r_[3:6, 0:3]
            out = out.at[vs, vs].set(m[np.ix_(perm, perm)])
    return out


@leading_batch(2)
def integrate_jacobians(model: Model, q, v):
    """(∂(q ⊕ v)/∂q, ∂(q ⊕ v)/∂v), each (nv, nv), in tangent coordinates at q and at q ⊕ v
    (``free="se3"``; Pinocchio's ``dIntegrate`` ARG0, ARG1): per joint Ad(exp(v))⁻¹ and the
    right Jacobian J_r(v) = J_l(−v) of its group, 1 for 1-DoF joints."""
    q = check_configuration(model, q)
    v = jnp.asarray(v).astype(jnp.result_type(q.dtype, model.dtype))
    jq = _group_blocks(model, q, v, lambda G, _, x: G.exp(-x).adjoint())
    jv = _group_blocks(model, q, v, lambda G, _, x: G.jacobian_left(-x))
    return jq, jv


@leading_batch(2)
def difference_jacobians(model: Model, q0, q1):
    """(∂d/∂q0, ∂d/∂q1), each (nv, nv), of d = difference(q0, q1) (``free="se3"``),
    in tangent coordinates at q0 and q1 (Pinocchio's ``dDifference`` ARG0, ARG1): per joint
    −J_l(d)⁻¹ and J_r(d)⁻¹ = J_l(−d)⁻¹, ∓1 for 1-DoF joints."""
    d = difference(model, q0, q1)
    j0 = _group_blocks(model, q0, d, lambda G, _, x: -G.jacobian_left_inverse(x))
    j0 = j0 - 2.0 * jnp.diag(jnp.asarray(~_multi_mask(model), d.dtype))  # −1 for 1-DoF
    j1 = _group_blocks(model, q1, d, lambda G, _, x: G.jacobian_left_inverse(-x))
    return j0, j1


def _multi_mask(model: Model) -> np.ndarray:
    """(nv,) bool: the velocity coordinates of multi-DoF joints."""
    mask = np.zeros(model.nv, dtype=bool)
    for _, _, vs, _ in _multi(model):
        mask[vs] = True
    return mask


@leading_batch(2)
def configuration_rate(model: Model, q, v):
    """q̇ (nq,) at q (nq,) moving with velocity v (nv,): v for 1-DoF joints, ½ q ⊗ (0, ω)
    for quaternions, R(q) v for a free joint's position (its world-aligned velocity in the
    placement frame). For ODE solvers on raw coordinates (``dynamics.simulate``)."""
    q = check_configuration(model, q)
    v = jnp.asarray(v)
    dtype = jnp.result_type(q.dtype, v.dtype)
    bodies, qi = _one_dof_indices(model)
    out = jnp.zeros((model.nq,), dtype).at[qi].set(v[bodies])
    for kind, _, vs, qs in _multi(model):
        x, w = q[qs], v[vs][-3:]
        quat = x[-4:]
        rate = 0.5 * Q.qmul(quat, jnp.concatenate([jnp.zeros((1,), dtype), w]))
        if kind == "free":
            rate = jnp.concatenate([Q.qrotate(_unit(quat), v[vs][:3]), rate])
        out = out.at[qs].set(rate)
    return out


def neutral(model: Model, dtype=None):
    """The zero configuration (nq,): zero angles and positions, identity quaternions."""
    q = jnp.zeros((model.nq,), model.dtype if dtype is None else dtype)
    for _, _, _, qs in _multi(model):
        q = q.at[qs.stop - 4].set(1.0)
    return q


def random_configuration(model: Model, key, position_range: float = 1.0, dtype=None):
    """A random configuration (nq,): 1-DoF coordinates uniform in [−π, π], Haar-uniform
    quaternions, free-joint positions uniform in [−position_range, position_range]³."""
    dtype = model.dtype if dtype is None else dtype
    k1, k2, k3 = jax.random.split(key, 3)
    q = jax.random.uniform(k1, (model.nq,), dtype, -jnp.pi, jnp.pi)
    multi = _multi(model)
    if multi:
        quats = SO3.sample_uniform(k2, (len(multi),), dtype).wxyz
        pos = jax.random.uniform(k3, (len(multi), 3), dtype, -position_range, position_range)
        for k, (kind, _, _, qs) in enumerate(multi):
            q = q.at[qs.stop - 4:qs.stop].set(quats[k])
            if kind == "free":
                q = q.at[qs.start:qs.start + 3].set(pos[k])
    return q


@leading_batch(1)
def normalize(model: Model, q):
    """q (nq,) with every quaternion scaled to unit norm."""
    q = check_configuration(model, q)
    for _, _, _, qs in _multi(model):
        q = q.at[qs.stop - 4:qs.stop].set(_unit(q[qs.stop - 4:qs.stop]))
    return q


# -- peers' conventions ---------------------------------------------------------------------
def _free_world_rotations(model: Model, q):
    """{first body: world rotation quaternion} of the free joints at q (placement ∘ pose)."""
    return {first: Q.qmul(model.joint_rotation[first].astype(q.dtype), _unit(q[qs][3:]))
            for kind, first, _, qs in _multi(model) if kind == "free"}


def _placement(model: Model, first: int, dtype) -> SE3:
    """The placement of the joint on body ``first`` in its parent frame."""
    return SE3(SO3(model.joint_rotation[first].astype(dtype)),
               model.joint_translation[first].astype(dtype))


@leading_batch(4)
def to_mujoco(model: Model, q, v=None, a=None, tau=None):
    """This toolkit's (q, v, a, τ) in MuJoCo's coordinates (qpos, qvel, qacc, qfrc), in the
    model's joint order (`robots.mujoco_dof_index` maps joint order): a free joint's qpos is
    its world pose (placement ∘ q), its qvel (world-frame linear, body-frame angular), qacc
    the time derivative of that, qfrc (world-frame force, body-frame torque); spherical and
    1-DoF joints are identical. Returns a dict with the keys of the arguments given."""
    q = check_configuration(model, q)
    out = {"qpos": q}
    rots = _free_world_rotations(model, q)
    for kind, first, vs, qs in _multi(model):
        if kind == "free":
            pose = _placement(model, first, q.dtype) @ _pose(q[qs])
            out["qpos"] = out["qpos"].at[qs].set(jnp.concatenate([pose.translation,
                                                                  pose.rotation.wxyz]))
    for key, x in (("qvel", v), ("qacc", a), ("qfrc", tau)):
        if x is None:
            continue
        x = jnp.asarray(x)
        y = x
        for first, R in rots.items():
            lin = x[first:first + 3]
            if key == "qacc":
                vel = jnp.asarray(v)[first:first + 6]
                lin = lin + Q.cross(vel[3:], vel[:3])
            y = y.at[first:first + 3].set(Q.qrotate(R, lin))
        out[key] = y
    return out


@leading_batch(4)
def from_mujoco(model: Model, qpos, qvel=None, qacc=None, qfrc=None):
    """The inverse of `to_mujoco`: MuJoCo's (qpos, qvel, qacc, qfrc) in the model's joint
    order → this toolkit's (q, v, a, τ), a dict with keys q, v, a, tau of those given."""
    qpos = jnp.asarray(qpos)
    q = qpos
    for kind, first, _, qs in _multi(model):
        if kind == "free":
            pose = _placement(model, first, qpos.dtype).inverse() @ _pose(qpos[qs])
            q = q.at[qs].set(jnp.concatenate([pose.translation, pose.rotation.wxyz]))
    out = {"q": q}
    rots = {f: Q.qconj(R) for f, R in _free_world_rotations(model, q).items()}
    v = None if qvel is None else jnp.asarray(qvel)
    for key, x in (("v", qvel), ("a", qacc), ("tau", qfrc)):
        if x is None:
            continue
        x = jnp.asarray(x)
        y = x
        for first, Rt in rots.items():
            lin = Q.qrotate(Rt, x[first:first + 3])
            if key == "a":
                vb = Q.qrotate(Rt, v[first:first + 3])
                lin = lin - Q.cross(v[first + 3:first + 6], vb)
            y = y.at[first:first + 3].set(lin)
        out[key] = y
    return out


@leading_batch(1)
def to_pinocchio(model: Model, q):
    """q in Pinocchio's coordinates for its ``JointModelFreeFlyer``/``JointModelSpherical``
    (quaternions x, y, z, w), model's joint order; v, a and τ are Pinocchio's already."""
    q = check_configuration(model, q)
    for _, _, _, qs in _multi(model):
        w = q[qs.stop - 4:qs.stop]
        q = q.at[qs.stop - 4:qs.stop].set(jnp.concatenate([w[1:], w[:1]]))
    return q


@leading_batch(1)
def from_pinocchio(model: Model, q):
    """The inverse of `to_pinocchio`."""
    q = check_configuration(model, q)
    for _, _, _, qs in _multi(model):
        x = q[qs.stop - 4:qs.stop]
        q = q.at[qs.stop - 4:qs.stop].set(jnp.concatenate([x[3:], x[:3]]))
    return q
