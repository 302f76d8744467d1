"""MuJoCo models: from a compiled ``mujoco.MjModel`` or an MJCF file, and back to MJCF.

``from_mujoco`` reads the compiled model (so MuJoCo's own parser and compiler have already
resolved defaults, includes, ``fromto`` and inertias from geometry): one body per hinge or
slide joint, a virtual chain per free or ball joint (`lietorch_cartan.models.virtual_chain`),
bodies without joints welded (merged) into their parent, in MuJoCo's body order, so q is
MuJoCo's qpos order and v its qvel order (`robots.mujoco_qpos_index`/``mujoco_dof_index``
map them by name). A joint's anchor ``jnt_pos`` becomes the body (joint) frame origin; when
it is not the MuJoCo body origin the MuJoCo body frame is kept as the extra frame
``"<body>/mujoco"``; welded bodies and sites become extra frames too.

Free and ball joints (`lietorch_cartan.models.configuration` for the conventions):

* ``free`` (top-level bodies only, as MuJoCo requires): the placement is the identity, so q
  is the body's world pose (position, quaternion w, x, y, z), MuJoCo's qpos exactly; the
  body's MJCF ``pos``/``quat`` is only MuJoCo's initial pose ``qpos0`` (not stored in the
  Model: ``configuration.from_mujoco(model, mj_model.qpos0[mujoco_qpos_index(model,
  mj_model)])["q"]`` is it in our coordinates, here the same numbers). qvel differs: MuJoCo's
  linear velocity is in the world frame, ours in the body frame (``configuration.to_mujoco``).
* ``ball``: the placement is the body's pos/quat (and the anchor), q the quaternion of the
  body in it (MuJoCo's qpos; ``qpos0`` is the identity), v the body-frame angular velocity
  (MuJoCo's qvel).

Errors: :class:`~lietorch_cartan.models.ModelError` naming the file (or ``<XML string>``) and
the element: a missing, unreadable, empty or non-UTF-8 file; everything MuJoCo's parser and
compiler refuse (their message, with the element and its enclosing named body or joint
looked up from MuJoCo's line number, e.g. a free joint below the top level); non-finite
numbers MuJoCo lets through (``pos="nan"``, ``mass="inf"``, a NaN axis); and what a ``Model``
cannot hold: bodies with several joints (a ball and a hinge, say), hinges and slides with a
nonzero reference position (``ref``/``qpos0``).

Hinges are ``"revolute"`` joints (MuJoCo does not tell continuous joints apart). Passive and
constraint terms (damping, armature, friction loss, springs, limits) are not part of a
``Model``: it is rigid-body dynamics only.

``to_mjcf`` writes an MJCF that MuJoCo loads: nested bodies, one hinge/slide joint each
(no limits, damping, armature, friction or stiffness), one body with a ``free`` or ``ball``
joint per multi-DoF joint (its pos/quat the joint's placement: for a free joint MuJoCo's
qpos0, the world pose at our neutral q), ``<inertial pos mass fullinertia>``,
extra frames as sites, no geoms; gravity as given. MuJoCo rejects moving bodies whose mass or
inertia is below mjMINVAL (zero-mass intermediate bodies, point masses): such models (e.g.
``planar_2link``, ``insect_leg``) cannot be written for MuJoCo.
"""

from __future__ import annotations

import re
import xml.parsers.expat

import numpy as np
from scipy.spatial.transform import Rotation

from lietorch_cartan.models.errors import ModelError, in_file, read_bytes, source_name
from lietorch_cartan.models.model import MULTI_DOF, Model, Topology, append_virtual_chain
from lietorch_cartan.models.urdf import combine_inertials, model_from_placements


def _rot(wxyz) -> np.ndarray:
    return Rotation.from_quat(np.asarray(wxyz, np.float64), scalar_first=True).as_matrix()


def _finite(what: str, **fields) -> None:
    """ModelError naming ``what`` and the MuJoCo field unless every value is finite (and
    quaternions, fields ending in ``quat``, nonzero)."""
    for field, value in fields.items():
        value = np.asarray(value, np.float64)
        if not np.all(np.isfinite(value)) or (field.endswith("quat") and not np.any(value)):
            raise ModelError(f"{what}: MuJoCo {field} {value.tolist()} is not finite"
                             + (" and nonzero" if field.endswith("quat") else ""))


def from_mujoco(mj_model, dtype=None) -> Model:
    """A :class:`Model` from a compiled ``mujoco.MjModel`` (module docstring)."""
    import mujoco

    name_of = lambda obj, i, prefix: (mujoco.mj_id2name(mj_model, obj, i)  # noqa: E731
                                      or f"{prefix}{i}")
    hinge, slide = int(mujoco.mjtJoint.mjJNT_HINGE), int(mujoco.mjtJoint.mjJNT_SLIDE)
    kinds = {int(mujoco.mjtJoint.mjJNT_FREE): "free", int(mujoco.mjtJoint.mjJNT_BALL): "spherical"}
    carrier = {0: (-1, np.eye(3), np.zeros(3))}  # MuJoCo body → (our body, pose in it)
    parents, types, axes, jnames, bnames, placements = [], [], [], [], [], []
    frames, multi = [], []
    for b in range(1, mj_model.nbody):
        bname = name_of(mujoco.mjtObj.mjOBJ_BODY, b, "body")
        _finite(f"body {bname!r}", body_pos=mj_model.body_pos[b], body_quat=mj_model.body_quat[b],
                body_ipos=mj_model.body_ipos[b], body_iquat=mj_model.body_iquat[b],
                body_mass=mj_model.body_mass[b], body_inertia=mj_model.body_inertia[b])
        k, Rk, pk = carrier[int(mj_model.body_parentid[b])]
        R = Rk @ _rot(mj_model.body_quat[b])
        p = pk + Rk @ mj_model.body_pos[b]
        nj = int(mj_model.body_jntnum[b])
        if nj == 0:
            carrier[b] = (k, R, p)
            frames.append((bname, k, R, p))
            continue
        if nj > 1:
            raise ModelError(f"body {bname!r} has {nj} joints; one joint per body is "
                             "supported")
        j = int(mj_model.body_jntadr[b])
        jname = name_of(mujoco.mjtObj.mjOBJ_JOINT, j, "joint")
        jtype = int(mj_model.jnt_type[j])
        if jtype not in (hinge, slide) and jtype not in kinds:
            raise ModelError(f"joint {jname!r} (body {bname!r}): unsupported type "
                             f"{mujoco.mjtJoint(jtype).name} (hinge, slide, ball and free are "
                             "supported)")
        _finite(f"joint {jname!r}", jnt_pos=mj_model.jnt_pos[j], jnt_axis=mj_model.jnt_axis[j])
        anchor = np.asarray(mj_model.jnt_pos[j], np.float64)
        if jtype in kinds:
            kind = kinds[jtype]
            if kind == "free":
                # MuJoCo's compiler refuses free joints below the top level and puts them at
                # the body origin; qpos is the body's world pose: identity placement
                if k != -1 or np.any(anchor != 0):
                    raise ModelError(f"free joint {jname!r} (body {bname!r}) must be at the "
                                     "origin of a top-level body")
                R, p = np.eye(3), np.zeros(3)
            first = append_virtual_chain((parents, types, axes, jnames, bnames, placements),
                                         kind, jname, bname, k, (R, p + R @ anchor))
            multi.append((kind, first, jname))
        else:
            if mj_model.qpos0[mj_model.jnt_qposadr[j]] != 0:
                raise ModelError(f"joint {jname!r}: nonzero reference position "
                                 f"{mj_model.qpos0[mj_model.jnt_qposadr[j]]} is not supported")
            axis = np.asarray(mj_model.jnt_axis[j], np.float64)
            if abs(np.linalg.norm(axis) - 1.0) > 4 * np.finfo(np.float64).eps:
                axis = axis / np.linalg.norm(axis)
            parents.append(k)
            types.append("revolute" if jtype == hinge else "prismatic")
            axes.append(tuple(float(x) for x in axis))
            jnames.append(jname)
            bnames.append(bname)
            placements.append((R, p + R @ anchor))
        carrier[b] = (len(parents) - 1, np.eye(3), -anchor)
        if np.any(anchor != 0):
            frames.append((f"{bname}/mujoco", len(parents) - 1, np.eye(3), -anchor))
    for s in range(mj_model.nsite):
        k, R, p = carrier[int(mj_model.site_bodyid[s])]
        _finite(f"site {name_of(mujoco.mjtObj.mjOBJ_SITE, s, 'site')!r}",
                site_pos=mj_model.site_pos[s], site_quat=mj_model.site_quat[s])
        frames.append((name_of(mujoco.mjtObj.mjOBJ_SITE, s, "site"), k,
                       R @ _rot(mj_model.site_quat[s]), p + R @ mj_model.site_pos[s]))
    nb = len(parents)
    parts: list[list] = [[] for _ in range(nb)]
    for b in range(1, mj_model.nbody):
        k, R, p = carrier[b]
        if k < 0:
            continue
        Ri = R @ _rot(mj_model.body_iquat[b])
        parts[k].append((float(mj_model.body_mass[b]), p + R @ mj_model.body_ipos[b],
                         Ri @ np.diag(mj_model.body_inertia[b]) @ Ri.T))
    merged = [combine_inertials(p) for p in parts]
    top = Topology(parents=tuple(parents), joint_types=tuple(types), axes=tuple(axes),
                   joint_names=tuple(jnames), body_names=tuple(bnames),
                   frame_names=tuple(f[0] for f in frames),
                   frame_bodies=tuple(int(f[1]) for f in frames),
                   root_name=mujoco.mj_id2name(mj_model, mujoco.mjtObj.mjOBJ_BODY, 0) or "world",
                   multi_dof=tuple(multi))
    return model_from_placements(top, placements, merged, [f[2:] for f in frames], dtype)


def from_mjcf(source, dtype=None) -> Model:
    """A :class:`Model` from an MJCF file path or XML string (compiled by MuJoCo; errors: see
    the module docstring)."""
    import mujoco

    name = source_name(source)
    data = source.encode() if name == "<XML string>" else read_bytes(source)
    try:
        data.decode("utf-8")
    except UnicodeDecodeError as err:
        raise ModelError(f"{name}: not UTF-8 text (byte {err.start}); MJCF files are UTF-8"
                         ) from None
    try:
        if name == "<XML string>":
            mj_model = mujoco.MjModel.from_xml_string(source)
        else:
            mj_model = mujoco.MjModel.from_xml_path(name)
    except ValueError as err:
        raise ModelError(f"{name}: MuJoCo refuses the model: {_mujoco_message(str(err), data)}"
                         ) from None
    with in_file(name):
        return from_mujoco(mj_model, dtype=dtype)


_MUJOCO_LINE = re.compile(r"Element (?:name '[^']*', id \d+, |'(\w+)', )?line (\d+)")


def _mujoco_message(message: str, data: bytes) -> str:
    """MuJoCo's error on one line, followed by the element it names by line number and its
    nearest named element (itself, or the enclosing body)."""
    text = "; ".join(line.strip() for line in message.splitlines() if line.strip())
    match = _MUJOCO_LINE.search(message)
    if match is None:
        return text
    tag, line = match.group(1), int(match.group(2))
    parser = xml.parsers.expat.ParserCreate()
    stack: list[tuple[str, str | None]] = []
    found: list[list[tuple[str, str | None]]] = []

    def start(el, attrs):
        stack.append((el, attrs.get("name")))
        if parser.CurrentLineNumber == line and (tag is None or el == tag) and not found:
            found.append(list(stack))

    parser.StartElementHandler = start
    parser.EndElementHandler = lambda el: stack.pop()
    try:
        parser.Parse(data, True)
    except xml.parsers.expat.ExpatError:
        pass
    if not found:
        return text
    el, el_name = found[0][-1]
    named = [(t, n) for t, n in reversed(found[0][:-1]) if n and t in ("body", "joint")]
    where = f"<{el}" + (f" name={el_name!r}>" if el_name else ">")
    if named:
        where += f" in {named[0][0]} {named[0][1]!r}"
    return f"{text} [{where}, line {line}]"


def _fmt(x) -> str:
    return " ".join(repr(float(v)) for v in np.ravel(x))


def to_mjcf(model: Model, gravity=(0.0, 0.0, -9.81), name: str = "lietorch_cartan") -> str:
    """MJCF XML of the model for MuJoCo (module docstring); ``from_mjcf(to_mjcf(m))`` gives
    m back up to rounding (MuJoCo stores inertias diagonalised) when every free joint has the
    identity placement (as ``from_mjcf`` and ``from_urdf(floating_base=True)`` make them;
    otherwise the placement moves into the body's pose, q into MuJoCo's qpos). ModelError if
    ``model.check()`` fails or a frame sits on a virtual body of a multi-DoF joint."""
    top = model.check().topology
    rot = np.asarray(model.joint_rotation, np.float64)
    trans = np.asarray(model.joint_translation, np.float64)
    mass, com = np.asarray(model.mass, np.float64), np.asarray(model.com, np.float64)
    inertia = np.asarray(model.inertia, np.float64)
    frot = np.asarray(model.frame_rotation, np.float64)
    ftrans = np.asarray(model.frame_translation, np.float64)
    units = {vs.start: (jname, kind, vs.stop - 1) for jname, kind, vs, _ in top.joint_units}
    for f, b in zip(top.frame_names, top.frame_bodies):
        if b >= 0 and top.virtual[b]:
            raise ModelError(f"frame {f!r}: on the virtual body {top.body_names[b]!r} of a "
                             "multi-DoF joint, which MJCF cannot hold")

    def sites(body: int, indent: str) -> list[str]:
        return [f'{indent}<site name="{f}" pos="{_fmt(ftrans[k])}" quat="{_fmt(frot[k])}"/>'
                for k, (f, b) in enumerate(zip(top.frame_names, top.frame_bodies)) if b == body]

    def body(first: int, depth: int) -> list[str]:
        ind = "  " * depth
        jname, kind, i = units[first]
        ii = inertia[i]
        full = (ii[0, 0], ii[1, 1], ii[2, 2], ii[0, 1], ii[0, 2], ii[1, 2])
        lines = [f'{ind}<body name="{top.body_names[i]}" pos="{_fmt(trans[first])}" '
                 f'quat="{_fmt(rot[first])}">']
        if kind in MULTI_DOF:
            jtype = {"free": "free", "spherical": "ball"}[kind]
            lines.append(f'{ind}  <joint name="{jname}" type="{jtype}" pos="0 0 0" damping="0" '
                         'armature="0" frictionloss="0" stiffness="0"/>')
        else:
            jtype = "slide" if kind == "prismatic" else "hinge"
            lines.append(f'{ind}  <joint name="{jname}" type="{jtype}" '
                         f'axis="{_fmt(top.axes[i])}" pos="0 0 0" limited="false" damping="0" '
                         f'armature="0" frictionloss="0" stiffness="0"/>')
        lines.append(f'{ind}  <inertial pos="{_fmt(com[i])}" mass="{_fmt(mass[i])}" '
                     f'fullinertia="{_fmt(full)}"/>')
        lines += sites(i, ind + "  ")
        for c in top.children[i]:
            lines += body(c, depth + 1)
        return lines + [f"{ind}</body>"]

    out = [f'<mujoco model="{name}">',
           '  <compiler angle="radian" autolimits="false" inertiafromgeom="false" '
           'balanceinertia="false" boundmass="0" boundinertia="0"/>',
           f'  <option gravity="{_fmt(gravity)}" integrator="Euler">',
           '    <flag contact="disable" limit="disable" equality="disable" '
           'frictionloss="disable"/>',
           "  </option>", "  <worldbody>"]
    out += sites(-1, "    ")
    for i in range(top.nb):
        if top.parents[i] < 0:
            out += body(i, 2)  # a top-level body is the first of its joint's chain
    out += ["  </worldbody>", "</mujoco>"]
    return "\n".join(out) + "\n"
