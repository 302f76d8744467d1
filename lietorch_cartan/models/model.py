"""The kinematic-tree model: a static, hashable topology and array parameters.

A robot is a tree of ``nb`` moving bodies hanging from a fixed base (the *world*, index -1).
Body ``i`` is attached to its parent ``parents[i] < i`` by one joint with one degree of
freedom; fixed joints are merged into their parent body by the loaders (their links survive
as named *frames*). Every body carries a frame, the *joint frame* (URDF: the child link
frame); its pose in the parent body frame is

    X_parent,i(q_i) = (R_i, t_i) · J(q_i),   J = rotation about ``axes[i]`` by q_i (revolute,
                                                 continuous) or translation q_i·axes[i] (prismatic)

with the placement (R_i, t_i) stored as a unit quaternion ``joint_rotation[i]`` (w, x, y, z)
and a translation ``joint_translation[i]``, the axis a unit 3-vector in the joint frame.
Each body has a mass ``mass[i] ≥ 0``, a centre of mass ``com[i]`` in its frame and a
rotational inertia ``inertia[i]`` about the centre of mass in body axes (symmetric positive
semi-definite: point masses, inertia 0, are allowed).

A continuous joint is an unbounded revolute joint with one coordinate, its angle (Pinocchio
stores (cos q, sin q) for it; map by ``joint_names``).

Multi-degree-of-freedom joints (``Topology.multi_dof``, `lietorch_cartan.models.configuration`)
are stored as chains of 1-DoF *virtual* bodies at one point, massless but the last (the real
body): a ``"free"`` joint (floating base; parent the world) as prismatic x, y, z then revolute
x, y, z; a ``"spherical"`` (ball) joint as revolute x, y, z. Their configurations live on the
group: q holds (position, unit quaternion w, x, y, z) for a free joint and the quaternion for
a spherical one, so ``nq = nb + #groups``, while velocities are the body-frame twist
components (linear, angular) — Pinocchio's free-flyer convention — so ``nv = nb``. Without
multi-DoF joints ``nq == nv == nb``.

The :class:`Topology` is hashable (tuples of Python scalars) and is a static field of the
:class:`Model` pytree, so ``jax.jit``/``jax.vmap``/``jax.grad`` act on the parameters only:
vmap over many robots of one topology, differentiate w.r.t. masses, centres and inertias.
"""

from __future__ import annotations

import dataclasses
import functools

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, Float

from lietorch_cartan.models.errors import ModelError

JOINT_TYPES: tuple[str, ...] = ("revolute", "continuous", "prismatic")
ROTATIONAL_TYPES: tuple[str, ...] = ("revolute", "continuous")

_X, _Y, _Z = (1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)
#: multi-DoF joint kind → its virtual 1-DoF chain: (joint type, axis, name suffix) per body
MULTI_DOF: dict[str, tuple[tuple[str, tuple[float, float, float], str], ...]] = {
    "free": (("prismatic", _X, "tx"), ("prismatic", _Y, "ty"), ("prismatic", _Z, "tz"),
             ("revolute", _X, "rx"), ("revolute", _Y, "ry"), ("revolute", _Z, "rz")),
    "spherical": (("revolute", _X, "rx"), ("revolute", _Y, "ry"), ("revolute", _Z, "rz")),
}

#: relative tolerance on eigenvalues, symmetry and unit norms of concrete parameters.
_TOL = 1e-9


def virtual_chain(kind: str, joint_name: str, body_name: str):
    """The bodies of a ``kind`` ("free" or "spherical") joint as loaders list them:
    (joint type, axis, joint name, body name) per body, parents first; the virtual bodies
    are named ``"<body>:<suffix>"`` and the last is the real body, ``body_name``; every
    joint is named ``"<joint>:<suffix>"`` (suffixes tx, ty, tz, rx, ry, rz)."""
    if kind not in MULTI_DOF:
        raise ModelError(f"joint {joint_name!r}: unknown multi-DoF kind {kind!r}; "
                         f"supported: {tuple(MULTI_DOF)}")
    chain = MULTI_DOF[kind]
    return [(jt, ax, f"{joint_name}:{sfx}",
             body_name if k == len(chain) - 1 else f"{body_name}:{sfx}")
            for k, (jt, ax, sfx) in enumerate(chain)]


def append_virtual_chain(tree, kind: str, joint_name: str, body_name: str, parent: int,
                         placement) -> int:
    """Append a ``kind`` joint's `virtual_chain` to a loader's lists ``tree`` = (parents,
    joint types, axes, joint names, body names, placements), hanging from ``parent`` at
    ``placement`` (R, p) (the inner bodies at the identity); the index of its first body."""
    parents, types, axes, jnames, bnames, placements = tree
    first = len(parents)
    for k, (jt, ax, vj, vb) in enumerate(virtual_chain(kind, joint_name, body_name)):
        parents.append(parent if k == 0 else first + k - 1)
        types.append(jt)
        axes.append(ax)
        jnames.append(vj)
        bnames.append(vb)
        placements.append(placement if k == 0 else (np.eye(3), np.zeros(3)))
    return first


@dataclasses.dataclass(frozen=True)
class Topology:
    """Static description of a kinematic tree (hashable: usable as a jit static argument).

    parents[i] < i is the parent body of body i (-1: the fixed base); joint_types[i] in
    ``JOINT_TYPES``; axes[i] a unit vector in body i's joint frame; joint_names and
    body_names unique. ``frame_names``/``frame_bodies`` name extra frames rigidly attached to
    a body (-1: the base), e.g. the links merged by fixed joints; their placements are the
    model's ``frame_rotation``/``frame_translation``. ``root_name`` names the base.
    ``multi_dof``: (kind, first body, joint name) of each free or spherical joint, stored
    as the virtual chain ``MULTI_DOF[kind]`` on bodies first, first + 1, … (module docstring).
    """

    parents: tuple[int, ...]
    joint_types: tuple[str, ...]
    axes: tuple[tuple[float, float, float], ...]
    joint_names: tuple[str, ...]
    body_names: tuple[str, ...]
    frame_names: tuple[str, ...] = ()
    frame_bodies: tuple[int, ...] = ()
    root_name: str = "world"
    multi_dof: tuple[tuple[str, int, str], ...] = ()

    def __post_init__(self):
        nb = len(self.parents)
        for field in ("joint_types", "axes", "joint_names", "body_names"):
            if len(getattr(self, field)) != nb:
                raise ModelError(f"Topology.{field} has {len(getattr(self, field))} entries, "
                                 f"parents has {nb}")
        if len(self.frame_names) != len(self.frame_bodies):
            raise ModelError("Topology.frame_names and frame_bodies differ in length")
        for i, (p, jt, ax, jn) in enumerate(zip(self.parents, self.joint_types, self.axes,
                                                self.joint_names)):
            if not isinstance(p, int) or not -1 <= p < i:
                raise ModelError(f"joint {jn!r}: parent index {p!r} must be an int in [-1, {i}) "
                                 "(bodies are listed parents first; a loop cannot be listed so)")
            if jt not in JOINT_TYPES:
                raise ModelError(f"joint {jn!r}: unsupported joint type {jt!r}; "
                                 f"supported: {JOINT_TYPES} (fixed joints are merged)")
            if (len(ax) != 3 or not np.all(np.isfinite(ax))
                    or abs(float(np.linalg.norm(ax)) - 1.0) > 1e-12):
                raise ModelError(f"joint {jn!r}: axis {ax!r} is not a unit 3-vector")
        for f, b in zip(self.frame_names, self.frame_bodies):
            if not isinstance(b, int) or not -1 <= b < nb:
                raise ModelError(f"frame {f!r}: body index {b!r} out of range")
        for field in ("joint_names", "body_names"):
            names = getattr(self, field)
            if len(set(names)) != len(names):
                dup = sorted({n for n in names if names.count(n) > 1})
                raise ModelError(f"Topology.{field}: duplicate names {dup}")
        self._check_multi_dof()
        named = set(self.body_names) | {self.root_name}
        clash = named & set(self.frame_names)
        if clash or len(set(self.frame_names)) != len(self.frame_names):
            raise ModelError(f"frame names must be unique and differ from body names: {clash}")

    def _check_multi_dof(self):
        taken = -1
        for entry in self.multi_dof:
            if len(entry) != 3 or entry[0] not in MULTI_DOF or not isinstance(entry[1], int):
                raise ModelError(f"Topology.multi_dof entry {entry!r} must be (kind, first body, "
                                 f"name) with kind in {tuple(MULTI_DOF)}")
            kind, first, name = entry
            chain = MULTI_DOF[kind]
            if first <= taken or first + len(chain) > self.nb:
                raise ModelError(f"{kind} joint {name!r}: bodies {first}..{first + len(chain) - 1}"
                                 " overlap another joint or run past the tree (entries in body "
                                 "order)")
            taken = first + len(chain) - 1
            if kind == "free" and self.parents[first] != -1:
                raise ModelError(f"free joint {name!r}: its parent must be the world (-1), got "
                                 f"body {self.parents[first]}")
            for k, (jt, ax, _) in enumerate(chain):
                b = first + k
                if self.joint_types[b] != jt or tuple(self.axes[b]) != ax:
                    raise ModelError(f"{kind} joint {name!r}: body {b} must be its virtual "
                                     f"{jt} joint about {ax}, got {self.joint_types[b]} about "
                                     f"{self.axes[b]}")
                if k and (self.parents[b] != b - 1 or self.parents.count(b - 1) != 1):
                    raise ModelError(f"{kind} joint {name!r}: virtual body {b - 1} must have "
                                     "exactly one child, the next body of the chain")

    @property
    def nb(self) -> int:
        return len(self.parents)

    @functools.cached_property
    def nq(self) -> int:
        return self.nb + len(self.multi_dof)

    @functools.cached_property
    def virtual(self) -> np.ndarray:
        """(nb,) bool: the massless virtual bodies of multi-DoF joints (all of a chain but
        its last, real body)."""
        out = np.zeros(self.nb, dtype=bool)
        for kind, first, _ in self.multi_dof:
            out[first:first + len(MULTI_DOF[kind]) - 1] = True
        return out

    @functools.cached_property
    def joint_units(self) -> tuple[tuple[str, str, slice, slice], ...]:
        """Per joint as the user sees it, in body order: (name, kind, velocity slice, q
        slice); kind a 1-DoF type, "free" (q: 7, v: 6) or "spherical" (q: 4, v: 3)."""
        starts = {first: (kind, name) for kind, first, name in self.multi_dof}
        out, b, iq = [], 0, 0
        while b < self.nb:
            if b in starts:
                kind, name = starts[b]
                n = len(MULTI_DOF[kind])
                out.append((name, kind, slice(b, b + n), slice(iq, iq + n + 1)))
                b, iq = b + n, iq + n + 1
            else:
                out.append((self.joint_names[b], self.joint_types[b], slice(b, b + 1),
                            slice(iq, iq + 1)))
                b, iq = b + 1, iq + 1
        return tuple(out)

    @functools.cached_property
    def fixed_base(self) -> Topology:
        """This topology without multi-DoF annotations: the chart on which the recursions
        run (`configuration.chart`)."""
        return dataclasses.replace(self, multi_dof=())

    @functools.cached_property
    def parent_array(self) -> np.ndarray:
        return np.asarray(self.parents, dtype=np.int64).reshape(-1)

    @functools.cached_property
    def axis_array(self) -> np.ndarray:
        return np.asarray(self.axes, dtype=np.float64).reshape(-1, 3)

    @functools.cached_property
    def is_rotational(self) -> np.ndarray:
        return np.asarray([t in ROTATIONAL_TYPES for t in self.joint_types], dtype=bool)

    @functools.cached_property
    def depth(self) -> np.ndarray:
        depth = np.zeros(self.nb, dtype=np.int64)
        for i, p in enumerate(self.parents):
            depth[i] = 0 if p < 0 else depth[p] + 1
        return depth

    @functools.cached_property
    def levels(self) -> tuple[np.ndarray, ...]:
        """Body indices grouped by depth (0: children of the base): the recursions run one
        level at a time, all bodies of a level in one vectorised step."""
        if self.nb == 0:
            return ()
        return tuple(np.flatnonzero(self.depth == d) for d in range(int(self.depth.max()) + 1))

    @functools.cached_property
    def children(self) -> tuple[tuple[int, ...], ...]:
        return tuple(tuple(j for j, p in enumerate(self.parents) if p == i) for i in range(self.nb))

    @functools.cached_property
    def support(self) -> np.ndarray:
        """(nb, nb) bool: ``support[i, j]`` iff body i is body j or one of its ancestors
        (joint i moves body j)."""
        s = np.eye(self.nb, dtype=bool)
        for j, p in enumerate(self.parents):
            if p >= 0:
                s[:, j] |= s[:, p]
        return s

    def body_index(self, name: str) -> int:
        """Index of a body by body name or joint name (-1 for ``root_name``)."""
        if name == self.root_name:
            return -1
        for kind, first, joint in self.multi_dof:
            if name == joint:
                return first + len(MULTI_DOF[kind]) - 1
        for names in (self.body_names, self.joint_names):
            if name in names:
                return names.index(name)
        raise ModelError(f"no body or joint named {name!r}")


def _concrete(x) -> np.ndarray | None:
    """``x`` as a NumPy array, or None while it is traced."""
    try:
        return np.asarray(x)
    except (jax.errors.TracerArrayConversionError, jax.errors.ConcretizationTypeError):
        return None


def inertial_problem(mass, inertia, tol: float = _TOL) -> tuple[int, str] | None:
    """(index, what is wrong) of the first of the (mass (n,), inertia about the centre of
    mass (n, 3, 3)) pairs that is not a rigid body, or None: mass finite and ≥ 0, inertia
    finite, symmetric, positive semi-definite, principal moments A + B ≥ C (every mass
    distribution has them; MuJoCo checks the same), relative tolerance ``tol``."""
    m = np.asarray(mass, np.float64).reshape(-1)
    ii = np.asarray(inertia, np.float64).reshape(-1, 3, 3)
    finite = np.isfinite(m) & np.all(np.isfinite(ii), axis=(-2, -1))
    safe = np.where(finite[:, None, None], ii, 0.0)
    scale = np.maximum(np.max(np.abs(safe), axis=(-2, -1)), np.finfo(np.float64).tiny)
    sym = 0.5 * (safe + np.swapaxes(safe, -1, -2))
    ev = np.linalg.eigvalsh(sym)
    tests = (
        (~finite, lambda k: f"mass {m[k]} or inertia {ii[k].tolist()} is not finite"),
        (m < 0, lambda k: f"negative mass {m[k]}"),
        (np.max(np.abs(safe - sym), axis=(-2, -1)) > tol * scale,
         lambda k: f"inertia is not symmetric: {ii[k].tolist()}"),
        (ev[:, 0] < -tol * scale,
         lambda k: f"inertia is not positive semi-definite (principal moments {ev[k].tolist()})"),
        (ev[:, 0] + ev[:, 1] < ev[:, 2] - tol * scale,
         lambda k: f"inertia's principal moments {ev[k].tolist()} violate the triangle "
                   "inequality A + B >= C (no mass distribution has them)"),
    )
    bad = np.stack([t for t, _ in tests])
    if not bad.any():
        return None
    k = int(np.argmax(bad.any(axis=0)))
    return k, next(msg(k) for t, msg in tests if t[k])


def check_inertial(what: str, mass, inertia, tol: float = _TOL) -> None:
    """Raise ModelError naming ``what`` unless (mass, 3×3 inertia about the centre of mass)
    is a rigid body: both finite, mass ≥ 0, inertia symmetric positive semi-definite with
    principal moments A + B ≥ C (relative tolerance ``tol``). Point masses (inertia 0) pass."""
    problem = inertial_problem(mass, inertia, tol)
    if problem is not None:
        raise ModelError(f"{what}: {problem[1]}")


_FIELDS = ("joint_rotation", "joint_translation", "mass", "com", "inertia", "frame_rotation",
           "frame_translation")


class Model(eqx.Module):
    """A kinematic tree: static ``topology`` and array parameters (see the module docstring).

    Shapes: joint_rotation (nb, 4) wxyz, joint_translation (nb, 3), mass (nb,), com (nb, 3),
    inertia (nb, 3, 3), frame_rotation (nf, 4), frame_translation (nf, 3); all of one floating
    dtype. Built with concrete arrays, the constructor runs :meth:`check` (shapes, finite
    values, unit quaternions, rigid-body inertias, no leaf its joint cannot move; ModelError
    naming the body and field). Tracing (jit/vmap/grad) skips the value checks.
    """

    topology: Topology = eqx.field(static=True)
    joint_rotation: Float[Array, "nb 4"]
    joint_translation: Float[Array, "nb 3"]
    mass: Float[Array, " nb"]
    com: Float[Array, "nb 3"]
    inertia: Float[Array, "nb 3 3"]
    frame_rotation: Float[Array, "nf 4"]
    frame_translation: Float[Array, "nf 3"]

    def __init__(self, topology: Topology, joint_rotation, joint_translation, mass, com, inertia,
                 frame_rotation=None, frame_translation=None, dtype=None):
        if not isinstance(topology, Topology):
            raise TypeError(f"topology must be a Topology, got {type(topology).__name__}")
        arrays = [joint_rotation, joint_translation, mass, com, inertia]
        nf = len(topology.frame_names)
        arrays.append(np.tile([1.0, 0.0, 0.0, 0.0], (nf, 1)) if frame_rotation is None
                      else frame_rotation)
        arrays.append(np.zeros((nf, 3)) if frame_translation is None else frame_translation)
        if dtype is None:
            dtype = jnp.result_type(*[jnp.asarray(a).dtype for a in arrays], float)
        if not jnp.issubdtype(dtype, jnp.floating):
            raise TypeError(f"Model parameters must be floating point, got {dtype}")
        (self.joint_rotation, self.joint_translation, self.mass, self.com, self.inertia,
         self.frame_rotation, self.frame_translation) = [jnp.asarray(a, dtype=dtype)
                                                         for a in arrays]
        self.topology = topology

    def __check_init__(self):
        self.check()

    def check(self) -> Model:
        """Raise ModelError, naming the body (joint) or frame and the field, unless the
        concrete parameters describe rigid bodies: shapes ``(*batch, ...)`` as in the class
        docstring with one batch shape (a stack of models, e.g. from ``jnp.stack`` over
        models' leaves, is checked model by model), all values finite, unit quaternions,
        every body's (mass, inertia) as ``check_inertial`` requires, and no leaf body that
        its joint cannot move (no mass, or for a rotation axis its mass on the axis and no
        inertia about it: singular mass matrix). Returns the model.

        Traced values (inside jit, vmap, grad) are not checked: there the check adds
        nothing to the program. The constructor calls it; a model made by ``eqx.tree_at``,
        ``jax.tree.map`` or unflattening is not constructed, so check it explicitly (pytree
        unflattening also builds gradients and optimiser states of model shape, which are
        not bodies and must not be checked)."""
        top = self.topology
        nb, nf = top.nb, len(top.frame_names)
        per = {"joint_rotation": (nb, 4), "joint_translation": (nb, 3), "mass": (nb,),
               "com": (nb, 3), "inertia": (nb, 3, 3), "frame_rotation": (nf, 4),
               "frame_translation": (nf, 3)}
        batch = None
        for field, shape in per.items():
            full = tuple(getattr(self, field).shape)
            k = len(full) - len(shape)
            if k < 0 or full[k:] != shape or (batch is not None and full[:k] != batch):
                want = (f"(*batch, {', '.join(map(str, shape))})" if batch is None
                        else str(batch + shape))
                raise ModelError(f"Model.{field} has shape {full}, expected {want}")
            batch = full[:k]
        values = {f: _concrete(getattr(self, f)) for f in _FIELDS}
        if any(v is None for v in values.values()):
            return self
        n = int(np.prod(batch, dtype=np.int64))
        v = {f: a.reshape((n,) + per[f]).astype(np.float64) for f, a in values.items()}
        tol = max(_TOL, 100 * float(np.finfo(values["mass"].dtype).eps))

        def who(field: str, flat: int) -> str:
            frame = field.startswith("frame")
            b, i = divmod(flat, nf if frame else nb)
            index = tuple(int(x) for x in np.unravel_index(b, batch))
            stack = (f"model {index[0] if len(index) == 1 else index} of the stack: "
                     if batch else "")
            if frame:
                return f"{stack}frame {top.frame_names[i]!r}"
            return f"{stack}body {top.body_names[i]!r} (joint {top.joint_names[i]!r})"

        for field, a in v.items():
            bad = np.logical_not(np.all(np.isfinite(a), axis=tuple(range(2, a.ndim))))
            if bad.any():
                k = int(np.argmax(bad.reshape(-1)))
                raise ModelError(f"{who(field, k)}: Model.{field} is not finite: "
                                 f"{a.reshape((-1,) + per[field][1:])[k].tolist()}")
        for field in ("joint_rotation", "frame_rotation"):
            norm = np.linalg.norm(v[field], axis=-1).reshape(-1)
            bad = np.abs(norm - 1.0) > tol
            if bad.any():
                k = int(np.argmax(bad))
                raise ModelError(f"{who(field, k)}: Model.{field} is not a unit quaternion "
                                 f"(norm {norm[k]})")
        mass, com, inertia = v["mass"].reshape(-1), v["com"].reshape(-1, 3), v["inertia"]
        virtual = np.tile(top.virtual, n)
        inner = np.tile(np.concatenate([[False], top.virtual[:-1]]), n)  # chain bodies but first
        moved = (np.any(v["joint_translation"].reshape(-1, 3) != 0, -1)
                 | np.any(v["joint_rotation"].reshape(-1, 4) != [1.0, 0.0, 0.0, 0.0], -1))
        bad = (virtual & ((mass != 0) | np.any(inertia.reshape(-1, 9) != 0, -1))) | (inner & moved)
        if bad.any():
            k = int(np.argmax(bad))
            raise ModelError(f"{who('mass', k)}: a virtual body of a multi-DoF joint must be "
                             "massless and sit at its predecessor's origin (mass, inertia, "
                             "joint placement zero)")
        problem = inertial_problem(mass, inertia, tol)
        if problem is not None:
            raise ModelError(f"{who('mass', problem[0])}: Model.mass/inertia: {problem[1]}")
        leaves = np.asarray([not c for c in top.children] * n, dtype=bool) & ~virtual
        axis = np.tile(top.axis_array, (n, 1))
        rotational = np.tile(top.is_rotational, n)
        inertia = inertia.reshape(-1, 3, 3)
        # inertia about the joint axis through the body origin (parallel-axis theorem)
        about_origin = inertia + mass[:, None, None] * (
            np.sum(com * com, -1)[:, None, None] * np.eye(3) - com[:, :, None] * com[:, None, :])
        moment = np.einsum("ni,nij,nj->n", axis, about_origin, axis)
        scale = np.maximum(np.max(np.abs(about_origin), axis=(-2, -1)), np.finfo(float).tiny)
        stuck = leaves & np.where(rotational, moment <= tol * scale, mass <= 0)
        if stuck.any():
            k = int(np.argmax(stuck))
            massless = mass[k] == 0 and (not rotational[k] or not np.any(inertia[k]))
            what = ("is a massless leaf" if massless else
                    "is a leaf with its mass on the joint axis and no inertia about it")
            raise ModelError(f"{who('mass', k)}: Model.mass/com/inertia: the body {what}: "
                             "its joint moves no inertia (singular mass matrix)")
        return self

    # -- sizes and names ---------------------------------------------------------------------
    @property
    def nb(self) -> int:
        return self.topology.nb

    @property
    def nq(self) -> int:
        return self.topology.nq

    @property
    def nv(self) -> int:
        return self.topology.nb

    @property
    def joint_names(self) -> tuple[str, ...]:
        return self.topology.joint_names

    @property
    def body_names(self) -> tuple[str, ...]:
        return self.topology.body_names

    @property
    def dtype(self):
        return self.mass.dtype

    def astype(self, dtype) -> Model:
        """The same model with every parameter cast to ``dtype``."""
        return jax.tree_util.tree_map(lambda a: a.astype(dtype), self)


def check_vector(model: Model, x, name: str, size: int | None = None):
    """``x`` as a (size,) array (default nv) promoted with the model dtype; ValueError naming
    ``name`` on a wrong shape (at trace time)."""
    size = model.nv if size is None else size
    x = jnp.asarray(x)
    if x.shape != (size,):
        raise ValueError(f"{name} must have shape ({size},) for this model "
                         f"(joints {model.joint_names}), got {x.shape}")
    return x.astype(jnp.result_type(x.dtype, model.dtype))


def state_dtype(model: Model, *xs):
    """The floating dtype of a computation on ``model`` with inputs ``xs``."""
    return jnp.result_type(model.dtype, *[jnp.asarray(x).dtype for x in xs])

