"""One robot, three simulators: the toolkit model and the MuJoCo/MJX model it is compared with.

``ground_truth(source, dt, integrator, gravity)`` builds both sides from one source:

* a toolkit :class:`~lietorch_cartan.models.Model` (MuJoCo's model from ``models.to_mjcf``);
* a URDF (path or XML string; toolkit ``from_urdf``, MuJoCo's own URDF compiler through
  ``models.robots.mujoco_from_urdf``, geometry stripped);
* an MJCF file or XML string, or a compiled ``mujoco.MjModel`` (toolkit ``from_mujoco``);
* a name: one of ``models.robots.EXAMPLE_ROBOTS`` or ``"planar_2link"`` (Craig's arm,
  :func:`craig_arm`: MuJoCo needs its point masses to have some inertia).

The MuJoCo model gets the options that make the comparison fair: the same timestep,
integrator (``mjINT_EULER`` for ``"semi_implicit_euler"``, ``mjINT_RK4`` for ``"rk4"``)
and gravity; everything that is not rigid-body dynamics of a tree switched off
(``models.robots.rigid_body_only``: contacts, constraints, joint limits, equality
constraints, friction loss, springs, dampers, armature, gravity compensation; also actuators,
fluid forces and sleeping). What was non-zero and switched off is listed in
``GroundTruth.switched_off``. Torques enter MuJoCo through ``qfrc_applied``.

What the toolkit cannot represent raises ``ValueError`` naming the element
(``check_representable``): ball/free joints, tendons, equality constraints (except the
joint equalities MuJoCo makes of URDF ``<mimic>`` tags, which ``from_urdf`` treats as
independent joints, as Pinocchio does), actuators with activation dynamics, plugins, flexes,
and — unless ``contacts="disable"`` — explicit contact pairs and geoms that can collide.
"""

from __future__ import annotations

import copy
import dataclasses
import pathlib
import xml.etree.ElementTree as ET

import equinox as eqx
import jax.numpy as jnp
import mujoco
import numpy as np

from lietorch_cartan.dynamics.rollout import INTEGRATORS
from lietorch_cartan.dynamics.rnea import DEFAULT_GRAVITY
from lietorch_cartan.models import builtin, robots
from lietorch_cartan.models.mjcf import from_mujoco, to_mjcf
from lietorch_cartan.models.model import Model
from lietorch_cartan.models.urdf import from_urdf

#: toolkit integrator name → MuJoCo integrator
MJ_INTEGRATORS = {"semi_implicit_euler": mujoco.mjtIntegrator.mjINT_EULER,
                  "rk4": mujoco.mjtIntegrator.mjINT_RK4}

CONTACT_MODES = ("error", "disable")


@dataclasses.dataclass(frozen=True, eq=False)
class GroundTruth:
    """A toolkit model and the MuJoCo model it is compared with.

    ``dof_index`` (nv,): MuJoCo's qpos/qvel/qfrc index of each toolkit joint
    (``mj_vector[dof_index]`` is the toolkit-ordered vector). ``mj_model`` has the fair
    options (module docstring) already set; ``switched_off`` says what they removed.
    """

    name: str
    model: Model
    mj_model: mujoco.MjModel
    dof_index: np.ndarray
    dt: float
    integrator: str
    gravity: tuple[float, float, float]
    switched_off: tuple[str, ...]

    @property
    def nv(self) -> int:
        return self.model.nv


def _name(m: mujoco.MjModel, obj, i: int) -> str:
    return mujoco.mj_id2name(m, obj, i) or f"#{i}"


def _collision_pairs(m: mujoco.MjModel) -> list[tuple[str, str]]:
    """Geom pairs of different rigid bodies whose contype/conaffinity let them collide
    (bodies welded together, parent–child pairs other than with the world when the parent
    filter is on, and <exclude>d body pairs excepted, as in MuJoCo's broad phase)."""
    weld = m.body_weldid
    excluded = {tuple(sorted(divmod(int(s), 1 << 16))) for s in m.exclude_signature}
    filter_parent = not m.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_FILTERPARENT
    pairs = []
    body, ctype, caff = m.geom_bodyid, m.geom_contype, m.geom_conaffinity
    for i in range(m.ngeom):
        for j in range(i + 1, m.ngeom):
            bi, bj = weld[body[i]], weld[body[j]]
            if bi == bj or tuple(sorted((int(body[i]), int(body[j])))) in excluded:
                continue
            if (filter_parent and bi and bj
                    and (weld[m.body_parentid[bi]] == bj or weld[m.body_parentid[bj]] == bi)):
                continue
            if (ctype[i] & caff[j]) or (ctype[j] & caff[i]):
                pairs.append((_name(m, mujoco.mjtObj.mjOBJ_GEOM, i),
                              _name(m, mujoco.mjtObj.mjOBJ_GEOM, j)))
    return pairs


def check_representable(mj_model: mujoco.MjModel, *, contacts: str = "error",
                        mimic_joints: tuple[str, ...] = ()) -> None:
    """Raise ValueError naming the first element of ``mj_model`` that the toolkit's
    rigid-body tree cannot represent (module docstring). ``mimic_joints``: joints whose
    MuJoCo joint-equality constraints stem from URDF ``<mimic>`` tags (tolerated)."""
    if contacts not in CONTACT_MODES:
        raise ValueError(f"contacts must be one of {CONTACT_MODES}, got {contacts!r}")
    m, obj = mj_model, mujoco.mjtObj
    for j in range(m.njnt):
        jt = mujoco.mjtJoint(int(m.jnt_type[j]))
        if jt not in (mujoco.mjtJoint.mjJNT_HINGE, mujoco.mjtJoint.mjJNT_SLIDE):
            raise ValueError(f"joint {_name(m, obj.mjOBJ_JOINT, j)!r} is a {jt.name} joint; the "
                             "toolkit compares trees of hinge and slide joints only")
    if m.ntendon:
        raise ValueError(f"tendon {_name(m, obj.mjOBJ_TENDON, 0)!r}: tendons are not "
                         "represented by the toolkit")
    for e in range(m.neq):
        et = mujoco.mjtEq(int(m.eq_type[e]))
        joint = (_name(m, obj.mjOBJ_JOINT, int(m.eq_obj1id[e]))
                 if et == mujoco.mjtEq.mjEQ_JOINT else None)
        if joint is None or joint not in mimic_joints:
            raise ValueError(f"equality constraint {_name(m, obj.mjOBJ_EQUALITY, e)!r} "
                             f"({et.name}) is not represented by the toolkit")
    for a in range(m.nu):
        if m.actuator_dyntype[a] != mujoco.mjtDyn.mjDYN_NONE:
            dyn = mujoco.mjtDyn(int(m.actuator_dyntype[a])).name
            raise ValueError(f"actuator {_name(m, obj.mjOBJ_ACTUATOR, a)!r} has activation "
                             f"dynamics ({dyn}); the toolkit state is (q, qd) only")
    for count, what in ((m.nplugin, "plugins"), (m.nflex, "flexes")):
        if count:
            raise ValueError(f"the model has {count} {what}, not represented by the toolkit")
    if contacts == "error":
        if m.npair:
            raise ValueError(f"contact pair {_name(m, obj.mjOBJ_PAIR, 0)!r}: contacts are not "
                             "represented; pass contacts='disable' to compare without them")
        pairs = _collision_pairs(m)
        if pairs:
            raise ValueError(f"geoms {pairs[0][0]!r} and {pairs[0][1]!r} can collide "
                             f"({len(pairs)} pair(s)); contacts are not represented; pass "
                             "contacts='disable' to compare without them")


def _nonzero_names(m, values, obj, index_of) -> list[str]:
    return [_name(m, obj, int(index_of[i])) for i in np.flatnonzero(np.any(
        np.reshape(values, (len(values), -1)) != 0, axis=1))]


def _switched_off(m: mujoco.MjModel) -> list[str]:
    """Human-readable list of the non-rigid-body terms of ``m`` that are non-zero."""
    out = []
    dof_joint = m.dof_jntid
    for field, what in (("dof_damping", "damping"), ("dof_armature", "armature"),
                        ("dof_frictionloss", "friction loss")):
        names = _nonzero_names(m, getattr(m, field), mujoco.mjtObj.mjOBJ_JOINT, dof_joint)
        if names:
            out.append(f"{what} of joints {names}")
    names = _nonzero_names(m, m.jnt_stiffness, mujoco.mjtObj.mjOBJ_JOINT, np.arange(m.njnt))
    if names:
        out.append(f"springs (stiffness) of joints {names}")
    limited = [_name(m, mujoco.mjtObj.mjOBJ_JOINT, j) for j in np.flatnonzero(m.jnt_limited)]
    if limited:
        out.append(f"limits of joints {limited}")
    names = _nonzero_names(m, m.body_gravcomp, mujoco.mjtObj.mjOBJ_BODY, np.arange(m.nbody))
    if names:
        out.append(f"gravity compensation of bodies {names}")
    if m.nu:
        out.append(f"{m.nu} actuator(s) (torques enter through qfrc_applied)")
    if m.ngeom and not m.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_CONTACT:
        out.append("contacts")
    if m.opt.density or m.opt.viscosity or np.any(m.opt.wind):
        out.append("fluid forces (density, viscosity, wind)")
    return out


def fair_mujoco_model(mj_model: mujoco.MjModel, dt: float, integrator: str,
                      gravity=DEFAULT_GRAVITY) -> tuple[mujoco.MjModel, list[str]]:
    """A copy of ``mj_model`` with the fair options (module docstring) and the list of the
    terms it switched off."""
    if integrator not in INTEGRATORS:
        raise ValueError(f"integrator must be one of {INTEGRATORS}, got {integrator!r}")
    if not dt > 0:
        raise ValueError(f"dt must be positive, got {dt!r}")
    off = _switched_off(mj_model)
    m = robots.rigid_body_only(copy.copy(mj_model))
    bits, enable = mujoco.mjtDisableBit, mujoco.mjtEnableBit
    m.opt.disableflags |= int(bits.mjDSBL_ACTUATION)
    m.opt.disableflags &= ~int(bits.mjDSBL_GRAVITY)
    m.opt.enableflags &= ~(int(enable.mjENBL_SLEEP) | int(enable.mjENBL_OVERRIDE))
    m.opt.density, m.opt.viscosity, m.opt.wind[:] = 0.0, 0.0, 0.0
    m.opt.timestep = float(dt)
    m.opt.integrator = int(MJ_INTEGRATORS[integrator])
    m.opt.gravity[:] = np.asarray(gravity, dtype=np.float64)
    return m, off


def craig_arm(radius: float = 1e-3) -> Model:
    """Craig's 2-link arm (``models.planar_2link()``, unit masses and lengths) with each
    point mass a uniform sphere of ``radius`` (inertia ⅖ m r² about its centre): MuJoCo
    rejects moving bodies with zero inertia. Both simulators then use this model."""
    model = builtin.planar_2link()
    sphere = 0.4 * model.mass[:, None, None] * radius**2 * jnp.eye(3, dtype=model.dtype)
    return eqx.tree_at(lambda m: m.inertia, model, sphere)


def _urdf_mimic_joints(source) -> tuple[str, ...]:
    root = ET.fromstring(robots.urdf_without_geometry(source))
    return tuple(j.get("name") for j in root.iter("joint") if j.find("mimic") is not None)


def _classify(source):
    """(kind, payload): kind in toolkit | urdf | mjcf | mjmodel."""
    if isinstance(source, Model):
        return "toolkit", source
    if isinstance(source, mujoco.MjModel):
        return "mjmodel", source
    if isinstance(source, str) and source == "planar_2link":
        return "toolkit", craig_arm()
    if isinstance(source, str) and source in robots.EXAMPLE_ROBOTS:
        return "urdf", str(robots.example_robot_urdf(source))
    if isinstance(source, (str, pathlib.Path)):
        text = str(source).lstrip()
        if text.startswith("<"):
            tag = ET.fromstring(text).tag
        else:
            path = pathlib.Path(source)
            if not path.is_file():
                raise ValueError(f"source {str(source)!r} is neither a file, an XML string, "
                                 f"'planar_2link' nor one of {sorted(robots.EXAMPLE_ROBOTS)}")
            tag = ET.parse(path).getroot().tag
        if tag == "robot":
            return "urdf", source
        if tag == "mujoco":
            return "mjcf", source
        raise ValueError(f"source root element <{tag}> is neither <robot> (URDF) nor <mujoco>")
    raise TypeError(f"source must be a Model, mujoco.MjModel, path or XML string, "
                    f"got {type(source).__name__}")


def _default_name(source) -> str:
    if isinstance(source, str) and (source == "planar_2link" or source in robots.EXAMPLE_ROBOTS):
        return source
    if isinstance(source, (str, pathlib.Path)) and not str(source).lstrip().startswith("<"):
        return pathlib.Path(source).stem
    return "robot"


def ground_truth(source, dt: float = 0.002, integrator: str = "semi_implicit_euler",
                 gravity=DEFAULT_GRAVITY, *, contacts: str = "error", name: str | None = None
                 ) -> GroundTruth:
    """Build the toolkit and MuJoCo models of ``source`` (module docstring) with fair
    options. ``contacts``: ``"error"`` (default: a model whose geoms can collide raises)
    or ``"disable"`` (compare without contacts)."""
    kind, payload = _classify(source)
    mimic: tuple[str, ...] = ()
    if kind == "toolkit":
        mj_raw = mujoco.MjModel.from_xml_string(to_mjcf(payload))
    elif kind == "urdf":
        mimic = _urdf_mimic_joints(payload)
        mj_raw = robots.mujoco_from_urdf(payload)
    elif kind == "mjcf":
        text = str(payload).lstrip()
        mj_raw = (mujoco.MjModel.from_xml_string(text) if text.startswith("<")
                  else mujoco.MjModel.from_xml_path(str(payload)))
    else:
        mj_raw = payload
    check_representable(mj_raw, contacts=contacts, mimic_joints=mimic)
    if kind == "toolkit":
        model = payload
    elif kind == "urdf":
        model = from_urdf(payload)
    else:
        model = from_mujoco(mj_raw)
    mj_model, off = fair_mujoco_model(mj_raw, dt, integrator, gravity)
    if mimic:
        off.append(f"URDF <mimic> of joints {list(mimic)} (independent joints, as in from_urdf)")
    if kind == "urdf":
        off.append("everything robots.rigid_body_only removes (MuJoCo's URDF import)")
    dof_index = robots.mujoco_dof_index(model, mj_model)
    if model.nv != mj_model.nv or sorted(dof_index.tolist()) != list(range(mj_model.nv)):
        raise ValueError(f"joints of the toolkit model {model.joint_names} do not map one to one "
                         f"onto MuJoCo's {mj_model.nv} degrees of freedom")
    return GroundTruth(name=_default_name(source) if name is None else str(name), model=model,
                       mj_model=mj_model, dof_index=dof_index,
                       dt=float(dt), integrator=integrator,
                       gravity=tuple(float(x) for x in np.asarray(gravity, dtype=float)),
                       switched_off=tuple(off))
