"""Mutation fuzzing of the URDF and MJCF loaders (issue 18), kept as a test.

A seeded corpus of mutated model files is generated from example-robot-data URDFs (Panda,
UR5, Kinova, Talos) and from MJCFs (``to_mjcf`` of Panda and UR5, MuJoCo's own MJCF of the
Kinova written by ``mj_saveLastXML``, a hand-written MJCF with joint anchors): numbers
replaced by nan / inf / 1e400 / text / negative / zero, inertias perturbed off positive
definiteness or the triangle inequality, elements deleted or duplicated, parents rewired into
cycles, joint types renamed, axes zeroed, files truncated, binary, empty, not UTF-8, missing.

Every file is written to disk and loaded by path. Independent judges decide validity: for
URDF Pinocchio's parser (``pin.buildModelFromXML``) plus the physical conditions below,
checked on Pinocchio's model and on the file's own numbers; for MJCF MuJoCo's compiler plus
the same conditions on the compiled ``MjModel``. Each file ends in one category:

* ``valid``: loaded, the judge finds it valid, and our parameters (URDF) or rnea (both) agree
  with the judge's model (rnea at a random state to 1e-9 relative, one jit per topology);
* ``clear``: ``ModelError`` whose message names the file and the mutated element (or its
  joint/link/body), and the judge finds the file invalid or unsupported;
* ``unhelpful``: any other ``ValueError``/``OSError``, or a ``ModelError`` not naming them;
* ``silent``: loaded although the judge finds the file invalid;
* ``refused``: rejected although the judge finds it valid and supported;
* ``wrong``: loaded, valid, but disagreeing with the judge;
* ``crash``: any other exception (KeyError, IndexError, TypeError, ...).

Only ``valid`` and ``clear`` are allowed.

Where the judges and physics disagree the test decides as follows (so a file a peer accepts
may still count as invalid):

* non-finite numbers (nan, inf): Pinocchio reads them and MuJoCo accepts some (``pos="nan"``,
  ``mass="inf"``); they are garbage, so invalid.
* a moving body (one with a joint, fixed links merged) of zero mass: Pinocchio accepts it,
  MuJoCo refuses it ("mass and inertia of moving bodies must be larger than mjMINVAL"), the
  loaders refuse it by default (``allow_massless_links`` opts in): invalid.
* principal moments violating A + B >= C, or an inertia not positive semi-definite, on any
  link, merged or not: Pinocchio accepts them, MuJoCo refuses them, no mass distribution has
  them: invalid. (A point mass, inertia 0, is valid: URDFs of real robots contain them.)
* a zero joint axis: Pinocchio builds a joint that moves nothing; MuJoCo refuses it: invalid.
* a mass matrix (Pinocchio's crba at a random q) that is not positive definite: invalid (the
  loaders refuse a leaf body its joint cannot move).
* a moving joint without ``<limit>``: urdfdom (Pinocchio) requires one; the loaders read no
  limits, so the corpus never deletes a ``<limit>``.
* a joint renamed to ``floating`` (URDF) or ``free``/``ball`` (MJCF): supported where the
  loaders support it (a URDF floating joint hanging from the fixed base, Pinocchio's free
  flyer under the universe; MuJoCo's compiler allows free joints on top-level bodies only),
  one joint per body; such files are valid on matching parameters (URDF) without the rnea
  comparison (multi-DoF dynamics are compared in their own tests).
"""

from __future__ import annotations

import copy
import dataclasses
import pathlib
import tempfile
import xml.etree.ElementTree as ET
from collections import Counter

import mujoco
import numpy as np
import pytest

from lietorch_cartan import models
from lietorch_cartan.dynamics import rnea
from lietorch_cartan.groundtruth import mujoco_dynamics, pinocchio_dynamics
from lietorch_cartan.models import ModelError, robots

SEED = 18
URDF_ROBOTS = {"panda": 190, "ur5": 190, "kinova": 190, "talos": 150}
MJCF_COUNT = 80  # per MJCF source
BAD_NUMBERS = ("nan", "inf", "-inf", "1e400", "-1e400", "abc", "", "1,0", "0x1p3")
SIGNED_NUMBERS = ("-1", "0", "-0.5", "2.5")
BAD_TYPES = ("screw", "Revolute", "ball", "floating", "planar", "", "hinge")
RTOL = 1e-9

ANCHOR_MJCF = """<mujoco model="anchors"><option gravity="0 0 -9.81"/><worldbody>
  <body name="a" pos="0.1 0.2 0.3" quat="0.9 0.1 0.3 0.2">
    <joint name="ja" type="hinge" axis="0 1 0" pos="0.05 0 -0.1"/>
    <inertial pos="0.2 0 0" mass="1.2" diaginertia="0.02 0.03 0.04"/>
    <body name="b" pos="0.3 0 0">
      <joint name="jb" type="slide" axis="1 0 1" pos="0 0.1 0"/>
      <inertial pos="0 0 0.1" quat="0.7 0.7 0 0" mass="0.7" diaginertia="0.01 0.012 0.015"/>
      <body name="c" pos="0 0.2 0">
        <joint name="jc" type="hinge" axis="1 0 0"/>
        <inertial pos="0 0 0.1" mass="0.4" fullinertia="0.01 0.012 0.015 0.001 0 0.002"/>
      </body>
    </body>
  </body></worldbody></mujoco>"""


@dataclasses.dataclass
class Case:
    """One mutated file: ``names`` are the element names an error should mention (empty for
    file-level damage: then only the file)."""

    kind: str  # "urdf" | "mjcf"
    source: str  # robot / MJCF source name
    mutation: str
    data: bytes | None  # None: the file is missing
    names: frozenset[str]


# ---- corpus -------------------------------------------------------------------------------------

def _text(root: ET.Element) -> bytes:
    return ET.tostring(root, encoding="unicode").encode()


def _file_damage(rng, data: bytes, wrong_root: bytes) -> tuple[str, bytes | None]:
    kind = rng.choice(["truncated", "binary", "empty", "whitespace", "non_utf8", "not_xml",
                       "wrong_root", "missing"])
    if kind == "truncated":
        return kind, data[: int(rng.integers(1, len(data) - 1))]
    if kind == "binary":
        return kind, rng.bytes(int(rng.integers(1, 400)))
    if kind == "empty":
        return kind, b""
    if kind == "whitespace":
        return kind, b" \n\t "
    if kind == "non_utf8":
        k = data.index(b'name="') + 6
        return kind, data[:k] + b"\xff\xfe" + data[k:]
    if kind == "not_xml":
        return kind, b"robot: panda\njoints: 7\n"
    if kind == "wrong_root":
        return kind, wrong_root
    return kind, None


def _replace_number(rng, raw: str, signed: bool) -> str:
    parts = raw.split() or ["0"]
    k = int(rng.integers(len(parts)))
    pool = BAD_NUMBERS + (SIGNED_NUMBERS if signed else ())
    parts[k] = str(rng.choice(pool))
    return " ".join(parts)


def _inertia_break(rng, values: dict[str, float]) -> dict[str, float]:
    """Diagonal/off-diagonal entries pushed off positive definiteness or the triangle
    inequality (keys ixx..izz)."""
    v = dict(values)
    a, b = sorted(rng.choice(["ixx", "iyy", "izz"], 2, replace=False))
    off = {("ixx", "iyy"): "ixy", ("ixx", "izz"): "ixz", ("iyy", "izz"): "iyz"}[(a, b)]
    how = rng.choice(["offdiag", "triangle", "negative"])
    if how == "offdiag":
        v[off] = 1.5 * float(np.sqrt(abs(v[a] * v[b]))) + 1e-3
    elif how == "triangle":
        c = ({"ixx", "iyy", "izz"} - {a, b}).pop()
        v[c] = 2.0 * (abs(v[a]) + abs(v[b])) + 1e-3
    else:
        v[a] = -abs(v[a]) - 1e-3
    return v


def _scaled(raw: str, factor) -> str:
    return " ".join(repr(float(x) * float(factor)) for x in raw.split())


def _benign(rng, links, joints) -> None:
    """A valid edit of a URDF tree in place: one link's mass and inertia scaled by one
    factor, or one joint's origin moved and turned."""
    if rng.random() < 0.5:
        inl = [lk.find("inertial") for lk in links if lk.find("inertial") is not None]
        inl = inl[int(rng.integers(len(inl)))]
        factor = rng.uniform(0.5, 2.0)
        inl.find("mass").set("value", _scaled(inl.find("mass").get("value"), factor))
        el = inl.find("inertia")
        for k in el.keys():
            el.set(k, _scaled(el.get(k), factor))
    else:
        origin = joints[int(rng.integers(len(joints)))].find("origin")
        if origin is not None:
            for attr in ("xyz", "rpy"):
                if origin.get(attr):
                    values = np.asarray([float(x) for x in origin.get(attr).split()])
                    values = values + rng.normal(0, 0.1, 3)
                    origin.set(attr, " ".join(repr(float(x)) for x in values))


def urdf_corpus(rng, robot: str, n: int) -> list[Case]:
    base = robots.urdf_without_geometry(robots.example_robot_urdf(robot))
    data = base.encode()
    cases = []
    while len(cases) < n:
        root = ET.fromstring(base)
        links = root.findall("link")
        joints = root.findall("joint")
        child_of = {j.find("child").get("link"): j for j in joints}
        kind = rng.choice(["benign", "benign", "number", "number", "number", "inertia",
                           "delete", "duplicate", "cycle", "type", "axis", "file"])
        names: set[str] = set()
        if kind == "benign":
            _benign(rng, links, joints)
            cases.append(Case("urdf", robot, "benign", _text(root), frozenset()))
            continue
        if kind == "file":
            mutation, blob = _file_damage(rng, data, b"<mujoco/>")
            cases.append(Case("urdf", robot, mutation, blob, frozenset()))
            continue
        if kind in ("number", "inertia"):
            inertial_links = [lk for lk in links if lk.find("inertial") is not None]
            if kind == "inertia":
                link = inertial_links[int(rng.integers(len(inertial_links)))]
                el = link.find("inertial/inertia")
                new = _inertia_break(rng, {k: float(el.get(k)) for k in el.keys()})
                for k, v in new.items():
                    el.set(k, repr(float(v)))
                names = {link.get("name")}
                mutation = "inertia"
            else:
                targets = []
                for lk in inertial_links:
                    inl = lk.find("inertial")
                    targets += [(lk, inl.find("mass"), "value"), (lk, inl.find("origin"), "xyz"),
                                (lk, inl.find("origin"), "rpy")]
                    targets += [(lk, inl.find("inertia"), a) for a in
                                ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")]
                for j in joints:
                    targets += [(j, j.find("origin"), "xyz"), (j, j.find("origin"), "rpy"),
                                (j, j.find("axis"), "xyz")]
                targets = [t for t in targets if t[1] is not None and t[1].get(t[2]) is not None]
                owner, el, attr = targets[int(rng.integers(len(targets)))]
                el.set(attr, _replace_number(rng, el.get(attr), signed=True))
                names = {owner.get("name")}
                mutation = f"number {el.tag}.{attr}"
            joint = child_of.get(next(iter(names)))
            if joint is not None:
                names.add(joint.get("name"))
        elif kind == "delete":
            what = rng.choice(["link", "joint", "parent", "child", "inertial", "mass", "inertia",
                               "origin", "axis"])
            pool = links if what in ("link", "inertial", "mass", "inertia") else joints
            owner = pool[int(rng.integers(len(pool)))]
            if what in ("link", "joint"):
                root.remove(owner)
            else:
                path = {"mass": "inertial/mass", "inertia": "inertial/inertia"}.get(what, what)
                parent_el = owner.find(path.rsplit("/", 1)[0]) if "/" in path else owner
                el = owner.find(path)
                if el is None or parent_el is None:
                    continue
                parent_el.remove(el)
            names = {owner.get("name")}
            if owner.tag == "link":
                for j in joints:  # a deleted link leaves dangling joints / a headless subtree
                    if owner.get("name") in (j.find("parent").get("link"),
                                             j.find("child").get("link")):
                        names |= {j.get("name"), j.find("child").get("link")}
            else:
                names.add(owner.find("child").get("link") if owner.find("child") is not None
                          else owner.get("name"))
            mutation = f"delete {what}"
        elif kind == "duplicate":
            pool = links + joints
            owner = pool[int(rng.integers(len(pool)))]
            root.append(copy.deepcopy(owner))
            names = {owner.get("name")}
            mutation = f"duplicate {owner.tag}"
        elif kind == "cycle":
            joint = joints[int(rng.integers(len(joints)))]
            child = joint.find("child").get("link")
            below = [child]
            for j in joints:  # document order lists parents before children in these URDFs
                if j.find("parent").get("link") in below:
                    below.append(j.find("child").get("link"))
            target = below[int(rng.integers(len(below)))]
            joint.find("parent").set("link", target)
            names = {joint.get("name"), child, target}
            mutation = "cycle"
        elif kind == "type":
            moving = [j for j in joints if j.get("type") != "fixed"]
            joint = moving[int(rng.integers(len(moving)))]
            joint.set("type", str(rng.choice(BAD_TYPES + ("fixed", "continuous"))))
            names = {joint.get("name")}
            mutation = f"type {joint.get('type')!r}"
        else:  # axis
            moving = [j for j in joints if j.get("type") != "fixed" and j.find("axis") is not None]
            joint = moving[int(rng.integers(len(moving)))]
            joint.find("axis").set("xyz", str(rng.choice(["0 0 0", "0 0", "1e-320 0 0",
                                                          "0 0 -2"])))
            names = {joint.get("name")}
            mutation = f"axis {joint.find('axis').get('xyz')!r}"
        cases.append(Case("urdf", robot, mutation, _text(root), frozenset(names)))
    return cases


def mjcf_sources() -> dict[str, str]:
    """MJCF texts: our writer's (Panda, UR5), MuJoCo's own writer's (Kinova), a hand-written
    one with joint anchors, full and diagonal inertias."""
    out = {name: models.to_mjcf(models.load_example_robot(name)) for name in ("panda", "ur5")}
    mj = robots.mujoco_from_urdf(robots.example_robot_urdf("kinova"))
    with tempfile.NamedTemporaryFile(suffix=".xml") as f:
        mujoco.mj_saveLastXML(f.name, mj)
        out["kinova_mujoco"] = pathlib.Path(f.name).read_text()
    out["anchors"] = ANCHOR_MJCF
    return out


def _enclosing_body(el: ET.Element, parent_map) -> str | None:
    while el is not None:
        if el.tag == "body" and el.get("name"):
            return el.get("name")
        el = parent_map.get(el)
    return None


def mjcf_corpus(rng, source: str, base: str, n: int) -> list[Case]:
    data = base.encode()
    cases = []
    while len(cases) < n:
        root = ET.fromstring(base)
        parent_map = {c: p for p in root.iter() for c in p}
        bodies = [b for b in root.iter("body")]
        jnts = [j for j in root.iter("joint")]
        inertials = [i for i in root.iter("inertial")]
        kind = rng.choice(["benign", "benign", "number", "number", "number", "inertia",
                           "delete", "duplicate", "type", "axis", "file"])
        if kind == "benign":  # one body moved, or one body's mass and inertia scaled
            el = bodies[int(rng.integers(len(bodies)))]
            inl = el.find("inertial")
            if inl is not None and rng.random() < 0.5:
                factor = rng.uniform(0.5, 2.0)
                for attr in ("mass", "diaginertia", "fullinertia"):
                    if inl.get(attr):
                        inl.set(attr, " ".join(repr(float(x) * float(factor))
                                               for x in inl.get(attr).split()))
            else:
                pos = np.asarray([float(x) for x in (el.get("pos") or "0 0 0").split()])
                el.set("pos", " ".join(repr(float(x)) for x in pos + rng.normal(0, 0.1, 3)))
            cases.append(Case("mjcf", source, "benign", _text(root), frozenset()))
            continue
        if kind == "file":
            mutation, blob = _file_damage(rng, data, b"<model/>")  # MuJoCo reads <robot> too
            cases.append(Case("mjcf", source, mutation, blob, frozenset()))
            continue
        if kind == "number":
            targets = [(b, a) for b in bodies for a in ("pos", "quat") if b.get(a)]
            targets += [(j, a) for j in jnts for a in ("axis", "pos") if j.get(a)]
            targets += [(i, a) for i in inertials
                        for a in ("pos", "quat", "mass", "diaginertia", "fullinertia") if i.get(a)]
            el, attr = targets[int(rng.integers(len(targets)))]
            el.set(attr, _replace_number(rng, el.get(attr), signed=True))
            mutation = f"number {el.tag}.{attr}"
        elif kind == "inertia":
            el = inertials[int(rng.integers(len(inertials)))]
            if el.get("fullinertia"):
                xx, yy, zz, xy, xz, yz = (float(x) for x in el.get("fullinertia").split())
                v = _inertia_break(rng, dict(ixx=xx, iyy=yy, izz=zz, ixy=xy, ixz=xz, iyz=yz))
                el.set("fullinertia", " ".join(repr(float(v[k])) for k in
                                               ("ixx", "iyy", "izz", "ixy", "ixz", "iyz")))
            else:
                d = [float(x) for x in el.get("diaginertia").split()]
                k = int(rng.integers(3))
                d[k] = -d[k] if rng.random() < 0.3 else 2.0 * (sum(d) - d[k]) + 1e-3
                el.set("diaginertia", " ".join(repr(float(x)) for x in d))
            attr = "inertia"
            mutation = "inertia"
        elif kind == "delete":
            el = [bodies, jnts, inertials][int(rng.integers(3))]
            el = el[int(rng.integers(len(el)))]
            parent_map[el].remove(el)
            mutation = f"delete {el.tag}"
        elif kind == "duplicate":
            el = (bodies + jnts)[int(rng.integers(len(bodies) + len(jnts)))]
            parent = parent_map[el]
            parent.insert(list(parent).index(el), copy.deepcopy(el))
            mutation = f"duplicate {el.tag}"
        elif kind == "type":
            el = jnts[int(rng.integers(len(jnts)))]
            el.set("type", str(rng.choice(["screw", "Hinge", "ball", "free", "", "slide",
                                           "revolute"])))
            mutation = f"type {el.get('type')!r}"
        else:
            el = jnts[int(rng.integers(len(jnts)))]
            el.set("axis", str(rng.choice(["0 0 0", "0 0", "1e-320 0 0", "0 0 -2"])))
            mutation = f"axis {el.get('axis')!r}"
        names = {el.get("name"), _enclosing_body(el, parent_map)} - {None}
        if el.tag == "body":  # a deleted/duplicated body: its joints are named too
            names |= {j.get("name") for j in el.findall("joint") if j.get("name")}
        cases.append(Case("mjcf", source, mutation, _text(root), frozenset(names)))
    return cases


# ---- judges -------------------------------------------------------------------------------------

def _inertia_problem(mass, inertia) -> str | None:
    """Why (mass, 3×3 inertia about the centre) is not a body, or None."""
    ii = np.asarray(inertia, np.float64)
    if not (np.isfinite(mass) and np.all(np.isfinite(ii))):
        return "non-finite"
    if mass < 0:
        return "negative mass"
    scale = max(np.max(np.abs(ii)), 1e-300)
    ev = np.linalg.eigvalsh(0.5 * (ii + ii.T))
    if ev[0] < -1e-9 * scale:
        return "not PSD"
    if ev[0] + ev[1] < ev[2] - 1e-9 * scale:
        return "triangle"
    return None


def _urdf_link_problems(text: str) -> str | None:
    """The file's own numbers (urdfdom reads "0  0" as a vector, and Pinocchio merges fixed
    links before one could see their inertias): every xyz/rpy three finite numbers, every
    link's inertial a body."""
    root = ET.fromstring(text)
    for el in root.iter():
        for attr in ("xyz", "rpy"):
            if el.get(attr) is not None:
                values = [float(x) for x in el.get(attr).split()]
                if len(values) != 3 or not np.all(np.isfinite(values)):
                    return f"<{el.tag} {attr}={el.get(attr)!r}>"
    for link in root.iter("link"):
        inl = link.find("inertial")
        if inl is None:
            continue
        el = inl.find("inertia")
        v = {k: float(el.get(k)) for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")}
        ii = [[v["ixx"], v["ixy"], v["ixz"]], [v["ixy"], v["iyy"], v["iyz"]],
              [v["ixz"], v["iyz"], v["izz"]]]
        problem = _inertia_problem(float(inl.find("mass").get("value")), ii)
        if problem:
            return f"link {link.get('name')}: {problem}"
    return None


def pin_judge(data: bytes | None, rng):
    """(pin model or None, problem or None): None model when Pinocchio refuses the file."""
    import pinocchio as pin

    try:
        text = data.decode("utf-8")
        pm = pin.buildModelFromXML(text)
    except Exception as err:  # noqa: BLE001 - any refusal by the judge
        return None, f"pinocchio: {type(err).__name__}"
    # urdfdom keeps a cycle that hangs off no root, and Pinocchio drops its links silently
    lost = [lk.get("name") for lk in ET.fromstring(text).iter("link")
            if not pm.existFrame(lk.get("name") or "")]
    if lost:
        return pm, f"links {lost} not in Pinocchio's model (unreachable)"
    if pm.nv == 0 or pm.nq != sum(pm.nqs):
        return pm, "no moving joint"
    for j in range(1, pm.njoints):
        if pm.joints[j].shortname() == "JointModelFreeFlyer":
            if pm.parents[j] != 0:
                return pm, f"{pm.names[j]}: a free joint below a moving body"
        elif pm.nvs[j] != 1:
            return pm, "not a tree of 1-dof and free joints"
    for j in range(1, pm.njoints):
        inertia, placement = pm.inertias[j], pm.jointPlacements[j]
        if not (np.all(np.isfinite(placement.homogeneous)) and np.isfinite(inertia.mass)
                and np.all(np.isfinite(inertia.lever))):
            return pm, f"{pm.names[j]}: non-finite"
        if not inertia.mass > 0:
            return pm, f"{pm.names[j]}: moving body of mass {inertia.mass}"
        problem = _inertia_problem(inertia.mass, inertia.inertia)
        if problem:
            return pm, f"{pm.names[j]}: {problem}"
        joint = pm.joints[j]
        if hasattr(joint, "axis") and not np.linalg.norm(joint.axis) > 0:
            return pm, f"{pm.names[j]}: zero axis"
    try:
        problem = _urdf_link_problems(text)
    except (ValueError, AttributeError, TypeError):
        problem = "unreadable inertial"
    if problem:
        return pm, problem
    pd = pm.createData()
    M = pin.crba(pm, pd, pin.integrate(pm, pin.neutral(pm), rng.uniform(-1.0, 1.0, pm.nv)))
    M = np.triu(M) + np.triu(M, 1).T
    ev = np.linalg.eigvalsh(M)
    if not ev[0] > 1e-14 * ev[-1]:
        return pm, "singular mass matrix"
    return pm, None


def mujoco_judge(data: bytes | None, path: str):
    """(MjModel or None, problem or None) from MuJoCo's compiler, finiteness checks and the
    features a Model has (one hinge or slide per body, zero reference positions)."""
    try:
        mj = mujoco.MjModel.from_xml_path(path)
    except Exception as err:  # noqa: BLE001 - any refusal by the judge
        return None, f"mujoco: {str(err).splitlines()[0]}"
    try:  # MuJoCo reads bytes; XML without an encoding declaration must be UTF-8 (XML 1.0)
        data.decode("utf-8")
    except UnicodeDecodeError:
        return mj, "not UTF-8"
    one_dof = np.isin(mj.jnt_type, (mujoco.mjtJoint.mjJNT_HINGE, mujoco.mjtJoint.mjJNT_SLIDE))
    if np.any(mj.body_jntnum > 1) or np.any(mj.qpos0[mj.jnt_qposadr[one_dof]] != 0):
        return mj, "unsupported by Model (several joints per body, ref)"
    for field in ("body_pos", "body_quat", "body_ipos", "body_iquat", "body_mass",
                  "body_inertia", "jnt_axis", "jnt_pos", "site_pos", "site_quat"):
        if not np.all(np.isfinite(getattr(mj, field))):
            return mj, f"non-finite {field}"
    return mj, None


# ---- one file -----------------------------------------------------------------------------------

def _rel_err(a, b) -> float:
    a, b = np.asarray(a), np.asarray(b)
    return float(np.max(np.abs(a - b)) / max(1.0, np.max(np.abs(b))))


def _params_match_pin(model, pm) -> bool:
    """Joint placements and merged inertias equal Pinocchio's (as test_models checks); a
    free joint's placement is its first virtual body's, its inertia its real body's."""
    units = model.topology.joint_units
    if {u[0] for u in units} != {pm.names[j] for j in range(1, pm.njoints)}:
        return False
    rot, trans, mass, com, inertias = (np.asarray(a) for a in (
        model.joint_rotation, model.joint_translation, model.mass, model.com, model.inertia))
    for name, _, vs, _ in units:
        j = pm.getJointId(name)
        first, i = vs.start, vs.stop - 1
        inner = slice(first + 1, i + 1)  # a chain's other bodies sit at its first one
        if not np.all(rot[inner] == [1.0, 0.0, 0.0, 0.0]) or np.any(trans[inner]):
            return False
        placement, inertia = pm.jointPlacements[j], pm.inertias[j]
        w, x, y, z = rot[first]
        R = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                      [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                      [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])
        scale = max(inertia.mass, np.abs(inertia.inertia).max(), 1.0)
        ok = (_rel_err(R, placement.rotation) < 1e-12
              and _rel_err(trans[first], placement.translation) < 1e-12
              and abs(mass[i] - inertia.mass) < 1e-12 * scale
              and _rel_err(com[i], inertia.lever) < 1e-12 * scale
              and np.max(np.abs(inertias[i] - inertia.inertia)) < 1e-12 * scale)
        if not ok:
            return False
    return True


def _state(rng, nv):
    return rng.uniform(-1.0, 1.0, size=(3, nv))


def outcome(case: Case, path, rng, base_topologies, budget: Counter):
    """(category, detail) of one mutated file (module docstring)."""
    loader = models.from_urdf if case.kind == "urdf" else models.from_mjcf
    if case.data is None:
        judge, problem = None, "missing file"
    elif case.kind == "urdf":
        judge, problem = pin_judge(case.data, rng)
    else:
        judge, problem = mujoco_judge(case.data, str(path))
    valid = judge is not None and problem is None
    try:
        model = loader(path)
    except ModelError as err:
        msg = str(err)
        named = not case.names or any(repr(n) in msg for n in case.names)
        if named and str(path) in msg:
            return ("refused", msg) if valid else ("clear", msg)
        return "unhelpful", f"{type(err).__name__}: {msg}"
    except (ValueError, OSError) as err:
        return "unhelpful", f"{type(err).__name__}: {err}"
    except Exception as err:  # noqa: BLE001 - the category under test
        return "crash", f"{type(err).__name__}: {err}"
    if not valid:
        return "silent", problem
    if case.kind == "urdf":
        if not _params_match_pin(model, judge):
            return "wrong", "parameters differ from Pinocchio's"
    if model.topology.multi_dof:  # the rnea comparison below is for 1-DoF trees
        return "valid", ""
    key = (case.source, model.topology)
    if key in base_topologies or budget["compiles"] > 0:
        if key not in base_topologies:
            budget["compiles"] -= 1
            base_topologies.add(key)
        q, qd, qdd = _state(rng, model.nv)
        # the reference recursion: one jit per topology (a kernel is built per model's numbers)
        ours = np.asarray(rnea(model, q, qd, qdd, impl="reference"))
        if case.kind == "urdf":
            ref = pinocchio_dynamics(model, judge, q=q, qd=qd, qdd=qdd, tau=qdd)["rnea"][0]
        else:
            ref = mujoco_dynamics(model, robots.rigid_body_only(judge), q=q, qd=qd, qdd=qdd,
                                  tau=qdd)["rnea"][0]
        if not _rel_err(ours, ref) < RTOL:
            return "wrong", f"rnea differs by {_rel_err(ours, ref):.2e}"
        budget["dynamics"] += 1
    return "valid", ""


def corpus() -> list[Case]:
    rng = np.random.default_rng(SEED)
    cases = []
    for robot, n in URDF_ROBOTS.items():
        cases += urdf_corpus(rng, robot, n)
    for source, text in mjcf_sources().items():
        cases += mjcf_corpus(rng, source, text, MJCF_COUNT)
    return cases


def run(tmp_dir):
    """Counts per category and per (kind, category), and one example detail per category."""
    cases = corpus()
    rng = np.random.default_rng(SEED + 1)
    # rnea is compared on every valid file of an unmutated topology (one jit each) and of 2
    # further topologies
    base = {(robot, models.load_example_robot(robot).topology) for robot in URDF_ROBOTS}
    base |= {(name, models.from_mjcf(text).topology) for name, text in mjcf_sources().items()}
    budget = Counter(compiles=2)
    counts, by_kind, examples = Counter(), Counter(), {}
    for k, case in enumerate(cases):
        suffix = ".urdf" if case.kind == "urdf" else ".xml"
        path = tmp_dir / f"{k:04d}_{case.source}{suffix}"
        if case.data is not None:
            path.write_bytes(case.data)
        cat, detail = outcome(case, path, rng, base, budget)
        counts[cat] += 1
        by_kind[case.kind, cat] += 1
        examples.setdefault(cat, []).append(f"{path.name} [{case.mutation}]: {detail}"[:400])
    return cases, counts, by_kind, examples, budget


@pytest.mark.slow
def test_mutation_corpus(tmp_path):
    """>= 1000 mutated files: each a clear ModelError or a valid model agreeing with the
    judges; none unhelpful, silent, refused, wrong or crashing."""
    cases, counts, by_kind, examples, budget = run(tmp_path)
    assert len(cases) >= 1000
    bad = {c: examples[c][:5] for c in ("unhelpful", "silent", "refused", "wrong", "crash")
           if counts[c]}
    assert not bad, (dict(counts), bad)
    # the corpus exercises both outcomes of both loaders, and the dynamics comparison ran
    for kind in ("urdf", "mjcf"):
        assert by_kind[kind, "clear"] > 100 and by_kind[kind, "valid"] > 50, dict(by_kind)
    assert budget["dynamics"] > 200
