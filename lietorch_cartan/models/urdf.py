"""URDF reader and writer (kinematic and inertial elements only).

``from_urdf`` reads ``<link>``/``<inertial>`` and ``<joint>`` (origin xyz/rpy, axis, parent,
child); visual, collision, meshes, limits (``urdf_joint_limits`` reads them apart),
``<dynamics>``, ``<mimic>`` (mimic joints become independent joints, as in Pinocchio's
default), transmissions and gazebo tags are ignored.
The root link is the fixed base; fixed joints are merged into their parent body (masses,
centres and inertias combined exactly; every merged link stays available as a frame).

Floating bases (`lietorch_cartan.models.configuration`: q = (position, quaternion w, x, y, z),
v = body-frame (linear, angular)):

* ``floating_base=True`` (Pinocchio's ``buildModelFromUrdf(path, pin.JointModelFreeFlyer())``):
  the root link becomes the real body of a free joint named ``"root_joint"`` (identity
  placement: q is the root link's pose in the world) and carries its own ``<inertial>``
  and those of the links fixed to it; the base (``Topology.root_name``) is then the world,
  named ``"world"`` (``"universe"``, Pinocchio's name, if a link is called ``"world"``).
* a ``floating`` joint whose parent is the fixed base (the root link, or a link fixed to
  it) becomes a free joint of its name, its ``<origin>`` the placement (as Pinocchio reads
  it); a floating joint below a moving body is refused (a free joint hangs from the world).

``to_urdf`` writes free joints as ``floating`` joints; URDF has no ball joint, so models
with spherical joints cannot be written.

Body (and so q) order: depth-first pre-order from the root, the children of a link in the
order their joints appear in the file. (Pinocchio's parser visits children sorted by joint
name, MuJoCo keeps its own body order; map vectors by joint name:
``robots.pinocchio_indices``, ``robots.mujoco_dof_index``.) A free joint's chain takes the
place of its joint in this order. A continuous joint has one coordinate, its angle.

Errors: :class:`~lietorch_cartan.models.ModelError` (a ValueError) naming the file (or
``<XML string>``), the link or joint and the attribute: a missing, unreadable, empty or
non-UTF-8 file, malformed XML, a number that is not one (text, ``1,0``) or not finite (nan,
inf, 1e400), a vector with the wrong count, a joint type other than revolute, continuous,
prismatic, fixed, floating (e.g. planar, spherical), a floating joint not hanging from the
fixed base, a joint named ``root_joint`` with ``floating_base``, duplicate links or joints,
a joint without parent or child, a link with two parents, no or several roots, links
unreachable from the root (a loop), unknown links, a zero axis, an ``<inertial>`` without
``<mass>`` or with an ``<inertia>`` lacking one of its six attributes, a link whose (mass,
inertia) is not a rigid body (negative mass; inertia not positive semi-definite or violating
A + B >= C: see ``check_inertial``), and a moving body (with the links fixed to it) without
any ``<inertial>`` or of zero total mass, unless ``allow_massless_links`` (as in Pinocchio;
MuJoCo refuses them too). Point masses (zero inertia) and zero-mass links fixed to a massive
one are accepted, as real URDFs contain them (Talos' force-torque tool links, the Panda's
``panda_link8``); so is a massless body between moving ones with ``allow_massless_links``.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET

import numpy as np
from scipy.spatial.transform import Rotation

from lietorch_cartan.models.errors import ModelError, in_file, read_bytes, source_name
from lietorch_cartan.models.model import (MULTI_DOF, Model, Topology, append_virtual_chain,
                                           inertial_problem)

_MOVING = ("revolute", "continuous", "prismatic")
_SUPPORTED = _MOVING + ("fixed", "floating")
_UNSUPPORTED = ("planar", "spherical")
#: the free joint ``from_urdf(floating_base=True)`` adds (Pinocchio's name)
ROOT_JOINT = "root_joint"
_INERTIA = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")
#: axes shorter than this are refused as zero (MuJoCo's mjMINVAL)
_MIN_AXIS = 1e-15


def _read(source) -> tuple[ET.Element, str]:
    """(the ``<robot>`` element, the name of the source for messages) of a URDF path or XML
    string."""
    name = source_name(source)
    data = source if name == "<XML string>" else read_bytes(source)
    try:
        root = ET.fromstring(data)
    except ET.ParseError as err:
        raise ModelError(f"{name}: malformed URDF XML ({err}; a file without an encoding "
                         "declaration must be UTF-8)") from None
    if root.tag != "robot":
        raise ModelError(f"{name}: URDF root element must be <robot>, got <{root.tag}>")
    return root, name


def _parse_root(source) -> ET.Element:
    return _read(source)[0]


def _floats(elem, attr: str, default, n: int, where: str) -> np.ndarray:
    raw = None if elem is None else elem.get(attr)
    if raw is None:
        return np.asarray(default, dtype=np.float64)
    try:
        vals = [float(x) for x in raw.split()]
    except ValueError:
        raise ModelError(f"{where}: attribute {attr}={raw!r} is not a list of numbers") from None
    if len(vals) != n:
        raise ModelError(f"{where}: attribute {attr}={raw!r} must have {n} numbers")
    if not all(map(math.isfinite, vals)):
        raise ModelError(f"{where}: attribute {attr}={raw!r} is not finite")
    return np.asarray(vals, dtype=np.float64)


def _rpy_matrix(rpy) -> np.ndarray:
    """URDF rpy are fixed-axis roll, pitch, yaw: R = Rz(y) Ry(p) Rx(r)."""
    (cr, cp, cy), (sr, sp, sy) = np.cos(rpy), np.sin(rpy)
    return np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                     [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                     [-sp, cp * sr, cp * cr]])


def _origin(elem, where: str):
    """(R (3, 3), p (3,)) of an ``<origin xyz rpy>`` child (identity if absent)."""
    origin = elem.find("origin")
    xyz = _floats(origin, "xyz", np.zeros(3), 3, f"{where} <origin>")
    rpy = _floats(origin, "rpy", np.zeros(3), 3, f"{where} <origin>")
    return _rpy_matrix(rpy), xyz


def _inertial(link, name: str):
    """(mass, com (3,), inertia about com (3, 3)) in the link frame, or None (not checked
    to be a body: ``_model_of`` checks all links at once)."""
    inertial = link.find("inertial")
    if inertial is None:
        return None
    where = f"link {name!r} <inertial>"
    R, p = _origin(inertial, where)
    mass_el = inertial.find("mass")
    if mass_el is None or mass_el.get("value") is None:
        raise ModelError(f"{where}: missing <mass value=...>")
    mass = float(_floats(mass_el, "value", None, 1, f"{where} <mass>")[0])
    inertia_el = inertial.find("inertia")
    if inertia_el is None:
        raise ModelError(f"{where}: missing <inertia>")
    missing = [k for k in _INERTIA if inertia_el.get(k) is None]
    if missing:
        raise ModelError(f"{where}: <inertia> lacks attribute(s) {missing}")
    v = {k: float(_floats(inertia_el, k, None, 1, f"{where} <inertia>")[0]) for k in _INERTIA}
    inertia = np.asarray([[v["ixx"], v["ixy"], v["ixz"]],
                          [v["ixy"], v["iyy"], v["iyz"]],
                          [v["ixz"], v["iyz"], v["izz"]]])
    return mass, p, inertia, R


def model_from_placements(top: Topology, placements, inertials, frame_placements,
                          dtype=None) -> Model:
    """The Model of ``top`` from per-body joint placements [(R (3, 3), p (3,))], inertials
    [(mass, com (3,), inertia (3, 3))] and per-frame placements [(R, p)] (the parsers' lists)."""
    nb, nf = len(placements), len(frame_placements)

    def quats(pairs, n):
        if n == 0:
            return np.zeros((0, 4))
        return Rotation.from_matrix(np.stack([R for R, _ in pairs])).as_quat(scalar_first=True)

    return Model(top,
                 joint_rotation=quats(placements, nb),
                 joint_translation=np.asarray([p for _, p in placements]).reshape(nb, 3),
                 mass=np.asarray([m for m, _, _ in inertials]).reshape(nb),
                 com=np.asarray([c for _, c, _ in inertials]).reshape(nb, 3),
                 inertia=np.asarray([i for _, _, i in inertials]).reshape(nb, 3, 3),
                 frame_rotation=quats(frame_placements, nf),
                 frame_translation=np.asarray([p for _, p in frame_placements]).reshape(nf, 3),
                 dtype=dtype)


def combine_inertials(parts):
    """Merge rigidly attached (mass, com, inertia about com) triples given in one frame into
    one (exact: parallel-axis theorem). Zero total mass: com 0 and the summed inertias."""
    total = sum(m for m, _, _ in parts)
    if total > 0:
        com = sum(m * c for m, c, _ in parts) / total
    else:
        com = np.zeros(3)
    inertia = np.zeros((3, 3))
    for m, c, ic in parts:
        d = c - com
        inertia = inertia + ic + m * (d @ d * np.eye(3) - np.outer(d, d))
    return total, com, inertia


def from_urdf(source, *, floating_base: bool = False, allow_massless_links: bool = False,
              dtype=None) -> Model:
    """A :class:`Model` from a URDF file path or XML string (module docstring: order, merging,
    floating bases, errors). ``floating_base``: the root link floats on a free joint
    ``"root_joint"`` (nq = nb + 1 for it, nv = nb). ``dtype``: of the parameters (default
    float64, float32 when x64 is off)."""
    robot, name = _read(source)
    with in_file(name):
        return _model_of(robot, floating_base, allow_massless_links, dtype)


def _child_link(joint, role: str, where: str) -> str:
    el = joint.find(role)
    if el is None or not el.get("link"):
        raise ModelError(f"{where}: missing <{role} link=...>")
    return el.get("link")


def _model_of(robot: ET.Element, floating_base: bool, allow_massless_links: bool,
              dtype) -> Model:
    links: dict[str, ET.Element] = {}
    for k, link in enumerate(robot.findall("link")):
        name = link.get("name")
        if not name:
            raise ModelError(f"<link> number {k + 1} has no name")
        if name in links:
            raise ModelError(f"duplicate link {name!r}")
        links[name] = link
    joints = []
    parent_joint: dict[str, str] = {}
    for k, joint in enumerate(robot.findall("joint")):
        name, jtype = joint.get("name"), joint.get("type")
        where = f"joint {name!r}"
        if not name:
            raise ModelError(f"<joint> number {k + 1} has no name")
        if name in {j[0] for j in joints}:
            raise ModelError(f"duplicate joint {name!r}")
        if jtype in _UNSUPPORTED:
            raise ModelError(f"{where}: unsupported joint type {jtype!r} (supported: "
                             f"{_SUPPORTED})")
        if floating_base and name == ROOT_JOINT:
            raise ModelError(f"{where}: the name is taken by the free joint that "
                             "floating_base=True adds")
        if jtype not in _SUPPORTED:
            raise ModelError(f"{where}: unknown joint type {jtype!r}")
        parent, child = (_child_link(joint, role, where) for role in ("parent", "child"))
        for role, lk in (("parent", parent), ("child", child)):
            if lk not in links:
                raise ModelError(f"{where}: {role} link {lk!r} is not a <link> of the URDF")
        if child in parent_joint:
            raise ModelError(f"loop: link {child!r} is the child of joints "
                             f"{parent_joint[child]!r} and {name!r}")
        parent_joint[child] = name
        R, p = _origin(joint, where)
        axis = _floats(joint.find("axis"), "xyz", [1.0, 0.0, 0.0], 3, f"{where} <axis>")
        if jtype in _MOVING:
            norm = np.linalg.norm(axis)
            if not norm > _MIN_AXIS:
                raise ModelError(f"{where}: zero axis <axis xyz={_fmt(axis)!r}>")
            if abs(norm - 1.0) > 4 * np.finfo(np.float64).eps:  # keep unit axes bit-exact
                axis = axis / norm
        joints.append((name, jtype, parent, child, R, p, axis))
    roots = [n for n in links if n not in parent_joint]
    if len(roots) != 1:
        raise ModelError("a URDF must have exactly one root link (not a child of any joint); "
                         f"found {roots}" + (" (every link has a parent: a loop)" if not roots
                                             else ""))
    root = roots[0]
    children: dict[str, list] = {n: [] for n in links}
    for j in joints:
        children[j[2]].append(j)

    # depth-first pre-order, children in document order
    order, stack = [], list(reversed(children[root]))
    while stack:
        j = stack.pop()
        order.append(j)
        stack.extend(reversed(children[j[3]]))
    reached = {root} | {j[3] for j in order}
    if len(reached) != len(links):
        lost = sorted(set(links) - reached)
        loop = [j[0] for j in joints if j[3] in lost]
        raise ModelError(f"links {lost} are not connected to the root {root!r}: joints {loop} "
                         "form a loop")

    link_body = {root: (-1, np.eye(3), np.zeros(3))}
    parents, types, axes, jnames, bnames = [], [], [], [], []
    placements, multi = [], []
    unit_name: dict[int, str] = {}  # real body → the joint as the user names it

    def add_chain(kind: str, jname: str, child: str, parent: int, R, p) -> int:
        """Append the virtual chain of a multi-DoF joint; the index of its real body."""
        first = append_virtual_chain((parents, types, axes, jnames, bnames, placements), kind,
                                     jname, child, parent, (R, p))
        multi.append((kind, first, jname))
        unit_name[len(parents) - 1] = jname
        return len(parents) - 1

    root_name = root
    if floating_base:
        link_body[root] = (add_chain("free", ROOT_JOINT, root, -1, np.eye(3), np.zeros(3)),
                           np.eye(3), np.zeros(3))
        root_name = "universe" if "world" in links else "world"
    for name, jtype, parent, child, R, p, axis in order:
        b, Rb, pb = link_body[parent]
        Rj, pj = Rb @ R, pb + Rb @ p
        if jtype == "fixed":
            link_body[child] = (b, Rj, pj)
            continue
        if jtype == "floating":
            if b >= 0:
                raise ModelError(
                    f"joint {name!r}: a floating joint must hang from the fixed base (the root "
                    f"link {root!r} or a link fixed to it), its parent link {parent!r} moves"
                    + (" (with floating_base=True the root link floats itself)"
                       if floating_base else ""))
            link_body[child] = (add_chain("free", name, child, -1, Rj, pj), np.eye(3),
                                np.zeros(3))
            continue
        link_body[child] = (len(parents), np.eye(3), np.zeros(3))
        unit_name[len(parents)] = name
        parents.append(b)
        types.append(jtype)
        axes.append(tuple(float(x) for x in axis))
        jnames.append(name)
        bnames.append(child)
        placements.append((Rj, pj))

    nb = len(parents)
    parts: list[list] = [[] for _ in range(nb)]
    has_inertial = [False] * nb
    inertials = {name: _inertial(link, name) for name, link in links.items()}
    inertials = {name: v for name, v in inertials.items() if v is not None}
    if inertials:
        problem = inertial_problem([v[0] for v in inertials.values()],
                                   [v[2] for v in inertials.values()])
        if problem is not None:
            raise ModelError(f"link {list(inertials)[problem[0]]!r} <inertial>: {problem[1]}")
    for name, (m, c, ic, R) in inertials.items():
        b, Rb, pb = link_body[name]
        if b < 0:
            continue
        has_inertial[b] = True
        Ri = Rb @ R
        parts[b].append((m, pb + Rb @ c, Ri @ ic @ Ri.T))
    merged = [combine_inertials(p) for p in parts]
    for b, jname in unit_name.items():
        if allow_massless_links:
            break
        if not has_inertial[b]:
            raise ModelError(f"link {bnames[b]!r} (moved by joint {jname!r}) has no "
                             "<inertial> (pass allow_massless_links=True to treat it as "
                             "massless)")
        if not merged[b][0] > 0:
            raise ModelError(f"link {bnames[b]!r} (moved by joint {jname!r}): <mass> "
                             f"{merged[b][0]} of a moving body (with the links fixed to it) "
                             "must be positive (pass allow_massless_links=True to allow "
                             "massless bodies between moving ones)")
    frames = [(n, link_body[n]) for n in links if n not in bnames and n != root_name]
    top = Topology(parents=tuple(parents), joint_types=tuple(types), axes=tuple(axes),
                   joint_names=tuple(jnames), body_names=tuple(bnames),
                   frame_names=tuple(n for n, _ in frames),
                   frame_bodies=tuple(int(fb[0]) for _, fb in frames), root_name=root_name,
                   multi_dof=tuple(multi))
    return model_from_placements(top, placements, merged, [fb[1:] for _, fb in frames], dtype)


def urdf_joint_limits(source, joint_names) -> dict[str, np.ndarray]:
    """The ``<limit>`` of each of ``joint_names`` (e.g. ``model.joint_names``) in a URDF path
    or XML string, arrays (len(joint_names),): ``lower``, ``upper`` (−inf, inf for a
    continuous joint or a missing attribute), ``velocity`` and ``effort`` (inf where
    missing), as Pinocchio reads them. For :func:`lietorch_cartan.optim.position_limits`,
    :func:`~lietorch_cartan.optim.velocity_limits` and a torque box."""
    robot, name = _read(source)
    joints = {j.get("name"): j for j in robot.findall("joint")}
    out = {k: np.full(len(joint_names), np.inf) for k in ("upper", "velocity", "effort")}
    out["lower"] = np.full(len(joint_names), -np.inf)
    for i, jn in enumerate(joint_names):
        if jn not in joints:
            raise ModelError(f"{name}: no joint {jn!r}")
        joint, where = joints[jn], f"{name}: joint {jn!r} <limit>"
        limit = joint.find("limit")
        positions = ("lower", "upper") if joint.get("type") != "continuous" else ()
        for key in positions + ("velocity", "effort"):
            out[key][i] = _floats(limit, key, out[key][i], 1, where).reshape(())
    return out


def _fmt(x) -> str:
    return " ".join(repr(float(v)) for v in np.ravel(x))


def to_urdf(model: Model, name: str = "robot") -> str:
    """URDF XML of the model: one link per body (inertial at the centre of mass, body axes),
    one joint per body, a massless link on a fixed joint per extra frame; a free joint is one
    ``floating`` joint to its real body. Revolute and prismatic joints get placeholder limits
    ±π (URDF requires them); continuous joints none. Numbers are written with full precision
    (``from_urdf(to_urdf(m))`` reproduces m). ModelError if ``model.check()`` fails (an
    edited model with a negative mass, say), for a spherical joint (URDF has none) and for a
    frame on a virtual body of a free joint."""
    top = model.check().topology
    rot = np.asarray(model.joint_rotation, dtype=np.float64)
    trans = np.asarray(model.joint_translation, dtype=np.float64)
    mass, com = np.asarray(model.mass, np.float64), np.asarray(model.com, np.float64)
    inertia = np.asarray(model.inertia, np.float64)
    link_of = lambda b: top.root_name if b < 0 else top.body_names[b]  # noqa: E731
    rpy = lambda q: Rotation.from_quat(q, scalar_first=True).as_euler("xyz")  # noqa: E731
    for f, b in zip(top.frame_names, top.frame_bodies):
        if b >= 0 and top.virtual[b]:
            raise ModelError(f"frame {f!r}: on the virtual body {top.body_names[b]!r} of a "
                             "multi-DoF joint, which URDF cannot hold")
    out = [f'<robot name="{name}">', f'  <link name="{top.root_name}"/>']
    for jname, kind, vs, _ in top.joint_units:
        if kind == "spherical":
            raise ModelError(f"spherical joint {jname!r}: URDF has no ball joint type (write "
                             "the model with to_mjcf)")
        first, i = vs.start, vs.stop - 1  # placement of the first body, the real body i
        ii = inertia[i]
        out += [f'  <link name="{top.body_names[i]}">', "    <inertial>",
                f'      <origin xyz="{_fmt(com[i])}" rpy="0 0 0"/>',
                f'      <mass value="{_fmt(mass[i])}"/>',
                f'      <inertia ixx="{_fmt(ii[0, 0])}" ixy="{_fmt(ii[0, 1])}" '
                f'ixz="{_fmt(ii[0, 2])}" iyy="{_fmt(ii[1, 1])}" iyz="{_fmt(ii[1, 2])}" '
                f'izz="{_fmt(ii[2, 2])}"/>', "    </inertial>", "  </link>"]
        jt = "floating" if kind == "free" else kind
        out += [f'  <joint name="{jname}" type="{jt}">',
                f'    <parent link="{link_of(top.parents[first])}"/>',
                f'    <child link="{top.body_names[i]}"/>',
                f'    <origin xyz="{_fmt(trans[first])}" rpy="{_fmt(rpy(rot[first]))}"/>']
        if kind not in MULTI_DOF:
            out.append(f'    <axis xyz="{_fmt(top.axes[i])}"/>')
        if jt in ("revolute", "prismatic"):
            out.append('    <limit lower="-3.141592653589793" upper="3.141592653589793" '
                       'effort="100.0" velocity="10.0"/>')
        out.append("  </joint>")
    frot = np.asarray(model.frame_rotation, np.float64)
    ftrans = np.asarray(model.frame_translation, np.float64)
    for k, (fname, b) in enumerate(zip(top.frame_names, top.frame_bodies)):
        out += [f'  <link name="{fname}"/>', f'  <joint name="{fname}_fixed" type="fixed">',
                f'    <parent link="{link_of(b)}"/>', f'    <child link="{fname}"/>',
                f'    <origin xyz="{_fmt(ftrans[k])}" rpy="{_fmt(rpy(frot[k]))}"/>', "  </joint>"]
    out.append("</robot>")
    return "\n".join(out) + "\n"
