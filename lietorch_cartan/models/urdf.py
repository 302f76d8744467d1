"""URDF reader and writer (kinematic and inertial elements only).

``from_urdf`` reads ``<link>``/``<inertial>`` and ``<joint>`` (origin xyz/rpy, axis, parent,
child); visual, collision, meshes, limits, ``<dynamics>``, ``<mimic>`` (mimic joints become
independent joints, as in Pinocchio's default), transmissions and gazebo tags are ignored.
The root link is the fixed base; fixed joints are merged into their parent body (masses,
centres and inertias combined exactly; every merged link stays available as a frame).

Body (and so q) order: depth-first pre-order from the root, the children of a link in the
order their joints appear in the file. (Pinocchio's parser visits children sorted by joint
name, MuJoCo keeps its own body order; map vectors by ``model.joint_names``.) A continuous
joint has one coordinate, its angle.

Errors (ValueError naming the element): malformed XML, a joint type other than revolute,
continuous, prismatic, fixed (e.g. floating, planar), a link with two parents (a loop), no or
several roots, unreachable links, unknown links, a zero axis, an ``<inertial>`` without
``<mass>`` or with an ``<inertia>`` lacking one of its six attributes, a negative mass or a
non-positive-semi-definite inertia, and a moving body without any ``<inertial>`` (unless
``allow_massless_links``). Point masses (zero inertia) and zero-mass links are accepted, as
real URDFs contain them (Talos' force-torque tool links, the Panda's ``panda_link8``).
"""

from __future__ import annotations

import os
import xml.etree.ElementTree as ET

import numpy as np
from scipy.spatial.transform import Rotation

from lietorch_cartan.models.model import Model, Topology, check_inertial

_MOVING = ("revolute", "continuous", "prismatic")
_UNSUPPORTED = ("floating", "planar", "spherical")
_INERTIA = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")


def _parse_root(source) -> ET.Element:
    text = source if isinstance(source, str) and source.lstrip().startswith("<") else None
    try:
        if text is not None:
            root = ET.fromstring(text)
        else:
            root = ET.parse(os.fspath(source)).getroot()
    except ET.ParseError as err:
        raise ValueError(f"malformed URDF XML: {err}") from None
    if root.tag != "robot":
        raise ValueError(f"URDF root element must be <robot>, got <{root.tag}>")
    return root


def _floats(elem, attr: str, default, n: int, where: str) -> np.ndarray:
    raw = None if elem is None else elem.get(attr)
    if raw is None:
        return np.asarray(default, dtype=np.float64)
    try:
        vals = np.asarray([float(x) for x in raw.split()], dtype=np.float64)
    except ValueError:
        raise ValueError(f"{where}: attribute {attr}={raw!r} is not a list of numbers") from None
    if vals.shape != (n,):
        raise ValueError(f"{where}: attribute {attr}={raw!r} must have {n} numbers")
    return vals


def _origin(elem, where: str):
    """(R (3, 3), p (3,)) of an ``<origin xyz rpy>`` child (identity if absent); URDF rpy are
    fixed-axis roll, pitch, yaw: R = Rz(y) Ry(p) Rx(r)."""
    origin = elem.find("origin")
    xyz = _floats(origin, "xyz", np.zeros(3), 3, f"{where} <origin>")
    rpy = _floats(origin, "rpy", np.zeros(3), 3, f"{where} <origin>")
    return Rotation.from_euler("xyz", rpy).as_matrix(), xyz


def _inertial(link, name: str):
    """(mass, com (3,), inertia about com (3, 3)) in the link frame, or None."""
    inertial = link.find("inertial")
    if inertial is None:
        return None
    where = f"link {name!r} <inertial>"
    R, p = _origin(inertial, where)
    mass_el = inertial.find("mass")
    if mass_el is None or mass_el.get("value") is None:
        raise ValueError(f"{where}: missing <mass value=...>")
    mass = float(_floats(mass_el, "value", None, 1, where)[0])
    inertia_el = inertial.find("inertia")
    if inertia_el is None:
        raise ValueError(f"{where}: missing <inertia>")
    missing = [k for k in _INERTIA if inertia_el.get(k) is None]
    if missing:
        raise ValueError(f"{where}: <inertia> lacks attribute(s) {missing}")
    v = {k: float(_floats(inertia_el, k, None, 1, where)[0]) for k in _INERTIA}
    inertia = np.asarray([[v["ixx"], v["ixy"], v["ixz"]],
                          [v["ixy"], v["iyy"], v["iyz"]],
                          [v["ixz"], v["iyz"], v["izz"]]])
    check_inertial(f"link {name!r}", mass, inertia)
    return mass, p, R @ inertia @ R.T


def model_from_placements(top: Topology, placements, inertials, frame_placements,
                          dtype=None) -> Model:
    """The Model of ``top`` from per-body joint placements [(R (3, 3), p (3,))], inertials
    [(mass, com (3,), inertia (3, 3))] and per-frame placements [(R, p)] (the parsers' lists)."""
    nb, nf = len(placements), len(frame_placements)

    def quats(pairs, n):
        return np.asarray([Rotation.from_matrix(R).as_quat(scalar_first=True)
                           for R, _ in pairs]).reshape(n, 4)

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


def from_urdf(source, *, allow_massless_links: bool = False, dtype=None) -> Model:
    """A :class:`Model` from a URDF file path or XML string (module docstring: order, merging,
    errors). ``dtype``: of the parameters (default float64, float32 when x64 is off)."""
    robot = _parse_root(source)
    links: dict[str, ET.Element] = {}
    for link in robot.findall("link"):
        name = link.get("name")
        if not name:
            raise ValueError("URDF <link> without a name")
        if name in links:
            raise ValueError(f"URDF: duplicate link {name!r}")
        links[name] = link
    joints = []
    parent_joint: dict[str, str] = {}
    for joint in robot.findall("joint"):
        name, jtype = joint.get("name"), joint.get("type")
        where = f"joint {name!r}"
        if not name:
            raise ValueError("URDF <joint> without a name")
        if jtype in _UNSUPPORTED:
            raise ValueError(f"{where}: unsupported joint type {jtype!r} (supported: "
                             f"{_MOVING + ('fixed',)})")
        if jtype not in _MOVING + ("fixed",):
            raise ValueError(f"{where}: unknown joint type {jtype!r}")
        parent = joint.find("parent")
        child = joint.find("child")
        parent = None if parent is None else parent.get("link")
        child = None if child is None else child.get("link")
        for role, lk in (("parent", parent), ("child", child)):
            if lk not in links:
                raise ValueError(f"{where}: {role} link {lk!r} is not a <link> of the URDF")
        if child in parent_joint:
            raise ValueError(f"URDF loop: link {child!r} is the child of joints "
                             f"{parent_joint[child]!r} and {name!r}")
        parent_joint[child] = name
        R, p = _origin(joint, where)
        axis = _floats(joint.find("axis"), "xyz", [1.0, 0.0, 0.0], 3, f"{where} <axis>")
        if jtype != "fixed":
            norm = np.linalg.norm(axis)
            if not norm > 0:
                raise ValueError(f"{where}: zero axis")
            if abs(norm - 1.0) > 4 * np.finfo(np.float64).eps:  # keep unit axes bit-exact
                axis = axis / norm
        joints.append((name, jtype, parent, child, R, p, axis))
    roots = [n for n in links if n not in parent_joint]
    if len(roots) != 1:
        raise ValueError(f"URDF must have exactly one root link (not a child of any joint); "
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
        raise ValueError(f"URDF: links {sorted(set(links) - reached)} are not connected to the "
                         f"root {root!r} (a loop)")

    link_body = {root: (-1, np.eye(3), np.zeros(3))}
    parents, types, axes, jnames, bnames = [], [], [], [], []
    placements = []
    for name, jtype, parent, child, R, p, axis in order:
        b, Rb, pb = link_body[parent]
        Rj, pj = Rb @ R, pb + Rb @ p
        if jtype == "fixed":
            link_body[child] = (b, Rj, pj)
            continue
        link_body[child] = (len(parents), np.eye(3), np.zeros(3))
        parents.append(b)
        types.append(jtype)
        axes.append(tuple(float(x) for x in axis))
        jnames.append(name)
        bnames.append(child)
        placements.append((Rj, pj))

    nb = len(parents)
    parts: list[list] = [[] for _ in range(nb)]
    has_inertial = [False] * nb
    for name, link in links.items():
        inertial = _inertial(link, name)
        b, Rb, pb = link_body[name]
        if inertial is None or b < 0:
            continue
        has_inertial[b] = True
        m, c, ic = inertial
        parts[b].append((m, pb + Rb @ c, Rb @ ic @ Rb.T))
    for b in range(nb):
        if not has_inertial[b] and not allow_massless_links:
            raise ValueError(f"link {bnames[b]!r} (moved by joint {jnames[b]!r}) has no "
                             "<inertial> (pass allow_massless_links=True to treat it as massless)")
    merged = [combine_inertials(p) for p in parts]
    frames = [(n, link_body[n]) for n in links if n not in bnames and n != root]
    top = Topology(parents=tuple(parents), joint_types=tuple(types), axes=tuple(axes),
                   joint_names=tuple(jnames), body_names=tuple(bnames),
                   frame_names=tuple(n for n, _ in frames),
                   frame_bodies=tuple(int(fb[0]) for _, fb in frames), root_name=root)
    return model_from_placements(top, placements, merged, [fb[1:] for _, fb in frames], dtype)


def _fmt(x) -> str:
    return " ".join(repr(float(v)) for v in np.ravel(x))


def to_urdf(model: Model, name: str = "robot") -> str:
    """URDF XML of the model: one link per body (inertial at the centre of mass, body axes),
    one joint per body, a massless link on a fixed joint per extra frame. Revolute and
    prismatic joints get placeholder limits ±π (URDF requires them); continuous joints none.
    Numbers are written with full precision (``from_urdf(to_urdf(m))`` reproduces m)."""
    top = model.topology
    rot = np.asarray(model.joint_rotation, dtype=np.float64)
    trans = np.asarray(model.joint_translation, dtype=np.float64)
    mass, com = np.asarray(model.mass, np.float64), np.asarray(model.com, np.float64)
    inertia = np.asarray(model.inertia, np.float64)
    link_of = lambda b: top.root_name if b < 0 else top.body_names[b]  # noqa: E731
    rpy = lambda q: Rotation.from_quat(q, scalar_first=True).as_euler("xyz")  # noqa: E731
    out = [f'<robot name="{name}">', f'  <link name="{top.root_name}"/>']
    for i in range(top.nb):
        ii = inertia[i]
        out += [f'  <link name="{top.body_names[i]}">', "    <inertial>",
                f'      <origin xyz="{_fmt(com[i])}" rpy="0 0 0"/>',
                f'      <mass value="{_fmt(mass[i])}"/>',
                f'      <inertia ixx="{_fmt(ii[0, 0])}" ixy="{_fmt(ii[0, 1])}" '
                f'ixz="{_fmt(ii[0, 2])}" iyy="{_fmt(ii[1, 1])}" iyz="{_fmt(ii[1, 2])}" '
                f'izz="{_fmt(ii[2, 2])}"/>', "    </inertial>", "  </link>"]
        jt = top.joint_types[i]
        out += [f'  <joint name="{top.joint_names[i]}" type="{jt}">',
                f'    <parent link="{link_of(top.parents[i])}"/>',
                f'    <child link="{top.body_names[i]}"/>',
                f'    <origin xyz="{_fmt(trans[i])}" rpy="{_fmt(rpy(rot[i]))}"/>',
                f'    <axis xyz="{_fmt(top.axes[i])}"/>']
        if jt != "continuous":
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
