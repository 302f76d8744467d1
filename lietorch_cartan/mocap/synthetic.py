"""Synthetic ground truth for marker-based inverse dynamics: a human-like leg in MuJoCo.

The leg of Lasenby et al. §4: thigh, shank and foot modelled as solid cylinders (principal
axes along the link frames, centre of mass at mid-length), hanging from a platform that
oscillates sideways (the bridge experiment; amplitude 0 gives a fixed platform). The hip is a
ball joint made of three hinges x, y, z at one point (``hip="hinges"``, the default) or a
MuJoCo ``ball`` joint (``hip="ball"``, loadable by ``models.from_mjcf``), knee and ankle are
hinges. The motion is prescribed (smooth sums of sines, analytic velocities and
accelerations; the ball hip follows the same rotation, q = q_x(α) ⊗ q_y(β) ⊗ q_z(γ) of the
three hinge angles, with ω = 2 vec(q̄ ⊗ q̇), ω̇ = 2 vec(q̄ ⊗ q̈) in the thigh frame) and MuJoCo's
inverse dynamics (``mj_inverse``) and ``mj_rnePostConstraint`` give the joint torques and
the interaction wrenches between bodies exactly at every sample, independently of any
integrator. Markers are sites rigidly attached to each body (three per link).

This is the only module of the package that calls MuJoCo's C API at data-generation time;
the recovery algorithm (``lietorch_cartan.mocap.inverse_dynamics``) only sees markers.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import jax
import numpy as np

from lietorch_cartan.ga.g3 import Rotor
from lietorch_cartan.mocap.inverse_dynamics import MarkerChain, inverse_dynamics_from_markers

#: (name, length, radius, mass, axis of the cylinder in the body frame)
LINKS = (("thigh", 0.45, 0.07, 7.0, np.array([0.0, 0.0, -1.0])),
         ("shank", 0.43, 0.05, 3.5, np.array([0.0, 0.0, -1.0])),
         ("foot", 0.22, 0.04, 1.0, np.array([1.0, 0.0, 0.0])))
PLATFORM = ("platform", 20.0, np.array([0.4, 0.4, 0.05]))  # name, mass, box half-sizes
HIP_HEIGHT = 1.0
HIPS = ("hinges", "ball")
#: joints in qpos order: platform slide (y), hip x, y, z hinges, knee, ankle
JOINTS = ("platform_y", "hip_x", "hip_y", "hip_z", "knee", "ankle")
#: the same with the ball hip (qpos: slide, hip quaternion w, x, y, z, knee, ankle)
BALL_JOINTS = ("platform_y", "hip", "knee", "ankle")
#: the link each degree of freedom (qvel entry, either hip) moves (index into LINKS; -1:
#: the platform)
JOINT_LINK = (-1, 0, 0, 0, 1, 2)


def cylinder_inertia(mass: float, length: float, radius: float, axis: np.ndarray) -> np.ndarray:
    """Principal moments of a solid cylinder (½mr² about its axis, m(3r² + h²)/12 across)."""
    across = mass * (3 * radius**2 + length**2) / 12.0
    diag = np.full(3, across)
    diag[int(np.argmax(np.abs(axis)))] = 0.5 * mass * radius**2
    return diag


def marker_offsets(length: float, radius: float, axis: np.ndarray) -> np.ndarray:
    """Three non-collinear markers on the cylinder surface, in the body frame (3, 3)."""
    a = axis / np.linalg.norm(axis)
    u = np.cross(a, [0.0, 1.0, 0.0] if abs(a[1]) < 0.9 else [1.0, 0.0, 0.0])
    u /= np.linalg.norm(u)
    v = np.cross(a, u)
    return np.stack([0.2 * length * a + radius * u,
                     0.5 * length * a + radius * v,
                     0.85 * length * a - radius * u])


def leg_mjcf(hip: str = "hinges") -> str:
    """MJCF of the platform and leg (contacts off, no damping, armature or limits); ``hip``
    "hinges" (three hinges x, y, z) or "ball" (one ball joint), both at the thigh origin."""
    if hip not in HIPS:
        raise ValueError(f"leg_mjcf: hip must be one of {HIPS}, got {hip!r}")
    thigh, shank, foot = LINKS
    hip_joints = ('<joint name="hip" type="ball"/>' if hip == "ball" else
                  "".join(f'<joint name="hip_{a}" type="hinge" axis="{ax}"/>'
                          for a, ax in (("x", "1 0 0"), ("y", "0 1 0"), ("z", "0 0 1"))))

    def inertial(link):
        name, length, radius, mass, axis = link
        com = 0.5 * length * axis
        d = cylinder_inertia(mass, length, radius, axis)
        return (f'<inertial pos="{com[0]} {com[1]} {com[2]}" mass="{mass}" '
                f'diaginertia="{d[0]} {d[1]} {d[2]}"/>')

    def sites(link):
        name, length, radius, _, axis = link
        return "".join(f'<site name="{name}_m{i}" pos="{p[0]} {p[1]} {p[2]}" size="0.005"/>'
                       for i, p in enumerate(marker_offsets(length, radius, axis)))

    half = PLATFORM[2]
    box = PLATFORM[1] / 3 * np.array([half[1]**2 + half[2]**2, half[0]**2 + half[2]**2,
                                      half[0]**2 + half[1]**2])
    plat_sites = "".join(f'<site name="platform_m{i}" pos="{x} {y} {z}" size="0.005"/>'
                         for i, (x, y, z) in enumerate([(0.3, 0.3, 0.05), (-0.3, 0.2, 0.05),
                                                        (0.1, -0.3, 0.05)]))
    return f"""<mujoco model="leg">
  <option timestep="0.001" gravity="0 0 -9.81"><flag contact="disable"/></option>
  <worldbody>
    <body name="platform" pos="0 0 {HIP_HEIGHT}">
      <joint name="platform_y" type="slide" axis="0 1 0"/>
      <inertial pos="0 0 0.05" mass="{PLATFORM[1]}"
        diaginertia="{box[0]} {box[1]} {box[2]}"/>
      {plat_sites}
      <body name="thigh">
        {hip_joints}
        {inertial(thigh)}{sites(thigh)}
        <body name="shank" pos="0 0 {-thigh[1]}">
          <joint name="knee" type="hinge" axis="0 1 0"/>
          {inertial(shank)}{sites(shank)}
          <body name="foot" pos="0 0 {-shank[1]}">
            <joint name="ankle" type="hinge" axis="0 1 0"/>
            {inertial(foot)}{sites(foot)}
          </body>
        </body>
      </body>
    </body>
  </worldbody>
</mujoco>"""


@dataclass(frozen=True)
class LegMotion:
    """Prescribed joint motion q(t) = c + Σ a sin(2π f t + φ) (per joint, two terms)."""

    offset: np.ndarray  # (6,)
    amplitude: np.ndarray  # (6, 2)
    frequency: np.ndarray  # (6, 2) Hz
    phase: np.ndarray  # (6, 2)

    @classmethod
    def default(cls, platform_amplitude: float = 0.03, platform_frequency: float = 1.0,
                seed: int = 0) -> "LegMotion":
        """A swing-like motion; the platform sways with the given amplitude (m)."""
        rng = np.random.default_rng(seed)
        offset = np.array([0.0, 0.1, -0.3, 0.0, 0.6, -0.2])
        amplitude = np.array([[platform_amplitude, 0.0], [0.25, 0.08], [0.5, 0.1],
                              [0.3, 0.05], [0.45, 0.1], [0.3, 0.08]])
        frequency = np.array([[platform_frequency, 0.0], [0.6, 1.7], [0.8, 1.9], [0.5, 1.3],
                              [0.8, 2.1], [1.0, 2.3]])
        phase = rng.uniform(0, 2 * np.pi, (6, 2))
        phase[0] = 0.0
        return cls(offset, amplitude, frequency, phase)

    def __call__(self, t: np.ndarray):
        """(q, qd, qdd), each (T, 6)."""
        w = 2 * np.pi * self.frequency
        arg = w[None] * t[:, None, None] + self.phase[None]
        q = self.offset + np.sum(self.amplitude * np.sin(arg), -1)
        qd = np.sum(self.amplitude * w * np.cos(arg), -1)
        qdd = -np.sum(self.amplitude * w**2 * np.sin(arg), -1)
        return q, qd, qdd

    def ball(self, t: np.ndarray):
        """The motion with a ball hip: (qpos (T, 7), qvel (T, 6), qacc (T, 6)), the hip's
        quaternion q = q_x(α) ⊗ q_y(β) ⊗ q_z(γ) of the three hinge angles (the same rotation
        as MuJoCo's three hinges: intrinsic x, y, z), ω = 2 vec(q̄ ⊗ q̇) and
        ω̇ = 2 vec(q̄ ⊗ q̈) (|q| = 1: vec(q̄̇ ⊗ q̇) = 0) from the product rule on
        q̇_e = ½θ̇ q_e ⊗ e, q̈_e = ½θ̈ q_e ⊗ e − ¼θ̇² q_e."""
        q, qd, qdd = self(t)
        quat, omega, omega_dot = _euler_quaternion(q[:, 1:4], qd[:, 1:4], qdd[:, 1:4])
        return (np.concatenate([q[:, :1], quat, q[:, 4:]], 1),
                np.concatenate([qd[:, :1], omega, qd[:, 4:]], 1),
                np.concatenate([qdd[:, :1], omega_dot, qdd[:, 4:]], 1))


def _qmul(a, b):
    """Hamilton product of (..., 4) quaternions (w, x, y, z)."""
    aw, av, bw, bv = a[..., :1], a[..., 1:], b[..., :1], b[..., 1:]
    return np.concatenate([aw * bw - np.sum(av * bv, -1, keepdims=True),
                           aw * bv + bw * av + np.cross(av, bv)], -1)


def _euler_quaternion(angle, rate, acc):
    """q = q_x ⊗ q_y ⊗ q_z of intrinsic angles (T, 3) with rates and accelerations (T, 3):
    (q (T, 4), body-frame ω (T, 3), ω̇ (T, 3)) (``LegMotion.ball``)."""
    factors = []
    for k in range(3):
        e = np.zeros(4)
        e[k + 1] = 1.0
        half = 0.5 * angle[:, k:k + 1]
        qe = np.cos(half) * np.eye(4)[0] + np.sin(half) * e
        d1 = 0.5 * rate[:, k:k + 1] * _qmul(qe, e)
        d2 = 0.5 * acc[:, k:k + 1] * _qmul(qe, e) - 0.25 * rate[:, k:k + 1] ** 2 * qe
        factors.append((qe, d1, d2))
    (x, x1, x2), (y, y1, y2), (z, z1, z2) = factors
    prod = lambda a, b, c: _qmul(_qmul(a, b), c)  # noqa: E731
    q = prod(x, y, z)
    qd = prod(x1, y, z) + prod(x, y1, z) + prod(x, y, z1)
    qdd = (prod(x2, y, z) + prod(x, y2, z) + prod(x, y, z2)
           + 2 * (prod(x1, y1, z) + prod(x1, y, z1) + prod(x, y1, z1)))
    conj = q * np.array([1.0, -1.0, -1.0, -1.0])
    return q, 2 * _qmul(conj, qd)[:, 1:], 2 * _qmul(conj, qdd)[:, 1:]


@dataclass(frozen=True)
class LegData:
    """Samples of the simulated leg. Bodies: 0 platform, 1 thigh, 2 shank, 3 foot."""

    hip: str  # "hinges" or "ball" (``leg_mjcf``)
    t: np.ndarray  # (T,)
    q: np.ndarray  # (T, nq) MuJoCo's qpos (nq 6 with hinges, 7 with the ball hip)
    v: np.ndarray  # (T, 6) qvel (the ball hip's: ω in the thigh frame)
    a: np.ndarray  # (T, 6) qacc
    markers: tuple[np.ndarray, ...]  # per body (T, 3, 3), noise-free
    joint_torque: np.ndarray  # (T, 6) qfrc_inverse
    joint_axis: np.ndarray  # (T, 6, 3) world axes of the DOFs (the ball's: the thigh axes)
    joint_anchor: np.ndarray  # (T, 4, 3) joint point of each body = its origin
    force: np.ndarray  # (T, 4, 3) force of the parent (world) on each body
    moment: np.ndarray  # (T, 4, 3) its moment about joint_anchor
    com: np.ndarray  # (T, 4, 3) world centres of mass
    com_acc: np.ndarray  # (T, 4, 3)
    mass: np.ndarray  # (4,)
    inertia: np.ndarray  # (4, 3, 3) principal (body-frame) inertia about the CoM
    com_local: np.ndarray  # (4, 3) CoM relative to the joint, body frame (= principal frame)
    marker_local: tuple[np.ndarray, ...]  # per body (3, 3): markers from the joint, body axes
    rotation: np.ndarray  # (T, 4, 4) body (principal-axes) orientations, quaternions wxyz
    gravity: np.ndarray  # (3,)


def simulate_leg(duration: float = 3.0, rate: float = 100.0,
                 motion: LegMotion | None = None, hip: str = "hinges") -> LegData:
    """Sample the prescribed motion at ``rate`` Hz and compute the exact ground truth; with
    ``hip="ball"`` the same motion (``LegMotion.ball``) on the ball-jointed leg. Every DOF's
    torque is axis · moment of its link (``joint_axis``; the ball's three: the thigh-frame
    components of the moment about the hip)."""
    import mujoco

    motion = LegMotion.default() if motion is None else motion
    m = mujoco.MjModel.from_xml_string(leg_mjcf(hip))
    d = mujoco.MjData(m)
    t = np.arange(int(round(duration * rate)) + 1) / rate
    q, qd, qdd = motion.ball(t) if hip == "ball" else motion(t)
    bodies = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, n)
              for n in ("platform",) + tuple(link[0] for link in LINKS)]
    site_ids = [[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, f"{n}_m{i}") for i in range(3)]
                for n in ("platform",) + tuple(link[0] for link in LINKS)]
    jnt = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, n)
           for n in (BALL_JOINTS if hip == "ball" else JOINTS)]
    T = len(t)
    out = {k: [] for k in ("markers", "tau", "axis", "anchor", "force", "moment", "com", "acc",
                           "quat")}
    for k in range(T):
        d.qpos[:], d.qvel[:], d.qacc[:] = q[k], qd[k], qdd[k]
        mujoco.mj_inverse(m, d)
        mujoco.mj_rnePostConstraint(m, d)
        out["markers"].append(np.stack([d.site_xpos[ids] for ids in site_ids]))
        out["tau"].append(d.qfrc_inverse.copy())
        axis = d.xaxis[jnt].copy()
        if hip == "ball":  # the ball's DOFs: the thigh's axes (columns of its xmat)
            axis = np.concatenate([axis[:1], d.xmat[bodies[1]].reshape(3, 3).T, axis[2:]])
        out["axis"].append(axis)
        anchor = d.xpos[bodies].copy()  # every joint sits at its body's origin
        ref = d.subtree_com[m.body_rootid[bodies]]
        torque, force = d.cfrc_int[bodies, :3], d.cfrc_int[bodies, 3:]
        out["anchor"].append(anchor)
        out["force"].append(force)
        out["moment"].append(torque + np.cross(ref - anchor, force))
        out["com"].append(d.xipos[bodies].copy())
        out["acc"].append(np.stack([_com_acceleration(m, d, b) for b in bodies]))
        out["quat"].append(d.xquat[bodies].copy())
    mass = m.body_mass[bodies].copy()
    inertia = np.stack([np.diag(m.body_inertia[b]) for b in bodies])
    com_local = m.body_ipos[bodies].copy()
    locals_ = tuple(m.site_pos[ids].copy() for ids in site_ids)
    stack = {k: np.stack(v) for k, v in out.items()}
    return LegData(hip=hip, t=t, q=q, v=qd, a=qdd,
                   markers=tuple(stack["markers"][:, i] for i in range(4)),
                   joint_torque=stack["tau"], joint_axis=stack["axis"],
                   joint_anchor=stack["anchor"], force=stack["force"], moment=stack["moment"],
                   com=stack["com"], com_acc=stack["acc"], mass=mass, inertia=inertia,
                   com_local=com_local, marker_local=locals_, rotation=stack["quat"],
                   gravity=m.opt.gravity.copy())


def _com_acceleration(m, d, body: int) -> np.ndarray:
    """Classical CoM acceleration ÿ (MuJoCo's object acceleration is ÿ − g)."""
    import mujoco

    acc = np.zeros(6)
    mujoco.mj_objectAcceleration(m, d, mujoco.mjtObj.mjOBJ_BODY, body, acc, 0)
    return acc[3:] + m.opt.gravity


def add_marker_noise(markers, sigma: float, seed: int = 0):
    """Markers with i.i.d. Gaussian noise of standard deviation ``sigma`` (m) per coordinate."""
    rng = np.random.default_rng(seed)
    return tuple(mk + sigma * rng.standard_normal(mk.shape) for mk in markers)


def leg_marker_chain(data: LegData):
    """The ``MarkerChain`` of the simulated leg, from its reference pose q = 0 (all body
    frames aligned with the world, principal axes = body axes): what a static calibration
    trial and the link geometry provide (assumptions 5–6 of §3)."""
    nb = len(data.marker_local)
    return MarkerChain(marker_offsets=tuple(np.asarray(m) for m in data.marker_local),
                       principal=Rotor.identity((nb,)), com_local=np.asarray(data.com_local),
                       mass=np.asarray(data.mass), inertia=np.asarray(data.inertia))


def recovery_errors(data: LegData, result, trim: int = 5, times=None) -> dict[str, float]:
    """Relative RMS errors of a marker-based recovery (``MarkerInverseDynamics``) against
    the simulation over the interior samples ``trim:-trim`` (or those with t in the closed
    interval ``times``): ``force``/``moment`` of the chain's joints, ``torque`` of the five
    hip, knee and ankle DOFs (axis · recovered joint moment; for the ball hip its
    thigh-frame components), ``external`` the force on the whole system (the world on the
    platform), ``com_acc`` the bodies' CoM accelerations."""
    if times is None:
        s = slice(trim, -trim)
    else:
        s = (data.t >= times[0]) & (data.t <= times[1])

    def rel(est, ref):  # time on axis 0
        est, ref = np.asarray(est)[s], np.asarray(ref)[s]
        return float(np.sqrt(np.mean((est - ref) ** 2) / np.mean(ref**2)))

    moments = np.swapaxes(np.asarray(result.moments), 0, 1)  # (T, links, 3)
    tau = np.stack([np.sum(data.joint_axis[:, j] * moments[:, JOINT_LINK[j]], -1)
                    for j in range(1, len(JOINT_LINK))], -1)
    return dict(force=rel(np.swapaxes(np.asarray(result.forces), 0, 1), data.force[:, 1:]),
                moment=rel(moments, data.moment[:, 1:]),
                torque=rel(tau, data.joint_torque[:, 1:]),
                external=rel(result.external_force, data.force[:, 0]),
                com_acc=rel(np.stack([np.asarray(link.com_acc) for link in result.links], 1),
                            data.com_acc))


def leg_recovery(data: LegData, method: str = "savgol", window_length: int = 9,
                 polyorder: int = 3):
    """markers ↦ ``MarkerInverseDynamics`` for the simulated leg (its sampling interval,
    marker chain and gravity); jitted once per (marker shapes, method, window, polyorder),
    the sampling interval is traced."""
    dt = float(data.t[1] - data.t[0])
    chain = leg_marker_chain(data)
    gravity = np.asarray(data.gravity)
    return lambda markers: _recover(tuple(markers), dt, chain, gravity, method, window_length,
                                    polyorder)


@functools.partial(jax.jit, static_argnames=("method", "window_length", "polyorder"))
def _recover(markers, dt, chain, gravity, method, window_length, polyorder):
    return inverse_dynamics_from_markers(markers, dt, chain, gravity, method, window_length,
                                         polyorder)
