"""The ground-truth harness: fair MuJoCo/MJX models, batched rollouts, comparisons, errors."""

import dataclasses

import jax
import jax.numpy as jnp
import mujoco
import numpy as np
import pytest

from lietorch_cartan import groundtruth as G
from lietorch_cartan.groundtruth import peers
from lietorch_cartan.groundtruth.compare import QUANTITIES
from lietorch_cartan.dynamics.rollout import rollout
from lietorch_cartan.models import spatial_chain, to_mjcf

# An MJCF with every non-rigid-body term the harness must switch off: damping, armature,
# friction loss, springs, limits, gravity compensation, a position servo, fluid forces.
NOISY_MJCF = """
<mujoco>
  <option density="1.2" viscosity="0.1"/>
  <worldbody>
    <body name="a" pos="0 0 0.5">
      <joint name="ja" type="hinge" axis="0 1 0" damping="0.7" armature="0.05"
             frictionloss="0.2" stiffness="3" range="-0.1 0.1" limited="true"/>
      <inertial pos="0.1 0 0" mass="1.3" diaginertia="0.01 0.02 0.03"/>
      <body name="b" pos="0.3 0 0" gravcomp="0.5">
        <joint name="jb" type="slide" axis="1 0 0" damping="0.2"/>
        <inertial pos="0.05 0.01 0" mass="0.7" diaginertia="0.004 0.005 0.006"/>
        <body name="c" pos="0.2 0 0" quat="0.9238795 0 0.3826834 0">
          <joint name="jc" type="hinge" axis="1 0 0"/>
          <inertial pos="0 0.05 0.02" mass="0.4" fullinertia="0.003 0.002 0.004 0.0002 0 0.0001"/>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator><position name="servo" joint="ja" kp="50"/></actuator>
</mujoco>
"""


def _mjcf(body_extra="", top_extra="", joint='<joint name="j" type="hinge" axis="0 1 0"/>'):
    return f"""<mujoco><worldbody>
      <body name="a" pos="0 0 1">{joint}
        <inertial pos="0.1 0 0" mass="1" diaginertia="0.01 0.01 0.01"/>{body_extra}
        <body name="b" pos="0.3 0 0"><joint name="j2" type="hinge" axis="0 1 0"/>
          <inertial pos="0.1 0 0" mass="1" diaginertia="0.01 0.01 0.01"/>
          <site name="s2"/>
        </body>
        <site name="s1"/>
      </body></worldbody>{top_extra}</mujoco>"""


def _random_states(gt, n, seed=0):
    rng = np.random.default_rng(seed)
    return tuple(rng.normal(size=(n, gt.nv)) for _ in range(4))


def _mujoco(gt, q, qd, tau, qdd):
    """MuJoCo C's (qacc, M, inverse) at the states, in toolkit_dynamics' order."""
    out = G.mujoco_dynamics(gt.model, gt.mj_model, q=q, qd=qd, qdd=qdd, tau=tau)
    return out["forward_dynamics"], out["mass_matrix"], out["rnea"]


def _dynamics_agree(gt, n=20, tol=1e-12):
    states = _random_states(gt, n)
    for a, b in zip(G.toolkit_dynamics(gt, *states), _mujoco(gt, *states)):
        a, b = np.asarray(a), np.asarray(b)
        assert np.max(np.abs(a - b)) <= tol * max(1.0, np.max(np.abs(b)))


def test_fair_options_and_switched_off_terms():
    gt = G.ground_truth(NOISY_MJCF, dt=1e-3, integrator="rk4", gravity=(0.0, -1.0, -9.0))
    m = gt.mj_model
    assert m.opt.timestep == 1e-3 and m.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4
    np.testing.assert_array_equal(m.opt.gravity, [0.0, -1.0, -9.0])
    bits = mujoco.mjtDisableBit
    for flag in ("mjDSBL_CONTACT", "mjDSBL_CONSTRAINT", "mjDSBL_LIMIT", "mjDSBL_ACTUATION",
                 "mjDSBL_SPRING", "mjDSBL_DAMPER"):
        assert m.opt.disableflags & int(getattr(bits, flag)), flag
    text = " ".join(gt.switched_off)
    for what in ("damping", "armature", "friction loss", "springs", "limits", "gravity "
                 "compensation", "actuator", "fluid"):
        assert what in text, what
    # with all of it off MuJoCo computes the toolkit's rigid-body dynamics ...
    _dynamics_agree(gt)
    # ... which the untouched model does not (armature, damping, servo, springs, fluid)
    raw = dataclasses.replace(gt, mj_model=mujoco.MjModel.from_xml_string(NOISY_MJCF))
    states = _random_states(gt, 5)
    qacc_raw = _mujoco(raw, *states)[0]
    assert np.max(np.abs(qacc_raw - np.asarray(G.toolkit_dynamics(gt, *states)[0]))) > 1e-2


@pytest.mark.parametrize("kind", ["toolkit", "mjcf_string", "mjmodel", "urdf_name", "craig"])
def test_sources(kind):
    """Every kind of source gives a pair of models with the same dynamics."""
    chain = spatial_chain(3)
    source = {"toolkit": chain, "mjcf_string": to_mjcf(chain),
              "mjmodel": mujoco.MjModel.from_xml_string(to_mjcf(chain)),
              "urdf_name": "ur5", "craig": "planar_2link"}[kind]
    gt = G.ground_truth(source, gravity=(0.0, -9.81, 0.0))
    assert gt.nv == gt.mj_model.nv
    _dynamics_agree(gt)


def test_mimic_joints_are_named():
    gt = G.ground_truth("panda")
    assert gt.nv == 9 and any("panda_finger_joint2" in s and "mimic" in s
                              for s in gt.switched_off)
    _dynamics_agree(gt, n=10)


@pytest.mark.parametrize("xml, match", [
    (_mjcf(top_extra='<tendon><fixed name="tnd"><joint joint="j" coef="1"/></fixed></tendon>'),
     "tendon 'tnd'"),
    (_mjcf(top_extra='<equality><connect name="eqc" body1="a" body2="b" anchor="0 0 0"/>'
                     '</equality>'), "equality constraint 'eqc'"),
    (_mjcf(top_extra='<equality><joint name="eqj" joint1="j" joint2="j2"/></equality>'),
     "equality constraint 'eqj'"),
    (_mjcf(top_extra='<actuator><general name="act" joint="j" dyntype="filter" '
                     'dynprm="0.1"/></actuator>'), "actuator 'act' has activation dynamics"),
    (_mjcf(joint='<joint name="bj" type="ball"/>'), "joint 'bj' is a mjJNT_BALL"),
    (_mjcf(body_extra='<geom name="g1" type="sphere" size="0.05" pos="0 0 -0.5"/>',
           top_extra='<worldbody><geom name="floor" type="plane" size="1 1 0.1"/></worldbody>'),
     "geoms 'floor' and 'g1' can collide"),
    (_mjcf(body_extra='<geom name="g1" type="sphere" size="0.05" contype="0" conaffinity="0"/>',
           top_extra='<worldbody><geom name="floor" type="plane" size="1 1 0.1" contype="0" '
                     'conaffinity="0"/></worldbody><contact><pair name="pr" geom1="g1" '
                     'geom2="floor"/></contact>'), "contact pair 'pr'"),
])
def test_unrepresentable_elements_raise(xml, match):
    with pytest.raises(ValueError, match=match):
        G.ground_truth(xml)


def test_contacts_can_be_disabled_explicitly():
    xml = _mjcf(body_extra='<geom name="g1" type="sphere" size="0.05" pos="0 0 -0.5"/>',
                top_extra='<worldbody><geom name="floor" type="plane" size="1 1 0.1"/>'
                          '</worldbody>')
    gt = G.ground_truth(xml, contacts="disable")
    assert "contacts" in gt.switched_off
    # a parent–child pair and geoms without collision bits do not count as contacts
    xml = _mjcf(body_extra='<geom name="g1" type="sphere" size="0.05"/>'
                           '<body name="c" pos="0.1 0 0"><geom name="g2" type="sphere" '
                           'size="0.05"/></body>')
    G.check_representable(mujoco.MjModel.from_xml_string(xml))


def test_bad_arguments_raise():
    with pytest.raises(ValueError, match="integrator"):
        G.ground_truth("double_pendulum", integrator="implicit")
    with pytest.raises(ValueError, match="neither a file"):
        G.ground_truth("no_such_robot")
    with pytest.raises(ValueError, match="neither <robot>"):
        G.ground_truth("<sdf/>")
    with pytest.raises(TypeError, match="source must be"):
        G.ground_truth(3.0)
    gt = G.ground_truth("double_pendulum")
    with pytest.raises(ValueError, match="tau must have shape"):
        G.mujoco_rollouts(gt, np.zeros((2, 2)), np.zeros((2, 2)), np.zeros((2, 5, 3)))
    with pytest.raises(ValueError, match="MJX dtype"):
        G.mjx_precision("float16")


def test_mjx_float32_mode_is_ieee_float32():
    """MJX's float32 mode runs its products at full precision (a float32 dot on a GPU is
    TF32 otherwise: 4 of 1024 Panda rollouts non-finite on an H100, none at "highest")."""
    before = jax.config.jax_default_matmul_precision
    with G.mjx_precision("float32"):
        assert not jax.config.jax_enable_x64
        assert jax.config.jax_default_matmul_precision == "highest"
    assert jax.config.jax_default_matmul_precision == before and jax.config.jax_enable_x64


@pytest.mark.parametrize("robot, integrator", [("double_pendulum", "semi_implicit_euler"),
                                               ("planar_2link", "rk4")])
def test_batched_rollouts_match_mujoco(robot, integrator):
    """One call per side for a batch; float64 toolkit vs mj_step ≤ 1e-10 over 300 steps."""
    gt = G.ground_truth(robot, dt=1e-3, integrator=integrator,
                        gravity=(0.0, -9.81, 0.0) if robot == "planar_2link" else (0, 0, -9.81))
    q0, qd0, tau = G.random_inputs(gt, 16, 300, seed=5)
    q_mj, qd_mj = G.mujoco_rollouts(gt, q0, qd0, tau, nthread=2)
    q, qd = (np.asarray(x) for x in G.toolkit_rollouts(gt, q0, qd0, tau))
    assert q.shape == q_mj.shape == (16, 301, gt.nv)
    assert np.max(np.abs(q - q_mj)) <= 1e-10
    assert np.max(np.abs(qd - qd_mj)) <= 1e-9
    assert np.max(np.abs(q_mj[:, -1] - q0)) > 1e-2  # they move
    # MuJoCo's batch is the loop of mj_step it claims to be
    m, d = gt.mj_model, mujoco.MjData(gt.mj_model)
    d.qpos[gt.dof_index], d.qvel[gt.dof_index] = q0[3], qd0[3]
    for k in range(300):
        d.qfrc_applied[gt.dof_index] = tau[3, k]
        mujoco.mj_step(m, d)
    np.testing.assert_array_equal(d.qpos[gt.dof_index], q_mj[3, -1])


@pytest.fixture(scope="module")
def comparison():
    gt = G.ground_truth("double_pendulum", dt=1e-3, integrator="semi_implicit_euler")
    q0, qd0, tau = G.random_inputs(gt, 4, 100, seed=6)
    return gt, G.compare(gt, q0, qd0, tau, dynamics_every=25)


@pytest.mark.slow
def test_compare_mjx_float64_and_float32(comparison, tmp_path):
    """MJX float64 agrees with MuJoCo C to rounding; MJX float32 differs by float32
    rounding: as much as the toolkit in float32, both far above float64's gap."""
    gt, r = comparison
    fin, dyn = r["final"], r["dynamics"]
    eps32 = float(np.finfo(np.float32).eps)
    for sim in ("toolkit_float64", "toolkit_fast_float64", "mjx_float64", "mujoco_c_ulp"):
        assert fin[sim]["q_max"] <= 1e-12, (sim, fin[sim])
    for sim in ("toolkit_float64", "toolkit_fast_float64", "mjx_float64"):
        for name in QUANTITIES:
            assert dyn[name][sim]["rel"] <= 1e-12, (sim, name, dyn[name][sim])
    q32, t32 = fin["mjx_float32"]["q_max"], fin["toolkit_float32"]["q_max"]
    assert eps32 <= q32 <= 1e4 * eps32 and eps32 <= t32 <= 1e4 * eps32, (q32, t32)
    assert 0.1 <= q32 / t32 <= 10.0, (q32, t32)
    f32 = fin["toolkit_fast_float32"]["q_max"]
    assert eps32 <= f32 <= 1e4 * eps32 and 0.1 <= f32 / t32 <= 10.0, (f32, t32)
    assert dyn["qacc"]["mjx_float32"]["rel"] <= 1e3 * eps32
    assert len(r["q_err"]["mjx_float64"]) == 101
    assert set(r["times"]) == set(G.SIMULATORS)
    table = G.summary_table([r])
    assert "mjx_float32" in table and table.count("\n") == 2 + len(G.SIMULATORS)
    G.plot_errors([r], tmp_path / "err.png")
    assert (tmp_path / "err.png").stat().st_size > 1000


@pytest.mark.slow
def test_mjx_derivatives_match_toolkit(comparison):
    """Directional derivatives of the final state w.r.t. q0 and τ through MJX (float64)
    equal the toolkit's (both exact derivatives of the same discrete map)."""
    gt, _ = comparison
    q0, qd0, tau = (x[0] for x in G.random_inputs(gt, 1, 30, seed=7))
    rng = np.random.default_rng(8)
    dq, dtau = rng.normal(size=q0.shape), rng.normal(size=tau.shape)
    idx = np.asarray(gt.dof_index)
    mx = G.put_mjx_model(gt)

    def f_mjx(q, t):
        q_traj, qd_traj = G.mjx_trajectory(mx, idx, q, jnp.asarray(qd0), t)
        return jnp.concatenate([q_traj[-1], qd_traj[-1]])

    def f_tk(q, t):
        q_traj, qd_traj = rollout(gt.model, q, qd0, t, gt.dt, gt.integrator, gt.gravity)
        return jnp.concatenate([q_traj[-1], qd_traj[-1]])

    _, d_mjx = jax.jvp(f_mjx, (q0, tau), (dq, dtau))
    _, d_tk = jax.jvp(f_tk, (q0, tau), (dq, dtau))
    np.testing.assert_allclose(np.asarray(d_mjx), np.asarray(d_tk), rtol=1e-10,
                               atol=1e-12 * np.max(np.abs(d_tk)))



@pytest.mark.slow
def test_compare_reports_nonfinite_samples_instead_of_folding_them_in(monkeypatch):
    """A simulator that returns NaN for one sample: the comparison names the sample, its
    first bad step and initial state, and computes the errors over the others."""
    gt = G.ground_truth("double_pendulum", dt=1e-3, integrator="semi_implicit_euler")
    q0, qd0, tau = G.random_inputs(gt, 3, 20, seed=7)
    honest = G.peers.toolkit_rollouts

    def broken(gt, q0, qd0, tau, dtype=None, impl="reference"):
        q, qd = (np.array(x) for x in honest(gt, q0, qd0, tau, dtype, impl))
        q[1, 7:] = np.nan
        return q, qd

    monkeypatch.setattr(G.peers, "toolkit_rollouts", broken)
    r = G.compare(gt, q0, qd0, tau, simulators=("toolkit_float64",), dynamics_every=0)
    bad = r["nonfinite"]["toolkit_float64"]
    assert bad["count"] == 1 and bad["samples"] == [1]
    assert bad["first"][0]["step"] == 7 and np.allclose(bad["first"][0]["q0"], q0[1])
    assert "mujoco_c" not in r["nonfinite"]
    assert np.isfinite(r["final"]["toolkit_float64"]["q_max"])
    assert r["final"]["toolkit_float64"]["q_max"] <= 1e-12  # the other two samples
    assert "**1** (first: sample 1 at step 7)" in G.summary_table([r])


@pytest.mark.parametrize("robot, frame", [("kinova", "j2s6s200_end_effector"),
                                          ("solo12", "FR_FOOT")])
def test_pinocchio_state_round_trip(robot, frame):
    """`pinocchio_state` / `state_from_pinocchio` on continuous joints (Kinova: cos, sin) and
    a free flyer (Solo-12: quaternion x, y, z, w): Pinocchio's kinematics of the converted
    state puts the frame where ours does, and the inverse recovers x."""
    import pinocchio as pin

    from lietorch_cartan.kinematics import frame_pose
    from lietorch_cartan.models import configuration, robots

    floating = robot == "solo12"
    model = robots.load_example_robot(robot, floating_base=floating)
    urdf = str(robots.example_robot_urdf(robot))
    pm = (pin.buildModelFromUrdf(urdf, pin.JointModelFreeFlyer()) if floating
          else pin.buildModelFromUrdf(urdf))
    q = np.asarray(configuration.random_configuration(model, jax.random.PRNGKey(0)))
    x = np.concatenate([q, np.random.default_rng(0).normal(size=model.nv)])
    xp = G.pinocchio_state(model, pm, x)
    assert xp.shape == (pm.nq + pm.nv,)
    assert np.max(np.abs(G.state_from_pinocchio(model, pm, xp) - x)) < 1e-14
    data = pm.createData()
    pin.framesForwardKinematics(pm, data, xp[:pm.nq])
    ref = data.oMf[pm.getFrameId(frame)]
    ours = frame_pose(model, q, frame)
    assert np.max(np.abs(np.asarray(ours.translation) - ref.translation)) < 1e-12
    assert np.max(np.abs(np.asarray(ours.rotation.as_matrix()) - ref.rotation)) < 1e-12
    with pytest.raises(ValueError, match="x must have shape"):
        G.pinocchio_state(model, pm, x[:-1])


def test_mujoco_rollouts_with_ulp_noise():
    """``ulp_noise_seed``: every state after step k moved by exactly one ulp from the
    noiseless step of the noisy state k−1 (so the noise is one ulp a step, not a drift),
    reproducible by seed, and the first step is the noiseless one plus one ulp."""
    gt = G.ground_truth("double_pendulum", dt=1e-3, integrator="semi_implicit_euler")
    q0, qd0, tau = G.random_inputs(gt, 3, 20, seed=2)
    q, qd = peers.mujoco_rollouts(gt, q0, qd0, tau)
    qn, qdn = peers.mujoco_rollouts(gt, q0, qd0, tau, ulp_noise_seed=5)
    again = peers.mujoco_rollouts(gt, q0, qd0, tau, ulp_noise_seed=5)
    assert np.array_equal(qn, again[0]) and np.array_equal(qdn, again[1])
    assert np.array_equal(qn[:, 0], q[:, 0])
    for k in range(1, 21):  # one noiseless step from the noisy state k−1, then one ulp
        step = peers.mujoco_rollouts(gt, qn[:, k - 1], qdn[:, k - 1], tau[:, k - 1:k])
        for got, clean in ((qn[:, k], step[0][:, 1]), (qdn[:, k], step[1][:, 1])):
            ulps = np.abs(got - clean) / np.spacing(np.maximum(np.abs(got), np.abs(clean)))
            assert np.all((ulps > 0) & (ulps <= 1.0 + 1e-12)), (k, ulps)
