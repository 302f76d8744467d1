"""Dynamics against closed forms (Craig), Pinocchio, MuJoCo C, identities and derivatives.

Relative errors are ∞-norm relative: max|ours − ref| / max|ref| per sample. Compiled programs
are cached per (function, model topology, shapes), so tests reuse states of equal shapes.
"""

import equinox as eqx
import jax
import jax.numpy as jnp
import mujoco
import numpy as np
import pinocchio as pin
import pytest
from jax.test_util import check_grads

from lietorch_cartan.dynamics import (bias_forces, coriolis_matrix, forward_dynamics,
                                      gravity_torques, kinetic_energy, mass_matrix,
                                      potential_energy, rnea)
from lietorch_cartan.groundtruth import mujoco_dynamics, pinocchio_dynamics
from lietorch_cartan.models import (from_urdf, pinocchio_configuration, pinocchio_indices,
                                    planar_2link, random_tree, to_mjcf, to_urdf)
from lietorch_cartan.reproduce.colon import craig_torques

ROBOTS = ["panda", "ur5", "kinova", "double_pendulum", "talos"]
RTOL = 1e-9


def rel(a, b):
    """max|a − b| / max|b| (the absolute error where b is identically zero)."""
    a, b = np.asarray(a), np.asarray(b)
    scale = np.max(np.abs(b))
    return float(np.max(np.abs(a - b)) / (scale if scale > 0 else 1.0))


def states(model, n, seed=0):
    rng = np.random.default_rng(seed)
    return (rng.uniform(-np.pi, np.pi, (n, model.nq)), rng.normal(size=(n, model.nv)),
            rng.normal(size=(n, model.nv)))


def batched(fn, model, *args):
    return np.asarray(jax.vmap(lambda *a: fn(model, *a))(*args))


# ---- Craig's 2-link arm (Colón §6) -----------------------------------------------------------

# (Craig's closed form, craig_torques, is the report section's: the digest, gravity along −y.)

@pytest.mark.parametrize("representation", ["so3", "su2"])
def test_craig_closed_form(representation):
    """1000 random arms (m₁, m₂, L₁, L₂) and states, with and without gravity, vmapped."""
    rng = np.random.default_rng(1)
    n = 1000
    params = rng.uniform(0.3, 2.0, (n, 4))
    q = rng.uniform(-np.pi, np.pi, (n, 2))
    qd, qdd = rng.normal(size=(n, 2)), rng.normal(size=(n, 2))

    @jax.jit
    def ours(g):
        return jax.vmap(lambda p, *s: rnea(planar_2link(*p), *s, gravity=jnp.stack([0.0, -g, 0.0]),
                                           representation=representation))(params, q, qd, qdd)

    for g in (0.0, 9.81):
        ref = jax.vmap(lambda p, *s: craig_torques(*p, *s, g))(params, q, qd, qdd)
        assert np.max(np.abs(ours(g) - ref)) < 1e-12


# ---- real robots vs Pinocchio and MuJoCo -----------------------------------------------------

def pinocchio_reference(model, pm, q, qd, qdd):
    """Pinocchio at the states; forward dynamics at tau := qdd (any joint forces do)."""
    out = pinocchio_dynamics(model, pm, q=q, qd=qd, qdd=qdd, tau=qdd)
    return {"rnea": out["rnea"], "M": out["mass_matrix"], "fd": out["forward_dynamics"]}


def mujoco_reference(model, mj_model, q, qd, qdd):
    out = mujoco_dynamics(model, mj_model, q=q, qd=qd, qdd=qdd, tau=qdd)
    return {"rnea": out["rnea"], "M": out["mass_matrix"], "fd": out["forward_dynamics"]}


def our_results(model, q, qd, qdd, representation="so3", impl="reference"):
    """jax.vmap of the per-sample functions (through ``impl``: "auto" takes the kernels)."""
    return {"rnea": batched(lambda m, *s: rnea(m, *s, representation=representation, impl=impl),
                            model, q, qd, qdd),
            "M": batched(lambda m, q: mass_matrix(m, q, impl=impl), model, q),
            "fd": batched(lambda m, *s: forward_dynamics(m, *s, impl=impl), model, q, qd, qdd)}


# Talos on the kernels: test_dynamics_impls.test_kernels_match_reference (their C++ build
# costs CI a minute per program)
@pytest.mark.parametrize("name, impl", [(n, "reference") for n in ROBOTS]
                         + [(n, "auto") for n in ROBOTS if n != "talos"])
def test_robots_vs_pinocchio_and_mujoco(robot_zoo, name, impl):
    case = robot_zoo(name)
    q, qd, qdd = states(case.model, 4)
    ours = our_results(case.model, q, qd, qdd, impl=impl)
    for peer, ref in (("pinocchio", pinocchio_reference(case.model, case.pin_model, q, qd, qdd)),
                      ("mujoco", mujoco_reference(case.model, case.mj_model, q, qd, qdd))):
        for key in ours:
            err = max(rel(a, b) for a, b in zip(ours[key], ref[key]))
            assert err < RTOL, (name, peer, key, err)


@pytest.mark.parametrize("name", ["kinova"])
def test_robots_su2_representation(robot_zoo, name):
    case = robot_zoo(name)
    q, qd, qdd = states(case.model, 3, seed=2)
    ref = pinocchio_reference(case.model, case.pin_model, q, qd, qdd)["rnea"]
    tau = our_results(case.model, q, qd, qdd, representation="su2")["rnea"]
    assert max(rel(a, b) for a, b in zip(tau, ref)) < RTOL


@pytest.mark.parametrize("impl", ["reference", "auto"])
@pytest.mark.parametrize("seed", [0, 1])
def test_random_trees_urdf_and_mjcf(seed, impl):
    """Random trees written as URDF (Pinocchio reads it) and MJCF (MuJoCo reads it)."""
    model = random_tree(seed, 9)
    pm = pin.buildModelFromXML(to_urdf(model))
    mj_model = mujoco.MjModel.from_xml_string(to_mjcf(model))
    q, qd, qdd = states(model, 3, seed)
    ours = our_results(model, q, qd, qdd, impl=impl)
    for ref in (pinocchio_reference(model, pm, q, qd, qdd),
                mujoco_reference(model, mj_model, q, qd, qdd)):
        for key in ours:
            assert max(rel(a, b) for a, b in zip(ours[key], ref[key])) < RTOL, key
    # and our own URDF reader of the written URDF gives the same dynamics
    again = our_results(from_urdf(to_urdf(model)), q, qd, qdd, impl=impl)
    for key in ours:
        np.testing.assert_allclose(again[key], ours[key], rtol=1e-13, atol=1e-13)


def test_external_forces_vs_pinocchio(robot_zoo):
    case = robot_zoo("kinova")
    model, pm = case.model, case.pin_model
    pd = pm.createData()
    _, _, iv = pinocchio_indices(model, pm)
    q, qd, qdd = (x[0] for x in states(model, 1, seed=3))
    fext = np.random.default_rng(4).normal(size=(model.nb, 6))
    forces = [pin.Force.Zero() for _ in range(pm.njoints)]
    for k, name in enumerate(model.joint_names):
        forces[pm.getJointId(name)] = pin.Force(fext[k, 3:], fext[k, :3])  # (linear, angular)
    P = np.zeros((model.nv, pm.nv))
    P[np.arange(model.nv), iv] = 1.0
    pq = pinocchio_configuration(model, pm, q)
    tau_ref = P @ pin.rnea(pm, pd, pq, P.T @ qd, P.T @ qdd, forces)
    assert rel(rnea(model, q, qd, qdd, external_forces=fext), tau_ref) < RTOL
    assert rel(rnea(model, q, qd, qdd, external_forces=fext, representation="su2"),
               tau_ref) < RTOL
    acc_ref = P @ pin.aba(pm, pd, pq, P.T @ qd, P.T @ qdd, forces)
    for method in ("aba", "crba"):
        acc = forward_dynamics(model, q, qd, qdd, external_forces=fext, method=method)
        assert rel(acc, acc_ref) < RTOL


# ---- identities ---------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def tree():
    return random_tree(7, 6)


@pytest.mark.parametrize("seed", [5, 6])
def test_identities(tree, seed):
    model = tree
    for q, qd, qdd in zip(*states(model, 2, seed=seed)):
        tau = rnea(model, q, qd, qdd)
        M = mass_matrix(model, q)
        # ABA ∘ RNEA = id, and ABA agrees with the Cholesky-of-CRBA path
        assert rel(forward_dynamics(model, q, qd, tau), qdd) < 1e-10
        assert rel(forward_dynamics(model, q, qd, tau, method="crba"), qdd) < 1e-10
        # rnea(q, 0, 0) = gravity torques (composite-CoM algorithm) = ∂U/∂q
        zero = jnp.zeros(model.nv)
        g = gravity_torques(model, q)
        assert rel(rnea(model, q, zero, zero), g) < 1e-12
        assert rel(jax.grad(lambda x: potential_energy(model, x))(q), g) < 1e-12
        # rnea(q, qd, qdd) − rnea(q, qd, 0) = M qdd, bias = rnea(q, qd, 0)
        assert rel(tau - bias_forces(model, q, qd), M @ qdd) < 1e-12
        # M symmetric positive definite
        assert np.max(np.abs(M - M.T)) == 0.0
        assert np.min(np.linalg.eigvalsh(M)) > 0
        # T = ½ qdᵀ M qd (Cartan point velocities vs CRBA)
        assert rel(kinetic_energy(model, q, qd), 0.5 * qd @ M @ qd) < 1e-12
        # Christoffel C from jvp/jacfwd of the CRBA: C qd = h − g, Ṁ − 2C skew
        C = coriolis_matrix(model, q, qd)
        assert rel(C @ qd, bias_forces(model, q, qd) - g) < 1e-11
        Mdot = jax.jvp(lambda x: mass_matrix(model, x), (q,), (qd,))[1]
        N = Mdot - 2 * C
        assert np.max(np.abs(N + N.T)) < 1e-12 * np.max(np.abs(Mdot))


def test_energy_balance_along_trajectory(tree):
    """d/dt (T + U) = qdᵀ τ along q(t) = q0 + a sin(ωt), τ = rnea(q, qd, qdd)."""
    model = tree
    rng = np.random.default_rng(8)
    q0, amp, freq = rng.normal(size=(3, model.nv))

    def q_of(t):
        return q0 + amp * jnp.sin(freq * t)

    def energy(t):
        q, qd = q_of(t), jax.jacfwd(q_of)(t)
        return kinetic_energy(model, q, qd) + potential_energy(model, q)

    for t in np.linspace(0.0, 2.0, 5):
        q = q_of(t)
        qd = jax.jacfwd(q_of)(t)
        qdd = jax.jacfwd(jax.jacfwd(q_of))(t)
        power = qd @ rnea(model, q, qd, qdd)
        assert abs(jax.grad(energy)(t) - power) < 1e-11 * max(1.0, abs(power))


def test_vmap_over_models():
    """One topology, many parameter sets: vmap over the Model pytree."""
    masses = jnp.asarray([[1.0, 2.0], [0.5, 0.3], [2.0, 1.0]])
    models = jax.vmap(lambda m: planar_2link(m[0], m[1], 1.0, 0.7))(masses)
    q, qd, qdd = jnp.asarray([0.3, 1.0]), jnp.asarray([0.2, -0.4]), jnp.asarray([1.0, 0.5])
    tau = jax.vmap(lambda m: rnea(m, q, qd, qdd, gravity=(0.0, -9.81, 0.0)))(models)
    for k, (m1, m2) in enumerate(masses):
        np.testing.assert_allclose(tau[k], craig_torques(m1, m2, 1.0, 0.7, q, qd, qdd, 9.81),
                                   rtol=1e-13)


# ---- derivatives ------------------------------------------------------------------------------

@pytest.mark.slow
def test_check_grads_states(tree):
    q, qd, qdd = (jnp.asarray(x[0]) for x in states(tree, 1, seed=9))
    check_grads(lambda *s: rnea(tree, *s, impl="reference"), (q, qd, qdd), order=1,
                modes=("rev",))
    check_grads(lambda *s: rnea(tree, *s, representation="su2"), (q, qd, qdd), order=1,
                modes=("rev",))
    check_grads(lambda *s: forward_dynamics(tree, *s, impl="reference"), (q, qd, qdd),
                order=1, modes=("fwd",))


@pytest.mark.slow
def test_check_grads_inertial_parameters(tree):
    q, qd, qdd = (jnp.asarray(x[0]) for x in states(tree, 1, seed=10))

    iu = np.triu_indices(3)

    def with_params(f):
        def g(mass, com, upper):  # the inertias by their 6 independent entries: symmetric
            inertia = jnp.zeros((tree.nb, 3, 3), upper.dtype).at[:, iu[0], iu[1]].set(upper)
            inertia = inertia + jnp.swapaxes(jnp.triu(inertia, 1), 1, 2)
            return f(eqx.tree_at(lambda m: (m.mass, m.com, m.inertia), tree, (mass, com, inertia)))
        return g

    # impl="reference": derivatives w.r.t. inertial parameters are the reference's (the
    # finite differences evaluate concrete models, which "auto" would send to the kernels)
    args = (tree.mass, tree.com, tree.inertia[:, iu[0], iu[1]])
    check_grads(with_params(lambda m: rnea(m, q, qd, qdd, impl="reference")), args, order=1,
                modes=("fwd", "rev"))
    check_grads(with_params(lambda m: forward_dynamics(m, q, qd, qdd, impl="reference")), args,
                order=1, modes=("rev",))


def test_inertial_gradient_equals_pinocchio_regressor(robot_zoo):
    """τ is linear in the dynamic parameters π = (m, m c, I_O) per body: ∂τ/∂π (through our
    (m, c, I_CM) parametrisation) must equal Pinocchio's joint torque regressor."""
    case = robot_zoo("ur5")
    model, pm = case.model, case.pin_model
    pd = pm.createData()
    _, _, iv = pinocchio_indices(model, pm)
    q, qd, qdd = (x[0] for x in states(model, 1, seed=11))
    P = np.zeros((model.nv, pm.nv))
    P[np.arange(model.nv), iv] = 1.0
    pq = pinocchio_configuration(model, pm, q)
    Y = pin.computeJointTorqueRegressor(pm, pd, pq, P.T @ qd, P.T @ qdd)  # (nv, 10 njoints)

    def tau_of_pi(pi):  # pi (nb, 10) in Pinocchio's order m, mc, Ixx, Ixy, Iyy, Ixz, Iyz, Izz
        m, h = pi[:, 0], pi[:, 1:4]
        xx, xy, yy, xz, yz, zz = (pi[:, 4 + k] for k in range(6))
        i_o = jnp.stack([jnp.stack([xx, xy, xz], -1), jnp.stack([xy, yy, yz], -1),
                         jnp.stack([xz, yz, zz], -1)], -2)
        c = h / m[:, None]
        hh = jnp.sum(h * h, -1)[:, None, None] * jnp.eye(3) - h[:, :, None] * h[:, None, :]
        i_c = i_o - hh / m[:, None, None]
        return rnea(eqx.tree_at(lambda x: (x.mass, x.com, x.inertia), model, (m, c, i_c)),
                    q, qd, qdd)

    pi = np.stack([pm.inertias[pm.getJointId(n)].toDynamicParameters() for n in model.joint_names])
    np.testing.assert_allclose(tau_of_pi(jnp.asarray(pi)),
                               P @ pin.rnea(pm, pd, pq, P.T @ qd, P.T @ qdd), rtol=1e-12)
    J = jax.jacfwd(tau_of_pi)(jnp.asarray(pi))  # (nv, nb, 10)
    cols = np.concatenate([np.arange(10) + 10 * (pm.getJointId(n) - 1) for n in model.joint_names])
    ref = (P @ Y)[:, cols].reshape(model.nv, model.nb, 10)
    assert np.max(np.abs(J - ref)) < 1e-10 * np.max(np.abs(ref))


@pytest.mark.parametrize("impl", ["reference", "auto"])
@pytest.mark.parametrize("at_rest", [False, True])
def test_derivatives_vs_pinocchio(robot_zoo, at_rest, impl):
    """∂rnea/∂(q, qd, qdd) (forward mode) and ∂fd/∂(q, qd, tau) (reverse mode) equal
    Pinocchio's analytical derivatives, at a random state and at rest (q = qd = 0, where
    the gradients must stay finite)."""
    case = robot_zoo("panda")
    model, pm = case.model, case.pin_model
    pd = pm.createData()
    _, _, iv = pinocchio_indices(model, pm)
    q, qd, qdd = (x[0] for x in states(model, 1, seed=12))
    if at_rest:
        q, qd = np.zeros_like(q), np.zeros_like(qd)
    P = np.zeros((model.nv, pm.nv))
    P[np.arange(model.nv), iv] = 1.0
    pq = pinocchio_configuration(model, pm, q)
    dq, dv, da = pin.computeRNEADerivatives(pm, pd, pq, P.T @ qd, P.T @ qdd)
    da = np.triu(da) + np.triu(da, 1).T
    ours = jax.jacfwd(lambda *s: rnea(model, *s, impl=impl), argnums=(0, 1, 2))(q, qd, qdd)
    for a, b in zip(ours, (dq, dv, da)):
        assert np.all(np.isfinite(a)) and rel(a, P @ b @ P.T) < RTOL
    tau = np.random.default_rng(13).normal(size=model.nv)
    pin.computeABADerivatives(pm, pd, pq, P.T @ qd, P.T @ tau)
    minv = np.triu(pd.Minv) + np.triu(pd.Minv, 1).T
    ours = jax.jacrev(lambda *s: forward_dynamics(model, *s, impl=impl), argnums=(0, 1, 2))(q, qd, tau)
    for a, b in zip(ours, (pd.ddq_dq, pd.ddq_dv, minv)):
        assert np.all(np.isfinite(a)) and rel(a, P @ b @ P.T) < RTOL


# ---- float32 ------------------------------------------------------------------------------------

@pytest.mark.slow
@pytest.mark.parametrize("name", ["panda", "talos"])
def test_float32_error(robot_zoo, name):
    """float32 parameters and states vs float64: relative error a few float32 ulps times
    the tree depth; measured ≈ 1e-6 (see the reproduction report)."""
    model = robot_zoo(name).model
    m32 = model.astype(jnp.float32)
    q, qd, qdd = states(model, 4)  # the states (and compiled programs) of the peer test
    q, qd, qdd = (x.astype(np.float32).astype(np.float64) for x in (q, qd, qdd))
    for f, args in ((rnea, (q, qd, qdd)), (mass_matrix, (q,)), (forward_dynamics, (q, qd, qdd))):
        ref = lambda m, *a, f=f: f(m, *a, impl="reference")  # noqa: E731 (kernels: test_dynamics_impls)
        r64 = batched(ref, model, *args)
        r32 = batched(ref, m32, *(a.astype(np.float32) for a in args))
        assert r32.dtype == np.float32
        err = max(rel(a, b) for a, b in zip(r32.astype(np.float64), r64))
        assert 0 < err < 2e-5, (f.__name__, err)


# ---- bad input ----------------------------------------------------------------------------------

def test_bad_shapes_and_options(tree):
    q = jnp.zeros(tree.nv)
    with pytest.raises(ValueError, match="q must have shape"):
        rnea(tree, jnp.zeros(tree.nv + 1), q, q)
    with pytest.raises(ValueError, match="qdd must have shape"):
        rnea(tree, q, q, jnp.zeros((tree.nv, 1)))
    with pytest.raises(ValueError, match="tau must have shape"):
        forward_dynamics(tree, q, q, jnp.zeros(2))
    with pytest.raises(ValueError, match="representation"):
        rnea(tree, q, q, q, representation="so4")
    with pytest.raises(ValueError, match="method"):
        forward_dynamics(tree, q, q, q, method="lu")
    with pytest.raises(ValueError, match="external_forces"):
        rnea(tree, q, q, q, external_forces=jnp.zeros((tree.nb, 3)))
    with pytest.raises(ValueError, match="gravity"):
        rnea(tree, q, q, q, gravity=(0.0, -9.81))
