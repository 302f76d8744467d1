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

One coordinate per joint: ``nq == nv == nb``; a continuous joint is an unbounded revolute
joint with one coordinate, its angle (Pinocchio stores (cos q, sin q) for it; map by
``joint_names``).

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

JOINT_TYPES: tuple[str, ...] = ("revolute", "continuous", "prismatic")
ROTATIONAL_TYPES: tuple[str, ...] = ("revolute", "continuous")

#: relative tolerance on eigenvalues, symmetry and unit norms of concrete parameters.
_TOL = 1e-9


@dataclasses.dataclass(frozen=True)
class Topology:
    """Static description of a kinematic tree (hashable: usable as a jit static argument).

    parents[i] < i is the parent body of body i (-1: the fixed base); joint_types[i] in
    ``JOINT_TYPES``; axes[i] a unit vector in body i's joint frame; joint_names and
    body_names unique. ``frame_names``/``frame_bodies`` name extra frames rigidly attached to
    a body (-1: the base), e.g. the links merged by fixed joints; their placements are the
    model's ``frame_rotation``/``frame_translation``. ``root_name`` names the base.
    """

    parents: tuple[int, ...]
    joint_types: tuple[str, ...]
    axes: tuple[tuple[float, float, float], ...]
    joint_names: tuple[str, ...]
    body_names: tuple[str, ...]
    frame_names: tuple[str, ...] = ()
    frame_bodies: tuple[int, ...] = ()
    root_name: str = "world"

    def __post_init__(self):
        nb = len(self.parents)
        for field in ("joint_types", "axes", "joint_names", "body_names"):
            if len(getattr(self, field)) != nb:
                raise ValueError(f"Topology.{field} has {len(getattr(self, field))} entries, "
                                 f"parents has {nb}")
        if len(self.frame_names) != len(self.frame_bodies):
            raise ValueError("Topology.frame_names and frame_bodies differ in length")
        for i, (p, jt, ax, jn) in enumerate(zip(self.parents, self.joint_types, self.axes,
                                                self.joint_names)):
            if not isinstance(p, int) or not -1 <= p < i:
                raise ValueError(f"joint {jn!r}: parent index {p!r} must be an int in [-1, {i}) "
                                 "(bodies are listed parents first; a loop cannot be listed so)")
            if jt not in JOINT_TYPES:
                raise ValueError(f"joint {jn!r}: unsupported joint type {jt!r}; "
                                 f"supported: {JOINT_TYPES} (fixed joints are merged)")
            if len(ax) != 3 or abs(float(np.linalg.norm(ax)) - 1.0) > 1e-12:
                raise ValueError(f"joint {jn!r}: axis {ax!r} is not a unit 3-vector")
        for f, b in zip(self.frame_names, self.frame_bodies):
            if not isinstance(b, int) or not -1 <= b < nb:
                raise ValueError(f"frame {f!r}: body index {b!r} out of range")
        for field in ("joint_names", "body_names"):
            names = getattr(self, field)
            if len(set(names)) != len(names):
                dup = sorted({n for n in names if names.count(n) > 1})
                raise ValueError(f"Topology.{field}: duplicate names {dup}")
        named = set(self.body_names) | {self.root_name}
        clash = named & set(self.frame_names)
        if clash or len(set(self.frame_names)) != len(self.frame_names):
            raise ValueError(f"frame names must be unique and differ from body names: {clash}")

    @property
    def nb(self) -> int:
        return len(self.parents)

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
        for names in (self.body_names, self.joint_names):
            if name in names:
                return names.index(name)
        raise ValueError(f"no body or joint named {name!r}")


def _concrete(x) -> np.ndarray | None:
    """``x`` as a NumPy array, or None while it is traced."""
    try:
        return np.asarray(x)
    except (jax.errors.TracerArrayConversionError, jax.errors.ConcretizationTypeError):
        return None


def check_inertial(what: str, mass, inertia, tol: float = _TOL) -> None:
    """Raise ValueError naming ``what`` unless mass ≥ 0 and inertia is a symmetric positive
    semi-definite 3×3 matrix (relative tolerance ``tol`` on eigenvalues and symmetry)."""
    m = float(mass)
    ii = np.asarray(inertia, dtype=np.float64)
    if not (np.isfinite(m) and np.all(np.isfinite(ii))):
        raise ValueError(f"{what}: mass/inertia not finite (mass={m}, inertia={ii.tolist()})")
    if m < 0:
        raise ValueError(f"{what}: negative mass {m}")
    scale = max(float(np.max(np.abs(ii))), np.finfo(np.float64).tiny)
    if np.max(np.abs(ii - ii.T)) > tol * scale:
        raise ValueError(f"{what}: inertia is not symmetric: {ii.tolist()}")
    eig = np.linalg.eigvalsh(0.5 * (ii + ii.T))
    if eig[0] < -tol * scale:
        raise ValueError(f"{what}: inertia is not positive semi-definite "
                         f"(principal moments {eig.tolist()})")


class Model(eqx.Module):
    """A kinematic tree: static ``topology`` and array parameters (see the module docstring).

    Shapes: joint_rotation (nb, 4) wxyz, joint_translation (nb, 3), mass (nb,), com (nb, 3),
    inertia (nb, 3, 3), frame_rotation (nf, 4), frame_translation (nf, 3); all of one floating
    dtype. Built with concrete arrays, the constructor checks shapes, unit quaternions,
    mass ≥ 0, inertias symmetric PSD, and that no leaf body is massless (its joint would have
    nothing to move: singular mass matrix). Tracing (vmap/grad) skips the value checks.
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
        nb, nf = self.topology.nb, len(self.topology.frame_names)
        shapes = {"joint_rotation": (nb, 4), "joint_translation": (nb, 3), "mass": (nb,),
                  "com": (nb, 3), "inertia": (nb, 3, 3), "frame_rotation": (nf, 4),
                  "frame_translation": (nf, 3)}
        for field, shape in shapes.items():
            if getattr(self, field).shape != shape:
                raise ValueError(f"Model.{field} has shape {getattr(self, field).shape}, "
                                 f"expected {shape}")
        values = [_concrete(getattr(self, f)) for f in shapes]
        if any(v is None for v in values):
            return
        rot, _, mass, _, inertia, frot, _ = values
        tol = max(_TOL, 100 * float(np.finfo(rot.dtype).eps))
        top = self.topology
        for name, quats in (("joint_rotation", rot), ("frame_rotation", frot)):
            bad = np.flatnonzero(np.abs(np.linalg.norm(quats, axis=-1) - 1.0) > tol)
            if bad.size:
                who = top.joint_names if name == "joint_rotation" else top.frame_names
                raise ValueError(f"Model.{name} of {who[bad[0]]!r} is not a unit quaternion")
        for i in range(nb):
            check_inertial(f"body {top.body_names[i]!r} (joint {top.joint_names[i]!r})",
                           mass[i], inertia[i], tol)
            if not top.children[i] and mass[i] == 0 and not np.any(inertia[i]):
                raise ValueError(f"body {top.body_names[i]!r} is a massless leaf: joint "
                                 f"{top.joint_names[i]!r} moves no inertia (singular mass matrix)")

    # -- sizes and names ---------------------------------------------------------------------
    @property
    def nb(self) -> int:
        return self.topology.nb

    @property
    def nq(self) -> int:
        return self.topology.nb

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

