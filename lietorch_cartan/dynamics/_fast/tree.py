"""The static description the batched recursions are unrolled over, read off a Model.

Each moving body gets a *computation frame*: its joint frame rotated by a constant A_i with
A_i e_z = axis_i, so that every rotational joint turns about z and every prismatic joint
slides along z (S_i = e_z, angular or linear). Joint-space results (τ, M, q̈) do not
depend on that choice; placements and inertias are re-expressed once, in float64 NumPy:

    R'_i = A_pᵀ R_i A_i,   p'_i = A_pᵀ p_i,   c'_i = A_iᵀ c_i,   Ī'_i = A_iᵀ Ī_i A_i.

For axis-aligned joints A_i is a signed permutation, so the zeros and ones of the URDF
survive and `scalar.lin` folds them. Rotation entries within 1e-14 of 0 or ±1 are snapped
(a URDF rpy of π/2 gives 6e-17): a change of the model far below float64 agreement tests.

The inertial parameters are moved into the computation frames by one map, `with_inertia`
(from the body-frame rows of `inertia_rows`): on floats for a model's own tree, on a
program's input rows for a *geometry* tree (``tree_from_model(model, inertia=False)``, its
inertial parameters None), so that one kernel serves every mass distribution of a geometry
(traced, randomised, identified).

A body may also take its placement rotation as an input (``placed``: a spherical joint's
first virtual body, whose placement is the joint's current orientation on the chart,
`models.configuration.chart`): its R is None in the tree and `with_placements` reads the
nine entries of the placement's rotation matrix from a program's input rows, R' = A_pᵀ R A_i
with the constant frames folded.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from lietorch_cartan.dynamics._fast import scalar as s
from lietorch_cartan.dynamics._fast.scalar import Vec3

ROTATIONAL = "rotational"  # revolute or continuous: about z
PRISMATIC = "prismatic"  # along z

_SNAP = 1e-14


@dataclasses.dataclass(frozen=True)
class Body:
    parent: int  # index of the parent body, -1 for the fixed base
    kind: str  # ROTATIONAL or PRISMATIC
    R: tuple[Vec3, Vec3, Vec3] | None  # rotation parent computation frame <- this one at
    #   q = 0; None: an input (`with_placements`)
    p: Vec3  # this frame's origin in the parent computation frame
    m: float | None  # None in a geometry tree (an input of the program)
    h: Vec3 | None  # mass × centre of mass
    Io: tuple[float, ...] | None  # rotational inertia about the origin (xx, yy, zz, xy, xz, yz)
    frame: tuple[Vec3, Vec3, Vec3] | None = None  # A_i (read by `with_inertia`)


@dataclasses.dataclass(frozen=True)
class Tree:
    """Bodies in topological order; body i has coordinate q_i, velocity qd_i."""

    bodies: tuple[Body, ...]
    names: tuple[str, ...]

    @property
    def n(self) -> int:
        return len(self.bodies)

    @property
    def placed(self) -> tuple[int, ...]:
        """The bodies whose placement rotation is an input (`with_placements`)."""
        return tuple(i for i, b in enumerate(self.bodies) if b.R is None)

    def ancestors(self, i: int) -> list[int]:
        """Strict ancestors of body i, nearest first."""
        out = []
        k = self.bodies[i].parent
        while k >= 0:
            out.append(k)
            k = self.bodies[k].parent
        return out

    def subtree(self, i: int) -> list[int]:
        """Body i and its descendants (in order)."""
        inside = {i}
        for k in range(i + 1, self.n):
            if self.bodies[k].parent in inside:
                inside.add(k)
        return sorted(inside)


def frame_for_axis(axis) -> np.ndarray:
    """A rotation A with A e_z = axis (a right-handed signed permutation for ±e_k)."""
    a = np.asarray(axis, dtype=np.float64)
    a = a / np.linalg.norm(a)
    e = np.eye(3)
    for k in range(3):
        for sign in (1.0, -1.0):
            if np.allclose(a, sign * e[k], rtol=0.0, atol=_SNAP):
                return np.stack((e[(k + 1) % 3], sign * e[(k + 2) % 3], sign * e[k]), axis=1)
    # the rotation taking e_z to a about e_z × a (Rodrigues)
    v = np.cross(e[2], a)
    s, c = np.linalg.norm(v), float(a[2])
    k_hat = np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]]) / s
    return np.eye(3) + s * k_hat + (1.0 - c) * (k_hat @ k_hat)


def _quat_to_matrix(q: np.ndarray) -> np.ndarray:
    w, x, y, z = q / np.linalg.norm(q)
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ])


def _snap(x: float) -> float:
    if abs(x) < _SNAP:
        return 0.0
    if abs(abs(x) - 1.0) < _SNAP:
        return float(np.sign(x))
    return float(x)


_SYM6 = ((0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2))
INERTIA_ROWS = 10  # per body: m, m c (3), I about the origin (6, `_SYM6`), body frame
INERTIAL_FIELDS = ("mass", "com", "inertia")  # the Model fields they are made of


def tree_from_model(model, inertia: bool = True, placed: tuple[int, ...] = ()) -> Tree:
    """The computation-frame tree of a ``lietorch_cartan.models.Model`` with concrete
    parameters (TypeError naming the remedy if they are traced); ``inertia=False``: the
    geometry tree (placements only, concrete; the inertial parameters may be traced);
    ``placed``: bodies whose placement rotation is an input (R None)."""
    fields = ("joint_rotation", "joint_translation") + (INERTIAL_FIELDS if inertia else ())
    try:
        rot, trans, *params = (np.asarray(getattr(model, f), dtype=np.float64) for f in fields)
    except Exception as err:  # tracers
        raise TypeError(
            "the kernels specialise on the model's joint placements, which must be concrete; "
            "differentiate or vmap w.r.t. them with impl='reference'") from err
    top = model.topology
    frames = [frame_for_axis(ax) for ax in top.axes]
    bodies = []
    for i in range(top.nb):
        A = frames[i]
        parent = top.parents[i]
        Ap = frames[parent] if parent >= 0 else np.eye(3)
        R = Ap.T @ _quat_to_matrix(rot[i]) @ A
        bodies.append(Body(
            parent=parent,
            kind=ROTATIONAL if top.joint_types[i] in ("revolute", "continuous") else PRISMATIC,
            R=None if i in placed else tuple(  # type: ignore[arg-type]
                tuple(_snap(R[r, k]) for k in range(3)) for r in range(3)),
            p=tuple(float(x) for x in Ap.T @ trans[i]),  # type: ignore[arg-type]
            m=None, h=None, Io=None,
            frame=tuple(tuple(float(x) for x in row) for row in A)))  # type: ignore[arg-type]
    geometry = Tree(bodies=tuple(bodies), names=tuple(top.joint_names))
    if not params:
        return geometry
    return with_inertia(geometry, [float(x) for x in _inertia_rows(np, *params)])


def _inertia_rows(xp, mass, com, inertia):
    """(nb · INERTIA_ROWS,): per body (m, m c, I_o = Ī + m(c·c 1 − ccᵀ) about the joint
    origin, `_SYM6`) in the body frame, from mass (nb,), com (nb, 3), inertia (nb, 3, 3)
    with the array namespace ``xp`` (NumPy or jax.numpy; elementwise only)."""
    m = mass[:, None, None]
    Io = (0.5 * (inertia + xp.swapaxes(inertia, -1, -2)) - m * com[:, :, None] * com[:, None, :]
          + m * xp.sum(com * com, -1)[:, None, None] * xp.eye(3, dtype=inertia.dtype))
    return xp.concatenate([mass[:, None], mass[:, None] * com,
                           xp.stack([Io[:, r, k] for r, k in _SYM6], -1)], -1).reshape(-1)


def inertia_rows(model, dtype):
    """The inertial parameters of ``model`` as a kernel input, `_inertia_rows` of ``dtype``
    (traceable: mass, com and inertia may be tracers; the kernel rotates them,
    `with_inertia`). The inertia enters through its symmetric part, so its gradient is
    symmetric."""
    import jax.numpy as jnp

    return _inertia_rows(jnp, *(jnp.asarray(getattr(model, f), dtype) for f in INERTIAL_FIELDS))


def with_inertia(tree: Tree, rows) -> Tree:
    """The geometry ``tree`` with its inertial parameters read from ``rows`` (indexable,
    `inertia_rows`' order: floats, or a program's input rows) and moved to the computation
    frames, h' = Aᵀh, I_o' = AᵀI_oA (linear in the rows; the constant A folded)."""
    k, bodies = INERTIA_ROWS, []
    for i, b in enumerate(tree.bodies):
        A = b.frame
        At = tuple(zip(*A))
        xx, yy, zz, xy, xz, yz = (rows[k * i + 4 + j] for j in range(6))
        I = ((xx, xy, xz), (xy, yy, yz), (xz, yz, zz))
        IA = [[s.lin(I[r], [A[l][c] for l in range(3)]) for c in range(3)] for r in range(3)]
        bodies.append(dataclasses.replace(
            b, m=rows[k * i], h=s.matvec(At, tuple(rows[k * i + 1 + j] for j in range(3))),
            Io=tuple(s.lin(At[r], [IA[l][c] for l in range(3)]) for r, c in _SYM6)))
    return Tree(bodies=tuple(bodies), names=tree.names)


PLACEMENT_ROWS = 9  # per placed body: its placement rotation matrix, row-major


def with_placements(tree: Tree, rows) -> Tree:
    """``tree`` with the placement rotation R of each body of ``tree.placed`` read from
    ``rows`` (9 per body, row-major, in the model's joint frames: floats or a program's input
    rows) and moved to the computation frames, R' = A_pᵀ R A_i (the constant A folded)."""
    bodies = list(tree.bodies)
    for k, i in enumerate(tree.placed):
        b = bodies[i]
        Ap = tree.bodies[b.parent].frame if b.parent >= 0 else ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0),
                                                                (0.0, 0.0, 1.0))
        R = [[rows[PLACEMENT_ROWS * k + 3 * r + c] for c in range(3)] for r in range(3)]
        RA = [[s.lin(R[r], [b.frame[l][c] for l in range(3)]) for c in range(3)] for r in range(3)]
        bodies[i] = dataclasses.replace(b, R=tuple(
            tuple(s.lin([Ap[l][r] for l in range(3)], [RA[l][c] for l in range(3)])
                  for c in range(3)) for r in range(3)))
    return Tree(bodies=tuple(bodies), names=tree.names)
