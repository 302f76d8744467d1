"""Built-in models: Craig's planar 2-link arm, planar and spatial n-link chains, Lasenby's
insect leg and random trees.

The parametric builders accept traced arrays (``jax.vmap`` over masses or lengths works);
their inertias are exact: point masses have zero inertia tensors (allowed: PSD, not PD).
"""

from __future__ import annotations

import jax.numpy as jnp
import numpy as np
from scipy.spatial.transform import Rotation

from lietorch_cartan.models.model import Model, Topology

_ID = (1.0, 0.0, 0.0, 0.0)


def _vec(*xs):
    return jnp.stack([jnp.asarray(x, dtype=float) * 1.0 for x in xs])


def _stack(rows):
    return jnp.stack([jnp.asarray(r) for r in rows])


def planar_2link(m1=1.0, m2=1.0, l1=1.0, l2=1.0) -> Model:
    """Craig's 2-link planar arm (Craig §6.7, Colón §6): joints about z at the base and at
    the tip of link 1 (x = l1), point masses m1, m2 at the link tips (x = l_i in each link
    frame), zero inertia tensors. The arm moves in the xy-plane; Craig's gravity is
    ``gravity=(0, -g, 0)``. Frame ``"tip"`` is the end of link 2."""
    zero = jnp.zeros(())
    one = jnp.ones(())
    l1, l2 = jnp.asarray(l1) * one, jnp.asarray(l2) * one
    top = Topology(parents=(-1, 0), joint_types=("revolute", "revolute"),
                   axes=((0.0, 0.0, 1.0),) * 2, joint_names=("joint1", "joint2"),
                   body_names=("link1", "link2"), frame_names=("tip",), frame_bodies=(1,),
                   root_name="base")
    return Model(top,
                 joint_rotation=jnp.asarray([_ID, _ID]),
                 joint_translation=_stack([_vec(zero, zero, zero), _vec(l1, zero, zero)]),
                 mass=_vec(m1, m2),
                 com=_stack([_vec(l1, zero, zero), _vec(l2, zero, zero)]),
                 inertia=jnp.zeros((2, 3, 3)),
                 frame_translation=_vec(l2, zero, zero)[None])


def _rod_inertia(m, length, axis: int, radius=0.0):
    """Inertia about the centre of a solid cylinder of the given radius along ``axis``
    (radius 0: a thin rod, zero moment about its axis)."""
    m, length, radius = jnp.asarray(m) * 1.0, jnp.asarray(length) * 1.0, jnp.asarray(radius) * 1.0
    perp = m * (3.0 * radius**2 + length**2) / 12.0
    diag = [perp, perp, perp]
    diag[axis] = 0.5 * m * radius**2
    return jnp.diag(jnp.stack(diag))


def planar_chain(n: int, lengths=1.0, masses=1.0) -> Model:
    """An n-link planar chain of thin uniform rods along x, joints about z at the rod
    starts (link i+1 hinged at x = lᵢ of link i). ``lengths``, ``masses``: scalars or (n,).
    Frame ``"tip"``: the end of the last rod."""
    if n < 1:
        raise ValueError(f"planar_chain: n must be >= 1, got {n}")
    lengths = jnp.broadcast_to(jnp.asarray(lengths, dtype=float), (n,))
    masses = jnp.broadcast_to(jnp.asarray(masses, dtype=float), (n,))
    z = jnp.zeros(())
    top = Topology(parents=tuple(range(-1, n - 1)), joint_types=("revolute",) * n,
                   axes=((0.0, 0.0, 1.0),) * n,
                   joint_names=tuple(f"joint{i + 1}" for i in range(n)),
                   body_names=tuple(f"link{i + 1}" for i in range(n)), frame_names=("tip",),
                   frame_bodies=(n - 1,), root_name="base")
    offsets = jnp.concatenate([jnp.zeros(1), lengths[:-1]])
    return Model(top,
                 joint_rotation=jnp.tile(jnp.asarray(_ID), (n, 1)),
                 joint_translation=jnp.stack([offsets, jnp.zeros(n), jnp.zeros(n)], -1),
                 mass=masses,
                 com=jnp.stack([0.5 * lengths, jnp.zeros(n), jnp.zeros(n)], -1),
                 inertia=jnp.stack([_rod_inertia(masses[i], lengths[i], 0) for i in range(n)]),
                 frame_translation=_vec(lengths[-1], z, z)[None])


def spatial_chain(n: int, lengths=0.3, masses=1.0, radius=0.03) -> Model:
    """An n-link spatial chain: link i a solid cylinder of the given radius along its z
    from the joint to the next joint at (0, 0, lᵢ); joint axes cycle z, y, x, z, … .
    Frame ``"tip"``: the end of the last link."""
    if n < 1:
        raise ValueError(f"spatial_chain: n must be >= 1, got {n}")
    lengths = jnp.broadcast_to(jnp.asarray(lengths, dtype=float), (n,))
    masses = jnp.broadcast_to(jnp.asarray(masses, dtype=float), (n,))
    cycle = ((0.0, 0.0, 1.0), (0.0, 1.0, 0.0), (1.0, 0.0, 0.0))
    top = Topology(parents=tuple(range(-1, n - 1)), joint_types=("revolute",) * n,
                   axes=tuple(cycle[i % 3] for i in range(n)),
                   joint_names=tuple(f"joint{i + 1}" for i in range(n)),
                   body_names=tuple(f"link{i + 1}" for i in range(n)), frame_names=("tip",),
                   frame_bodies=(n - 1,), root_name="base")
    offsets = jnp.concatenate([jnp.zeros(1), lengths[:-1]])
    zn = jnp.zeros(n)
    z = jnp.zeros(())
    return Model(top,
                 joint_rotation=jnp.tile(jnp.asarray(_ID), (n, 1)),
                 joint_translation=jnp.stack([zn, zn, offsets], -1),
                 mass=masses,
                 com=jnp.stack([zn, zn, 0.5 * lengths], -1),
                 inertia=jnp.stack([_rod_inertia(masses[i], lengths[i], 2, radius)
                                    for i in range(n)]),
                 frame_translation=_vec(z, z, lengths[-1])[None])


def insect_leg(l1=0.3, l2=0.5, l3=0.6, m1=0.2, m2=0.3, m3=0.2, radius=0.02) -> Model:
    """The 3-link insect leg of the Lasenby notes (eqs. 9–14): coxa, femur, tibia along e₂.

    The coxa turns about the hip x_A by R_A = e^{−Iφe₃/2} e^{−Iθe₁/2} e^{−Iψe₃/2}, modelled
    as three revolute joints at x_A, about z (φ), x (θ), z (ψ) of the successive frames, with
    two massless intermediate bodies; the femur turns about x by α at the coxa tip l₁e₂, the
    tibia about x by β at the femur tip l₂e₂. q = (φ, θ, ψ, α, β); the foot frame ``"foot"``
    at l₃e₂ of the tibia is x_P = x_A + R_A(l₁e₂ + R_B(l₂e₂ + R_C l₃e₂)) (eq. 9). Links are
    solid cylinders of the given radius along e₂ (centre of mass at mid-length)."""
    lengths = jnp.stack([jnp.asarray(x, dtype=float) * 1.0 for x in (l1, l2, l3)])
    masses = jnp.stack([jnp.asarray(x, dtype=float) * 1.0 for x in (m1, m2, m3)])
    z = jnp.zeros(())
    x_axis, z_axis = (1.0, 0.0, 0.0), (0.0, 0.0, 1.0)
    top = Topology(parents=(-1, 0, 1, 2, 3), joint_types=("revolute",) * 5,
                   axes=(z_axis, x_axis, z_axis, x_axis, x_axis),
                   joint_names=("phi", "theta", "psi", "alpha", "beta"),
                   body_names=("coxa_yaw", "coxa_roll", "coxa", "femur", "tibia"),
                   frame_names=("foot",), frame_bodies=(4,), root_name="hip")
    rods = [_rod_inertia(masses[i], lengths[i], 1, radius) for i in range(3)]
    return Model(top,
                 joint_rotation=jnp.tile(jnp.asarray(_ID), (5, 1)),
                 joint_translation=_stack([_vec(z, z, z)] * 3
                                          + [_vec(z, lengths[0], z), _vec(z, lengths[1], z)]),
                 mass=jnp.concatenate([jnp.zeros(2), masses]),
                 com=_stack([_vec(z, z, z)] * 2 + [_vec(z, 0.5 * lengths[i], z) for i in range(3)]),
                 inertia=jnp.stack([jnp.zeros((3, 3))] * 2 + rods),
                 frame_translation=_vec(z, lengths[2], z)[None])


def _depth_first(parents: list[int]) -> tuple[int, ...]:
    """Renumber a parent list (parents[i] < i) in depth-first pre-order (children by index)."""
    children: dict[int, list[int]] = {i: [] for i in range(-1, len(parents))}
    for i, p in enumerate(parents):
        children[p].append(i)
    order, stack = [], list(reversed(children[-1]))
    while stack:
        i = stack.pop()
        order.append(i)
        stack.extend(reversed(children[i]))
    new = {old: k for k, old in enumerate(order)} | {-1: -1}
    return tuple(new[parents[old]] for old in order)


def random_tree(seed: int, n: int, joint_types=("revolute", "continuous", "prismatic"),
                branching: float = 0.5) -> Model:
    """A random tree of n bodies (NumPy RNG ``seed``): each body hangs from a uniformly
    chosen earlier body (the base only for body 0, or with probability 1 − ``branching``
    from the last body: branching=0 gives a chain), random joint types among
    ``joint_types``, random unit axes, placements (rotation Haar, translation in [−½, ½]³),
    masses in [0.5, 2], centres in [−0.2, 0.2]³ and inertias of random boxes (triangle
    inequality holds, so MuJoCo accepts them). One extra frame ``"frame{i}"`` per body.
    Bodies are numbered depth-first (the order ``from_urdf`` and MuJoCo use), so
    ``from_urdf(to_urdf(m))`` and ``from_mjcf(to_mjcf(m))`` keep it."""
    rng = np.random.default_rng(seed)
    parents = []
    for i in range(n):
        if i == 0:
            parents.append(-1)
        elif rng.random() < branching:
            parents.append(int(rng.integers(-1, i)))
        else:
            parents.append(i - 1)
    parents = _depth_first(parents)
    types = tuple(str(joint_types[k]) for k in rng.integers(0, len(joint_types), n))
    axes = rng.normal(size=(n, 3))
    axes /= np.linalg.norm(axes, axis=-1, keepdims=True)
    rot = Rotation.random(n, random_state=rng).as_quat(scalar_first=True)
    trans = rng.uniform(-0.5, 0.5, (n, 3))
    mass = rng.uniform(0.5, 2.0, n)
    com = rng.uniform(-0.2, 0.2, (n, 3))
    box = rng.uniform(0.05, 0.4, (n, 3))
    principal = mass[:, None] / 12.0 * (np.sum(box**2, -1, keepdims=True) - box**2)
    frames = Rotation.random(n, random_state=rng)
    r_in = Rotation.random(n, random_state=rng).as_matrix()
    inertia = np.einsum("nij,nj,nkj->nik", r_in, principal, r_in)
    top = Topology(parents=tuple(parents), joint_types=types,
                   axes=tuple(tuple(float(x) for x in a) for a in axes),
                   joint_names=tuple(f"joint{i}" for i in range(n)),
                   body_names=tuple(f"body{i}" for i in range(n)),
                   frame_names=tuple(f"frame{i}" for i in range(n)),
                   frame_bodies=tuple(range(n)), root_name="world")
    return Model(top, joint_rotation=rot, joint_translation=trans, mass=mass, com=com,
                 inertia=inertia, frame_rotation=frames.as_quat(scalar_first=True),
                 frame_translation=rng.uniform(-0.3, 0.3, (n, 3)))
