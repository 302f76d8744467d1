"""Free (floating-base) and spherical joints: dynamics, derivatives and centroidal quantities
against Pinocchio's JointModelFreeFlyer / JointModelSpherical, the configuration manifold
against pinocchio.integrate / difference and closed forms, kernels against the reference,
and unforced rollouts against the conservation laws."""

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

from lietorch_cartan import dynamics
from lietorch_cartan.models import Model, ModelError, Topology, virtual_chain
from lietorch_cartan.models import configuration as C

pin = pytest.importorskip("pinocchio")

RTOL = 1e-9


def _tree(chains, parents, multi_dof, mass, inertia, com, translation, rotation=None):
    rows = [r for chain in chains for r in chain]
    nb = len(rows)
    top = Topology(parents=tuple(parents), joint_types=tuple(r[0] for r in rows),
                   axes=tuple(r[1] for r in rows), joint_names=tuple(r[2] for r in rows),
                   body_names=tuple(r[3] for r in rows), multi_dof=multi_dof)
    rot = np.tile([1.0, 0.0, 0.0, 0.0], (nb, 1)) if rotation is None else rotation
    return Model(top, rot, translation, mass, com, inertia)


def _unit(x):
    x = np.asarray(x, float)
    return x / np.linalg.norm(x)


def _pin_inertia(model, b):
    return pin.Inertia(float(model.mass[b]), np.asarray(model.com[b]), np.asarray(model.inertia[b]))


def _pin_placement(model, b):
    w, x, y, z = np.asarray(model.joint_rotation[b])
    return pin.SE3(pin.Quaternion(w, x, y, z).matrix(), np.asarray(model.joint_translation[b]))


@pytest.fixture(scope="module")
def ball_robot():
    """A floating base, a ball-jointed limb with a tilted hinge, and a second ball joint
    on the base; placements off the identity; its Pinocchio twin."""
    chains = [virtual_chain("free", "root", "base"), virtual_chain("spherical", "shoulder", "arm"),
              [("revolute", (0.0, 0.6, 0.8), "elbow", "forearm")],
              virtual_chain("spherical", "hip", "leg")]
    parents = [-1, 0, 1, 2, 3, 4, 5, 6, 7, 8, 5, 10, 11]
    nb = len(parents)
    mass, inertia = np.zeros(nb), np.zeros((nb, 3, 3))
    com, trans = np.zeros((nb, 3)), np.zeros((nb, 3))
    rot = np.tile([1.0, 0.0, 0.0, 0.0], (nb, 1))
    for b, m, d, c in ((5, 2.0, (0.1, 0.2, 0.25), (0.05, 0.0, 0.02)),
                       (8, 1.0, (0.05, 0.06, 0.07), (0.1, 0.02, 0.0)),
                       (9, 0.5, (0.01, 0.02, 0.025), (0.05, 0.05, 0.0)),
                       (12, 0.7, (0.02, 0.03, 0.04), (0.0, -0.03, -0.1))):
        mass[b], inertia[b], com[b] = m, np.diag(d), c
    trans[0], rot[0] = (0.1, -0.2, 0.3), _unit([0.8, 0.2, -0.1, 0.3])
    trans[6], rot[6] = (0.3, 0.1, 0.0), _unit([0.9, 0.1, 0.3, 0.2])
    trans[9] = (0.2, 0.0, 0.1)
    trans[10], rot[10] = (-0.2, 0.0, -0.1), _unit([0.7, -0.3, 0.1, 0.4])
    model = _tree(chains, parents, (("free", 0, "root"), ("spherical", 6, "shoulder"),
                                    ("spherical", 10, "hip")), mass, inertia, com, trans, rot)
    pm = pin.Model()
    root = pm.addJoint(0, pin.JointModelFreeFlyer(), _pin_placement(model, 0), "root")
    pm.appendBodyToJoint(root, _pin_inertia(model, 5), pin.SE3.Identity())
    shoulder = pm.addJoint(root, pin.JointModelSpherical(), _pin_placement(model, 6), "shoulder")
    pm.appendBodyToJoint(shoulder, _pin_inertia(model, 8), pin.SE3.Identity())
    elbow = pm.addJoint(shoulder, pin.JointModelRevoluteUnaligned(np.array([0.0, 0.6, 0.8])),
                        _pin_placement(model, 9), "elbow")
    pm.appendBodyToJoint(elbow, _pin_inertia(model, 9), pin.SE3.Identity())
    hip = pm.addJoint(root, pin.JointModelSpherical(), _pin_placement(model, 10), "hip")
    pm.appendBodyToJoint(hip, _pin_inertia(model, 12), pin.SE3.Identity())
    return model, pm


@pytest.fixture(scope="module")
def floating_robot():
    """A free root with a hinge and a slide (what the kernels support)."""
    chains = [virtual_chain("free", "root", "base"),
              [("revolute", (0.0, 0.6, 0.8), "hinge", "tip"), ("prismatic", (1.0, 0.0, 0.0),
                                                              "slide", "slider")]]
    nb = 8
    mass = np.zeros(nb)
    mass[5:] = (2.0, 0.5, 0.3)
    inertia = np.zeros((nb, 3, 3))
    inertia[5], inertia[6], inertia[7] = (np.diag(d) for d in (
        (0.1, 0.2, 0.25), (0.01, 0.02, 0.025), (0.01, 0.01, 0.01)))
    com, trans = np.zeros((nb, 3)), np.zeros((nb, 3))
    com[5], com[6], com[7] = (0.05, 0.0, 0.02), (0.05, 0.05, 0.0), (0.0, 0.0, 0.1)
    trans[0], trans[6], trans[7] = (0.1, 0.2, 0.3), (0.2, 0.0, 0.1), (-0.1, 0.2, 0.0)
    rot = np.tile([1.0, 0.0, 0.0, 0.0], (nb, 1))
    rot[0] = _unit([0.8, 0.2, -0.1, 0.3])
    return _tree(chains, (-1, 0, 1, 2, 3, 4, 5, 5), (("free", 0, "root"),), mass, inertia, com,
                 trans, rot)


def _states(model, n, seed):
    rng = np.random.default_rng(seed)
    q = np.stack([np.asarray(C.random_configuration(model, jax.random.PRNGKey(seed + k)))
                  for k in range(n)])
    return q, rng.normal(size=(n, model.nv)), rng.normal(size=(n, model.nv)), rng.normal(
        size=(n, model.nv))


def _close(a, b, rtol=RTOL):
    a, b = np.asarray(a), np.asarray(b)
    scale = max(1.0, float(np.max(np.abs(b))))
    assert np.max(np.abs(a - b)) <= rtol * scale, np.max(np.abs(a - b)) / scale


def test_layout_and_conventions(ball_robot):
    model, pm = ball_robot
    assert (model.nq, model.nv) == (pm.nq, pm.nv) == (16, 13)
    assert [u[:2] for u in model.topology.joint_units] == [
        ("root", "free"), ("shoulder", "spherical"), ("elbow", "revolute"), ("hip", "spherical")]
    q = C.random_configuration(model, jax.random.PRNGKey(0))
    assert pin.isNormalized(pm, np.asarray(C.to_pinocchio(model, q)))
    np.testing.assert_array_equal(C.from_pinocchio(model, C.to_pinocchio(model, q)), q)


@pytest.mark.parametrize("impl", ["reference", "native"])
def test_dynamics_match_pinocchio(ball_robot, impl):
    """The reference (so3 and su2; ABA and CRBA) and the native kernels (each ball joint's
    placement a kernel input) against Pinocchio's free flyer and spherical joints."""
    model, pm = ball_robot
    data = pm.createData()
    q, v, a, tau = _states(model, 3, 1)
    got = {"rnea": dynamics.rnea(model, q, v, a, impl=impl),
           "M": dynamics.mass_matrix(model, q, impl=impl),
           "fd": dynamics.forward_dynamics(model, q, v, tau, impl=impl),
           "g": dynamics.gravity_torques(model, q, impl=impl),
           "rd": dynamics.rnea_derivatives(model, q, v, a, impl=impl),
           "fdd": dynamics.forward_dynamics_derivatives(model, q, v, tau, impl=impl)}
    if impl == "reference":
        extra = {"rnea": dynamics.rnea(model, q, v, a, representation="su2", impl=impl),
                 "fd": dynamics.forward_dynamics(model, q, v, tau, method="crba", impl=impl)}
    for k, (x, v_k, a_k, tau_k) in enumerate(zip(q, v, a, tau)):
        pq = np.asarray(C.to_pinocchio(model, x))
        tau_ref = pin.rnea(pm, data, pq, v_k, a_k)
        M = pin.crba(pm, data, pq)
        acc = pin.aba(pm, data, pq, v_k, tau_k)
        _close(got["rnea"][k], tau_ref)
        _close(got["M"][k], np.triu(M) + np.triu(M, 1).T)
        _close(got["fd"][k], acc)
        if impl == "reference":
            _close(extra["rnea"][k], tau_ref)
            _close(extra["fd"][k], acc)
        _close(got["g"][k], pin.computeGeneralizedGravity(pm, data, pq))
        pin.computeRNEADerivatives(pm, data, pq, v_k, a_k)
        _close(got["rd"][0][k], data.dtau_dq)
        _close(got["rd"][1][k], data.dtau_dv)
        _close(got["rd"][2][k], np.triu(M) + np.triu(M, 1).T)
        pin.computeABADerivatives(pm, data, pq, v_k, tau_k)
        _close(got["fdd"][0][k], data.ddq_dq)
        _close(got["fdd"][1][k], data.ddq_dv)
        _close(got["fdd"][2][k], data.Minv)


def test_centroidal_match_pinocchio(ball_robot):
    model, pm = ball_robot
    data = pm.createData()
    for q, v, _, _ in zip(*_states(model, 3, 2)):
        pq = np.asarray(C.to_pinocchio(model, q))
        _close(dynamics.center_of_mass(model, q), pin.centerOfMass(pm, data, pq))
        _close(dynamics.center_of_mass_jacobian(model, q), pin.jacobianCenterOfMass(pm, data, pq))
        Ag = pin.ccrba(pm, data, pq, v)
        _close(dynamics.centroidal_momentum_matrix(model, q), Ag)
        _close(dynamics.centroidal_momentum(model, q, v), data.hg.vector)
        _close(dynamics.centroidal_momentum_matrix_rate(model, q, v), pin.dccrba(pm, data, pq, v))


def test_kernels_take_a_free_root(floating_robot):
    """Values, (q, v) derivatives in tangent coordinates and grad through the kernels equal
    the reference (itself equal to Pinocchio above), with gravity rotated into the base."""
    model = floating_robot
    q, v, a, tau = (jnp.asarray(x) for x in _states(model, 4, 3))
    ref = {"rnea": dynamics.rnea(model, q, v, a, impl="reference"),
           "fd": dynamics.forward_dynamics(model, q, v, tau, impl="reference"),
           "M": dynamics.mass_matrix(model, q, impl="reference"),
           "rd": dynamics.rnea_derivatives(model, q, v, a, impl="reference"),
           "fdd": dynamics.forward_dynamics_derivatives(model, q, v, tau, impl="reference")}
    for impl in ("native", "xla"):
        _close(dynamics.rnea(model, q, v, a, impl=impl), ref["rnea"])
        _close(dynamics.forward_dynamics(model, q, v, tau, impl=impl), ref["fd"])
    # the derivative programs are the same trace on every backend (xla's: test_dynamics_impls)
    impl = "native"
    _close(jax.vmap(lambda *x: dynamics.rnea(model, *x, impl=impl))(q, v, a), ref["rnea"])
    _close(dynamics.mass_matrix(model, q, impl=impl), ref["M"])
    for got, want in zip(dynamics.rnea_derivatives(model, q, v, a, impl=impl), ref["rd"]):
        _close(got, want)
    for got, want in zip(dynamics.forward_dynamics_derivatives(model, q, v, tau, impl=impl),
                         ref["fdd"]):
        _close(got, want)
    grad = jax.grad(lambda x: jnp.sum(dynamics.forward_dynamics(model, x, v[0], tau[0],
                                                                 impl=impl) ** 2))
    grad_ref = jax.grad(lambda x: jnp.sum(dynamics.forward_dynamics(
        model, x, v[0], tau[0], impl="reference") ** 2))
    _close(grad(q[0]), grad_ref(q[0]))


def _heavier(model, scale):
    """``model`` with masses and inertias scaled per body by ``scale`` (nb,) (traceable)."""
    return eqx.tree_at(lambda m: (m.mass, m.inertia), model,
                       (model.mass * scale, model.inertia * scale[:, None, None]))


def test_free_root_kernels_take_traced_inertial_parameters(floating_robot):
    """vmap and grad over the masses and inertias of a free-root model on the kernels
    (its chart's geometry kernel, the parameters an input) equal the reference."""
    model = floating_robot
    q, v, a, tau = (jnp.asarray(x) for x in _states(model, 3, 5))
    scales = jnp.asarray(np.random.default_rng(6).uniform(0.5, 1.5, (3, model.nb)))
    for fn in (lambda m, i: dynamics.rnea(m, q, v, a, impl=i),
               lambda m, i: dynamics.forward_dynamics(m, q, v, tau, impl=i),
               lambda m, i: dynamics.mass_matrix(m, q, impl=i)):
        _close(jax.vmap(lambda s: fn(_heavier(model, s), "native"))(scales),
               jax.vmap(lambda s: fn(_heavier(model, s), "reference"))(scales))
        loss = lambda s, i: jnp.sum(jnp.sin(fn(_heavier(model, s), i)))  # noqa: B023,E731
        _close(jax.grad(loss)(scales[0], "native"), jax.grad(loss)(scales[0], "reference"))


def test_pallas_free_root_in_interpreter(floating_robot, monkeypatch):
    """The GPU kernels on the free root's chart (Pallas' interpreter, opt-in off GPU), with
    folded and with traced (vmapped) inertial parameters, and with ball joints."""
    monkeypatch.setenv("LIETORCH_CARTAN_PALLAS_INTERPRET", "1")
    from lietorch_cartan.mocap.synthetic import leg_mjcf
    from lietorch_cartan.models import from_mjcf

    leg = from_mjcf(leg_mjcf("ball"))  # a ball hip on a fixed base: its placement an input
    q, v, a, _ = (jnp.asarray(x) for x in _states(leg, 2, 4))
    _close(dynamics.rnea(leg, q, v, a, impl="pallas"), dynamics.rnea(leg, q, v, a, impl="reference"))
    model = floating_robot
    q, v, a, tau = (jnp.asarray(x) for x in _states(model, 3, 4))
    _close(dynamics.rnea(model, q, v, a, impl="pallas"),
           dynamics.rnea(model, q, v, a, impl="reference"))
    _close(dynamics.forward_dynamics(model, q, v, tau, impl="pallas"),
           dynamics.forward_dynamics(model, q, v, tau, impl="reference"))
    scales = jnp.linspace(0.5, 1.5, 3)[:, None] * jnp.ones(model.nb)
    _close(jax.vmap(lambda s: dynamics.forward_dynamics(_heavier(model, s), q, v, tau,
                                                        impl="pallas"))(scales),
           jax.vmap(lambda s: dynamics.forward_dynamics(_heavier(model, s), q, v, tau,
                                                        impl="reference"))(scales))


def test_kernels_take_spherical_joints(ball_robot):
    """Beyond the values and derivatives against Pinocchio (above): vmap and grad through
    the native kernels, xla's values and second derivatives in q and v (through the chart:
    exact, not first-order), float32 kernels to float32 rounding, and vmap and grad
    over traced inertial parameters — each equal to the reference."""
    model, _ = ball_robot
    q, v, a, tau = (jnp.asarray(x) for x in _states(model, 3, 3))
    ref = dynamics.rnea(model, q, v, a, impl="reference")
    _close(jax.vmap(lambda *x: dynamics.rnea(model, *x, impl="native"))(q, v, a), ref)
    _close(dynamics.rnea(model, q, v, a, impl="xla"), ref)

    def loss(impl):
        return lambda x: jnp.sum(dynamics.forward_dynamics(model, x, v[0], tau[0], impl=impl) ** 2)

    _close(jax.grad(loss("native"))(q[0]), jax.grad(loss("reference"))(q[0]))
    for arg in (0, 1):  # second directional derivatives d²/dt² Σ τ(x + t d)³
        def cubic(impl, arg=arg):
            return lambda x: jnp.sum(dynamics.rnea(
                model, *((x, v[0]) if arg == 0 else (q[0], x)), a[0], impl=impl) ** 3)
        x0 = (q, v)[arg][0]
        d = jnp.asarray(np.random.default_rng(arg).normal(size=x0.shape))

        def second(f, d=d, x0=x0):
            return jax.jvp(lambda x: jax.jvp(f, (x,), (d,))[1], (x0,), (d,))[1]

        _close(second(cubic("xla")), second(cubic("reference")))
    m32 = model.astype(jnp.float32)
    got = dynamics.rnea(m32, *(x.astype(jnp.float32) for x in (q, v, a)), impl="native")
    assert got.dtype == jnp.float32
    _close(got, ref, rtol=2e-5)
    scales = jnp.asarray(np.random.default_rng(7).uniform(0.5, 1.5, (2, model.nb)))

    def heavier(fn, i):
        return lambda s: fn(_heavier(model, s), q[:2], v[:2], tau[:2], impl=i)

    _close(jax.vmap(heavier(dynamics.forward_dynamics, "native"))(scales),
           jax.vmap(heavier(dynamics.forward_dynamics, "reference"))(scales))
    _close(jax.grad(lambda s: jnp.sum(jnp.sin(heavier(dynamics.rnea, "native")(s))))(scales[0]),
           jax.grad(lambda s: jnp.sum(jnp.sin(heavier(dynamics.rnea, "reference")(s))))(scales[0]))


def test_fixed_base_ball_joint_kernels_match_mujoco():
    """A ball hip on a fixed base (no free root: gravity folded into the kernels) through
    the native kernels against MuJoCo C (mj_inverse, mj_fullM, mj_forward)."""
    import mujoco

    from lietorch_cartan.groundtruth import mujoco_dynamics
    from lietorch_cartan.mocap.synthetic import leg_mjcf
    from lietorch_cartan.models import from_mjcf

    model = from_mjcf(leg_mjcf("ball"))
    assert "spherical" in [u[1] for u in model.topology.joint_units]
    assert not any(kind == "free" for kind, _, _ in model.topology.multi_dof)
    q, v, a, tau = _states(model, 4, 8)
    peer = mujoco_dynamics(model, mujoco.MjModel.from_xml_string(leg_mjcf("ball")),
                           q=q, qd=v, qdd=a, tau=tau)
    _close(dynamics.rnea(model, q, v, a, impl="native"), peer["rnea"])
    _close(dynamics.mass_matrix(model, q, impl="native"), peer["mass_matrix"])
    _close(dynamics.forward_dynamics(model, q, v, tau, impl="native"), peer["forward_dynamics"])


def test_free_joint_below_the_root_is_refused_by_kernels(floating_robot):
    """Two free bodies (the second free joint is not body 0): the kernels take a free root
    only, so an explicit kernel raises naming it and ``auto`` runs the reference."""
    rows = [r for chain in (virtual_chain("free", "a", "A"), virtual_chain("free", "b", "B"))
            for r in chain]
    nb = len(rows)
    mass, inertia = np.zeros(nb), np.zeros((nb, 3, 3))
    mass[[5, 11]] = 1.0, 2.0
    inertia[[5, 11]] = np.eye(3) * 0.1
    model = _tree([rows], [-1, 0, 1, 2, 3, 4, -1, 6, 7, 8, 9, 10],
                  (("free", 0, "a"), ("free", 6, "b")), mass, inertia, np.zeros((nb, 3)),
                  np.zeros((nb, 3)))
    q, v, a, _ = _states(model, 1, 0)
    with pytest.raises(ValueError, match="free joint that is not the root.*impl='reference'"):
        dynamics.rnea(model, q, v, a, impl="native")
    np.testing.assert_allclose(dynamics.rnea(model, q, v, a),
                               dynamics.rnea(model, q, v, a, impl="reference"))


def test_integrate_difference_match_pinocchio(ball_robot):
    model, pm = ball_robot
    rng = np.random.default_rng(4)
    for q in _states(model, 3, 5)[0]:
        v = rng.normal(size=model.nv)
        pq = np.asarray(C.to_pinocchio(model, q))
        q1 = C.integrate(model, q, v)
        _close(C.to_pinocchio(model, q1), pin.integrate(pm, pq, v))
        _close(C.difference(model, q, q1), v)
        _close(C.difference(model, q, q1), pin.difference(pm, pq, np.asarray(C.to_pinocchio(
            model, q1))))
        _close(C.difference(model, q, C.integrate(model, q, v, free="r3so3"), free="r3so3"), v)
        pq1 = np.asarray(C.to_pinocchio(model, q1))
        for got, arg in zip(C.integrate_jacobians(model, q, v), (pin.ARG0, pin.ARG1)):
            _close(got, pin.dIntegrate(pm, pq, v, arg))
        for got, arg in zip(C.difference_jacobians(model, q, q1), (pin.ARG0, pin.ARG1)):
            _close(got, pin.dDifference(pm, pq, pq1, arg))
        zero = jnp.zeros(model.nv)  # and against AD through integrate
        _close(C.integrate_jacobians(model, q, v)[0], jax.jacfwd(lambda d: C.difference(
            model, q1, C.integrate(model, C.integrate(model, q, d), v)))(zero))
        step = 1e-6 * rng.normal(size=model.nv)  # the two free-joint integrations: 1st order
        gap = C.difference(model, C.integrate(model, q, step), C.integrate(model, q, step,
                                                                          free="r3so3"))
        assert np.max(np.abs(gap)) < 1e-10


@pytest.mark.parametrize("dtype", [jnp.float32, jnp.float64])
@pytest.mark.parametrize("where", ["zero", "pi"])
def test_integrate_gradient_at_singular_points(ball_robot, dtype, where):
    """∂(q ⊕ v)/∂v at v = 0 is exactly configuration_rate(q, ·) (½ q ⊗ (0, e) for a
    quaternion — not the zero that a masked norm gives below |ω| ≈ 1e-8), at the identity
    quaternion and at rotations by π; and finite, matching central differences, at |v| = π."""
    model = ball_robot[0].astype(dtype)
    q = C.neutral(model) if where == "zero" else C.integrate(
        model, C.neutral(model), jnp.full((model.nv,), np.pi / np.sqrt(3.0), dtype))
    zero = jnp.zeros((model.nv,), dtype)
    J = jax.jacfwd(lambda d: C.integrate(model, q, d))(zero)
    rate = jax.vmap(lambda e: C.configuration_rate(model, q, e), out_axes=1)(jnp.eye(model.nv,
                                                                                 dtype=dtype))
    tol = 1e-14 if dtype == jnp.float64 else 1e-6
    assert np.max(np.abs(J - rate)) < tol and np.min(np.abs(J[3:7, 3:6]).max(0)) > 0.2
    v = jnp.zeros((model.nv,), dtype).at[3:6].set(float(np.pi / np.sqrt(3.0)))  # |ω| = π
    Jv = jax.jacfwd(lambda d: C.integrate(model, q, d))(v)
    assert np.all(np.isfinite(Jv))
    if dtype == jnp.float64:
        h = 1e-6
        fd = np.stack([(C.integrate(model, q, v.at[k].add(h))
                        - C.integrate(model, q, v.at[k].add(-h))) / (2 * h)
                       for k in range(model.nv)], 1)
        assert np.max(np.abs(Jv - fd)) < 1e-8
    dq = jax.jacfwd(lambda x: dynamics.rnea(model, x, zero + 0.1, zero))(q)
    assert np.all(np.isfinite(dq))


def test_unforced_rollout_conserves_and_converges(ball_robot):
    """Gravity off, no torques: momentum about the centre of mass and kinetic energy are
    conserved; RK4 (Munthe-Kaas stages) converges at order 4 on the manifold, Euler at 1."""
    model, _ = ball_robot
    q0 = C.random_configuration(model, jax.random.PRNGKey(3))
    v0 = jnp.asarray(np.random.default_rng(1).normal(size=model.nv))

    def run(dt, integrator="rk4"):
        tau = jnp.zeros((int(round(0.5 / dt)), model.nv))
        return dynamics.rollout(model, q0, v0, tau, dt, integrator, gravity=(0.0, 0.0, 0.0))

    q_ref = run(1 / 1600)[0][-1]
    for integrator, order in (("rk4", 4.0), ("semi_implicit_euler", 1.0)):
        errors = [float(np.max(np.abs(C.difference(model, run(dt, integrator)[0][-1], q_ref))))
                  for dt in (1 / 50, 1 / 100, 1 / 200)]
        fitted = np.polyfit(np.log([1 / 50, 1 / 100, 1 / 200]), np.log(errors), 1)[0]
        assert abs(fitted - order) < 0.15, (integrator, errors, fitted)
    q, v = run(1 / 200)
    h = jax.vmap(lambda a, b: dynamics.centroidal_momentum(model, a, b))(q, v)
    energy = jax.vmap(lambda a, b: dynamics.kinetic_energy(model, a, b))(q, v)
    assert np.max(np.abs(h - h[0])) < 1e-8 * np.max(np.abs(h[0]))
    assert np.max(np.abs(energy - energy[0])) < 1e-9 * energy[0]
    q_fast, _ = dynamics.rollout(model, q0, v0, jnp.zeros((100, model.nv)), 1 / 200, "rk4",
                                 gravity=(0.0, 0.0, 0.0))
    np.testing.assert_array_equal(q_fast, q[:101])


def test_floating_rollout_on_kernels(floating_robot):
    model = floating_robot
    q0 = jnp.stack([C.random_configuration(model, jax.random.PRNGKey(k)) for k in range(3)])
    v0 = jnp.asarray(np.random.default_rng(2).normal(size=(3, model.nv)))
    tau = jnp.asarray(np.random.default_rng(3).normal(size=(3, 20, model.nv)))
    for integrator in ("semi_implicit_euler", "rk4"):
        ref = dynamics.rollout(model, q0, v0, tau, 0.01, integrator, impl="reference")
        got = dynamics.rollout(model, q0, v0, tau, 0.01, integrator, impl="native")
        for a, b in zip(got, ref):
            _close(a, b)


def test_virtual_bodies_are_checked(floating_robot):
    model = floating_robot
    with pytest.raises(ModelError, match="virtual body"):
        Model(model.topology, model.joint_rotation, model.joint_translation,
              model.mass.at[2].set(1.0), model.com, model.inertia)
    with pytest.raises(ModelError, match="virtual body"):
        Model(model.topology, model.joint_rotation, model.joint_translation.at[3].set(0.1),
              model.mass, model.com, model.inertia)
    rows = virtual_chain("free", "root", "base")
    with pytest.raises(ModelError, match="free joint 'root': its parent must be the world"):
        Topology(parents=(-1,) + tuple(range(6)),
                 joint_types=("revolute",) + tuple(r[0] for r in rows),
                 axes=((1.0, 0.0, 0.0),) + tuple(r[1] for r in rows),
                 joint_names=("j",) + tuple(r[2] for r in rows),
                 body_names=("b",) + tuple(r[3] for r in rows), multi_dof=(("free", 1, "root"),))
    with pytest.raises(ValueError, match=r"q must have shape \(\*batch, 9\) \(nq\)"):
        dynamics.rnea(model, jnp.zeros(12), jnp.zeros(8), jnp.zeros(8))


@pytest.mark.parametrize("name", ["solo12", "go2", "talos", "talos_full"])
def test_floating_robots_match_peers(name):
    """Floating Solo-12, Go2, Talos (reduced, nv 38) and Talos full (nv 50) (free root
    joint): the reference and the native kernels against Pinocchio's free flyer (values,
    tangent-space (q, v) derivatives — native on Solo-12, the reference on the others but
    Talos full, whose 50-column AD compiles for minutes —, the centroidal momentum matrix)
    and MuJoCo C's free joint (values)."""
    from lietorch_cartan.groundtruth import mujoco_dynamics, pinocchio_dynamics
    from lietorch_cartan.models import (load_example_robot, mujoco_from_urdf,
                                        pinocchio_configuration, pinocchio_indices)
    from lietorch_cartan.models.robots import example_robot_urdf

    model = load_example_robot(name, floating_base=True)
    urdf = str(example_robot_urdf(name))
    pm = pin.buildModelFromUrdf(urdf, pin.JointModelFreeFlyer())
    q, v, a, tau = _states(model, 2, 7)
    ref = pinocchio_dynamics(model, pm, q=q, qd=v, qdd=a, tau=tau)
    mj = mujoco_dynamics(model, mujoco_from_urdf(urdf, floating_base=True), q=q, qd=v, qdd=a,
                         tau=tau)
    impls = ("reference", "native")
    for impl in impls:
        got = {"rnea": dynamics.rnea(model, q, v, a, impl=impl),
               "mass_matrix": dynamics.mass_matrix(model, q, impl=impl),
               "forward_dynamics": dynamics.forward_dynamics(model, q, v, tau, impl=impl)}
        for key, want in ref.items():
            _close(got[key], want)
            _close(got[key], mj[key])
    _, _, iv = pinocchio_indices(model, pm)
    data = pm.createData()
    pq = np.stack([pinocchio_configuration(model, pm, x) for x in q])
    pick = np.ix_(iv, iv)
    derivative_impls = {"solo12": impls, "talos_full": ()}.get(name, ("reference",))
    for impl in derivative_impls:
        rd = dynamics.rnea_derivatives(model, q, v, a, impl=impl)
        fdd = dynamics.forward_dynamics_derivatives(model, q, v, tau, impl=impl)
        for k in range(len(q)):
            pv, pa, pt = (np.zeros(pm.nv) for _ in range(3))
            pv[iv], pa[iv], pt[iv] = v[k], a[k], tau[k]
            pin.computeRNEADerivatives(pm, data, pq[k], pv, pa)
            _close(rd[0][k], data.dtau_dq[pick])
            _close(rd[1][k], data.dtau_dv[pick])
            pin.computeABADerivatives(pm, data, pq[k], pv, pt)
            _close(fdd[0][k], data.ddq_dq[pick])
            _close(fdd[1][k], data.ddq_dv[pick])
    pv = np.zeros(pm.nv)
    pv[iv] = v[0]
    _close(dynamics.centroidal_momentum_matrix(model, q[0]),
           pin.ccrba(pm, data, pq[0], pv)[:, iv])


def test_floating_rollout_matches_mujoco():
    """Solo-12 floating, gravity and contacts off, no torques: MuJoCo C's semi-implicit Euler
    (free-joint position integrated with the world-frame velocity) and ours (on SE(3)) are
    different first-order schemes: their states agree to O(dt), the gap halving with dt,
    and both conserve the centroidal momentum that MuJoCo's start state carries."""
    import mujoco

    from lietorch_cartan.models import load_example_robot, mujoco_dof_index, mujoco_from_urdf
    from lietorch_cartan.models import mujoco_qpos_index
    from lietorch_cartan.models.robots import example_robot_urdf

    model = load_example_robot("solo12", floating_base=True)
    mj = mujoco_from_urdf(str(example_robot_urdf("solo12")), gravity=(0.0, 0.0, 0.0),
                          floating_base=True)
    iq, iv = mujoco_qpos_index(model, mj), mujoco_dof_index(model, mj)
    q0 = C.random_configuration(model, jax.random.PRNGKey(5))
    v0 = jnp.asarray(np.random.default_rng(5).normal(size=model.nv))
    start = C.to_mujoco(model, q0, v0)
    gaps = []
    for dt in (2e-3, 1e-3):
        mj.opt.timestep, mj.opt.integrator = dt, mujoco.mjtIntegrator.mjINT_EULER
        data = mujoco.MjData(mj)
        data.qpos[iq], data.qvel[iv] = np.asarray(start["qpos"]), np.asarray(start["qvel"])
        n = int(round(0.1 / dt))
        for _ in range(n):
            mujoco.mj_step(mj, data)
        theirs = C.from_mujoco(model, data.qpos[iq], data.qvel[iv])
        q, v = dynamics.rollout(model, q0, v0, jnp.zeros((n, model.nv)), dt,
                                gravity=(0.0, 0.0, 0.0))
        gaps.append(float(np.max(np.abs(C.difference(model, q[-1], theirs["q"])))))
        h = dynamics.centroidal_momentum(model, q[-1], v[-1])
        _close(dynamics.centroidal_momentum(model, theirs["q"], theirs["v"]), h, 1e-3)
    assert gaps[1] < 0.6 * gaps[0] and gaps[1] < 1e-2, gaps


def test_rollouts_stepped_like_mujoco_match_mj_step():
    """``free_joints="mujoco"``: floating Solo-12 under gravity and joint torques (contacts
    off) and a ball-hipped leg, stepped in MuJoCo's coordinates, equal ``mj_step`` state by
    state to rounding with semi-implicit Euler (1e-9 relative over 50 steps; measured
    ~1e-15); stepped on the groups they do not. RK4 is refused in MuJoCo's coordinates.
    The ground truth: every step's qfrc_applied from τ at the step's start."""
    integrator = "semi_implicit_euler"
    import mujoco

    from lietorch_cartan.mocap.synthetic import leg_mjcf
    from lietorch_cartan.models import from_mjcf, load_example_robot, mujoco_dof_index
    from lietorch_cartan.models import mujoco_from_urdf, mujoco_qpos_index
    from lietorch_cartan.models.robots import example_robot_urdf

    solo = load_example_robot("solo12", floating_base=True)
    cases = [(solo, mujoco_from_urdf(str(example_robot_urdf("solo12")), floating_base=True)),
             (from_mjcf(leg_mjcf("ball")), mujoco.MjModel.from_xml_string(leg_mjcf("ball")))]
    for k, (model, mj) in enumerate(cases):
        iq, iv = mujoco_qpos_index(model, mj), mujoco_dof_index(model, mj)
        q0 = C.random_configuration(model, jax.random.PRNGKey(k))
        rng = np.random.default_rng(k)
        v0, tau = rng.normal(size=model.nv), rng.normal(size=(50, model.nv))
        mj.opt.timestep = 2e-3
        mj.opt.integrator = mujoco.mjtIntegrator.mjINT_EULER
        data = mujoco.MjData(mj)
        start = C.to_mujoco(model, q0, v0)
        data.qpos[iq], data.qvel[iv] = np.asarray(start["qpos"]), np.asarray(start["qvel"])
        qpos, qvel = [data.qpos[iq].copy()], [data.qvel[iv].copy()]
        for tau_k in tau:
            frc = np.zeros(mj.nv)
            frc[iv] = np.asarray(C.to_mujoco(model, C.from_mujoco(model, data.qpos[iq])["q"],
                                             tau=tau_k)["qfrc"])
            data.qfrc_applied[:] = frc
            mujoco.mj_step(mj, data)
            qpos.append(data.qpos[iq].copy())
            qvel.append(data.qvel[iv].copy())
        theirs = C.from_mujoco(model, np.asarray(qpos), np.asarray(qvel))
        q, v = dynamics.rollout(model, q0, v0, tau, 2e-3, integrator, free_joints="mujoco")
        gap = np.max(np.abs(C.difference(model, q, theirs["q"])))
        q_lie, _ = dynamics.rollout(model, q0, v0, tau, 2e-3, integrator)
        gap_lie = np.max(np.abs(C.difference(model, q_lie, theirs["q"])))
        _close(np.asarray(C.difference(model, q, theirs["q"])), 0.0 * v)
        _close(v, theirs["v"])
        if k == 0:  # the free joint: the schemes differ beyond rounding
            assert gap_lie > 1e3 * max(gap, 1e-15), (gap, gap_lie)
    with pytest.raises(ValueError, match="mjINT_EULER only"):
        dynamics.rollout(model, q0, v0, tau, 2e-3, "rk4", free_joints="mujoco")


def test_simulate_on_raw_coordinates_matches_the_group_rollout(ball_robot):
    """diffrax on raw coordinates (q̇ = configuration_rate, quaternions ½ q ⊗ (0, ω)) and
    the Munthe-Kaas RK4 rollout on the groups: the same motion under gravity (measured
    2e-13 apart: RK4's error at dt = 1 ms; bound 1e-10)."""
    model, _ = ball_robot
    q0 = C.random_configuration(model, jax.random.PRNGKey(3))
    v0 = jnp.asarray(np.random.default_rng(1).normal(size=model.nv))
    q_sim, v_sim = dynamics.simulate(model, q0, v0, jnp.zeros((10, model.nv)), 0.02)
    q_rk, v_rk = dynamics.rollout(model, q0, v0, jnp.zeros((200, model.nv)), 0.001, "rk4")
    assert np.max(np.abs(C.difference(model, q_sim[-1], q_rk[-1]))) < 1e-10
    assert np.max(np.abs(v_sim[-1] - v_rk[-1])) < 1e-10


def test_configuration_maps_take_leading_batch_axes(ball_robot):
    model, _ = ball_robot
    q, v, a, _ = (jnp.asarray(x) for x in _states(model, 6, 8))
    q, v = q.reshape(2, 3, model.nq), v.reshape(2, 3, model.nv)
    batched = C.integrate(model, q, v, 0.1)
    assert batched.shape == (2, 3, model.nq)
    _close(batched[1, 2], C.integrate(model, q[1, 2], v[1, 2], 0.1))
    _close(C.difference(model, q, batched), 0.1 * v)
    _close(C.integrate(model, q[0, 0], v, 0.1)[1, 1], C.integrate(model, q[0, 0], v[1, 1], 0.1))
    mj = C.to_mujoco(model, q, v)
    assert mj["qpos"].shape == q.shape and mj["qvel"].shape == v.shape
    _close(C.from_mujoco(model, mj["qpos"], mj["qvel"])["v"], v)
    jq, jv = C.integrate_jacobians(model, q, v)
    assert jq.shape == jv.shape == (2, 3, model.nv, model.nv)
    with pytest.raises(ValueError, match="integrate: batch shapes do not broadcast"):
        C.integrate(model, q, v[:, :2])


def _dot_precisions(jaxpr) -> list:
    """The precision of every dot_general in ``jaxpr`` and its sub-jaxprs."""
    found = []
    for eqn in jaxpr.eqns:
        if eqn.primitive.name == "dot_general":
            found.append(eqn.params["precision"])
        for sub in jax.extend.core.jaxprs_in_params(eqn.params):
            found += _dot_precisions(sub)
    return found


@pytest.mark.parametrize("impl", ["xla", "reference"])
def test_products_around_the_kernels_ask_for_full_precision(ball_robot, impl):
    """The matrix products of the dynamics (the ball joints' chart maps, the free root's
    Jacobian corrections, the kernels' tangent maps, the CRBA's subtree sums, ABA's
    adjoints) ask for HIGHEST precision: on a GPU a
    float32 dot of default precision is TF32 (the H200 gave a ball tree's xla float32 mass
    matrix 1.9e-4 off against 4.5e-8 on the CPU). Traced in float32, values and first
    derivatives."""
    model = ball_robot[0].astype(jnp.float32)
    q = C.random_configuration(model, jax.random.PRNGKey(0))
    v = jnp.ones(model.nv, jnp.float32)
    calls = {"mass_matrix": lambda q, v: dynamics.mass_matrix(model, q, impl=impl),
             "rnea": lambda q, v: dynamics.rnea(model, q, v, v, impl=impl),
             "forward_dynamics": lambda q, v: dynamics.forward_dynamics(model, q, v, v, impl=impl)}
    full = (jax.lax.Precision.HIGHEST, jax.lax.Precision.HIGHEST)
    for name, f in calls.items():
        for program in (f, lambda q, v, f=f: jax.jvp(f, (q, v), (q, v))):
            found = _dot_precisions(jax.make_jaxpr(program)(q, v).jaxpr)
            assert not [p for p in found if p != full], name
            assert found or (impl, name) == ("reference", "rnea")  # the walk sees the dots
