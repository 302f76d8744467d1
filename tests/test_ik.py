"""Inverse kinematics: the geometric IK of Lasenby §1.4, the arctan IK of eq. 16, and the
numerical Levenberg–Marquardt IK on kinematic trees."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from lietorch_cartan import SE3, SO3
from lietorch_cartan.ga import insect_leg_points
from lietorch_cartan.ik import insect_leg_arctan, insect_leg_ik, solve_ik
from lietorch_cartan.kinematics import frame_jacobian, frame_pose
from lietorch_cartan.models import insect_leg as insect_leg_model
from lietorch_cartan.models import spatial_chain

RNG = np.random.default_rng(1604)
LENGTHS = np.array([0.3, 0.5, 0.6])
N = 10_000


def wrap(a):
    return (np.asarray(a) + np.pi) % (2 * np.pi) - np.pi


@pytest.fixture(scope="module")
def configurations():
    """N random reachable configurations over the full angle range (φ, θ given)."""
    ang = RNG.uniform(-np.pi, np.pi, (5, N))
    x_b, x_c, x_p = insect_leg_points(*ang, LENGTHS)
    return ang, np.asarray(x_b), np.asarray(x_c), np.asarray(x_p)


@pytest.fixture(scope="module")
def geometric(configurations):
    ang, _, _, x_p = configurations
    solve = jax.jit(lambda xp, phi, theta: insect_leg_ik(xp, phi, theta, LENGTHS))
    return solve(x_p, ang[0], ang[1])


def angle_match(sol_psi, sol_alpha, sol_beta, ang, tol=1e-8):
    """(N, k) True where candidate k equals the true (ψ, α, β) modulo 2π."""
    d = np.stack([wrap(sol_psi - ang[2][:, None]), wrap(sol_alpha - ang[3][:, None]),
                  wrap(sol_beta - ang[4][:, None])])
    return np.abs(d).max(0) < tol


def test_geometric_ik_contains_truth_and_reaches_the_foot(configurations, geometric):
    ang, x_b, x_c, x_p = configurations
    sol = geometric
    valid = np.asarray(sol.valid)
    _, _, foot = insect_leg_points(ang[0][:, None], ang[1][:, None], sol.psi, sol.alpha, sol.beta, LENGTHS)
    err = np.linalg.norm(np.asarray(foot) - x_p[:, None], axis=-1)
    assert err[valid].max() <= 1e-10, err[valid].max()
    hit = angle_match(sol.psi, sol.alpha, sol.beta, ang) & valid
    assert hit.any(1).all(), f"{(~hit.any(1)).sum()} configurations without the truth"
    # the truth uses the coxa direction opposite to eq. 28 (candidates 2, 3) in a sizeable
    # fraction of the full-range configurations: eq. 28 alone is not enough
    reversed_coxa = hit[:, 2:].any(1) & ~hit[:, :2].any(1)
    assert 0.2 < reversed_coxa.mean() < 0.5
    # joint positions: the circle intersection (CGA) and eq. 28 agree with the truth
    k = np.argmax(hit, axis=1)
    xb = np.asarray(sol.x_b)[np.arange(N), k]
    xc = np.asarray(sol.x_c)[np.arange(N), k]
    assert np.abs(xb - x_b).max() < 1e-10 and np.abs(xc - x_c).max() < 1e-10
    # both x_C of a valid x_B satisfy |x_C − x_B| = l₂, |x_P − x_C| = l₃ (eqs. 29–30)
    d2 = np.linalg.norm(np.asarray(sol.x_c) - np.asarray(sol.x_b), axis=-1)
    d3 = np.linalg.norm(x_p[:, None] - np.asarray(sol.x_c), axis=-1)
    assert np.abs(d2 - LENGTHS[1])[valid].max() < 1e-10
    assert np.abs(d3 - LENGTHS[2])[valid].max() < 1e-10


def test_geometric_ik_against_the_tree_model(configurations, geometric):
    """The recovered angles drive the kinematic-tree insect leg to the foot too."""
    ang, _, _, x_p = configurations
    model = insect_leg_model(*LENGTHS)
    sol = geometric
    k = np.argmax(np.asarray(sol.valid), axis=1)[:500]
    idx = np.arange(500)
    q = np.stack([ang[0][:500], ang[1][:500], np.asarray(sol.psi)[idx, k],
                  np.asarray(sol.alpha)[idx, k], np.asarray(sol.beta)[idx, k]], 1)
    foot = jax.jit(jax.vmap(lambda qq: frame_pose(model, qq, "foot").translation))(jnp.asarray(q))
    assert np.abs(foot - x_p[:500]).max() < 1e-10


def conventional_range(ang):
    """Where eq. 16's one-argument arctangents are on their principal branches."""
    psi, alpha, beta = ang[2], ang[3], ang[4]
    l1, l2, l3 = LENGTHS
    reach = l2 * np.cos(alpha) + l3 * np.cos(alpha + beta)
    return (np.abs(wrap(psi + np.pi / 2)) < np.pi / 2) & (np.abs(beta) < np.pi / 2) \
        & (np.abs(alpha) < np.pi / 2) & (reach > 0)


def test_arctan_ik_eq16(configurations, geometric):
    """Eq. 16 is exact inside the range its arctangents assume and fails often outside it,
    while the geometric IK never fails (previous test). The counts are measured here."""
    ang, _, _, x_p = configurations
    inside = conventional_range(ang)
    counts = {}
    for use_atan2 in (False, True):
        psi, alpha, beta = insect_leg_arctan(x_p, ang[0], ang[1], LENGTHS, use_atan2=use_atan2)
        _, _, foot = insect_leg_points(ang[0][:, None], ang[1][:, None], psi, alpha, beta, LENGTHS)
        reaches = np.linalg.norm(np.asarray(foot) - x_p[:, None], axis=-1) <= 1e-10
        truth = angle_match(psi, alpha, beta, ang)
        assert truth[inside].any(1).all()  # right inside its range
        assert np.all(reaches[truth])  # and a recovered truth reaches the foot
        counts[use_atan2] = (int((~reaches.any(1)).sum()), int((~truth.any(1)).sum()))
    no_foot, wrong = counts[False]
    assert no_foot > 0.5 * N and wrong > no_foot  # the printed arctan form: mostly wrong
    no_foot2, wrong2 = counts[True]
    assert 0 < no_foot2 < no_foot and wrong2 > no_foot2  # atan2 helps, branch losses remain
    print(f"\neq.16 arctan: {no_foot} of {N} fail to reach the foot, {wrong} miss the truth; "
          f"atan2: {no_foot2} fail, {wrong2} miss; inside range: {inside.sum()}")


def test_geometric_ik_float32_and_jit_shapes():
    ang = RNG.uniform(-np.pi, np.pi, (5, 64))
    _, _, x_p = insect_leg_points(*ang, LENGTHS)
    solve = jax.jit(lambda xp, a, b, lengths: insect_leg_ik(xp, a, b, lengths))
    sol = solve(np.asarray(x_p, np.float32), ang[0].astype(np.float32),
                ang[1].astype(np.float32), LENGTHS.astype(np.float32))
    assert sol.psi.dtype == jnp.float32 and sol.psi.shape == (64, 4)
    _, _, foot = insect_leg_points(ang[0][:, None], ang[1][:, None], sol.psi.astype(float),
                            sol.alpha.astype(float), sol.beta.astype(float), LENGTHS)
    err = np.linalg.norm(np.asarray(foot) - np.asarray(x_p)[:, None], axis=-1)
    assert err[np.asarray(sol.valid)].max() < 2e-5
    with pytest.raises(ValueError, match="insect_leg_ik: x_p"):
        insect_leg_ik(np.zeros(2), 0.0, 0.0, LENGTHS)


def test_numerical_ik_insect_leg_lands_on_a_geometric_solution():
    """LM over (ψ, α, β) with φ, θ fixed: every converged solution is one of the geometric
    IK's candidates (an independent route); dq*/dx_P is the inverse of the foot Jacobian
    (implicit differentiation through the solver)."""
    model = insect_leg_model(*LENGTHS)
    solve = jax.jit(lambda q0, target: solve_ik(model, {"foot": target}, q0, active=(2, 3, 4)))
    n = 32
    ang = RNG.uniform(-np.pi, np.pi, (5, n))
    _, _, x_p = insect_leg_points(*ang, LENGTHS)
    x_p = np.asarray(x_p)
    q0 = ang.T.copy()
    q0[:, 2:] += RNG.normal(size=(n, 3)) * 0.7
    runs = [solve(jnp.asarray(q0[k]), jnp.asarray(x_p[k])) for k in range(n)]  # one compile
    q = np.stack([np.asarray(r.q) for r in runs])
    ok = np.array([bool(r.converged) and np.abs(r.residual).max() < 1e-10 for r in runs])
    assert ok.mean() > 0.9
    geo = insect_leg_ik(x_p, ang[0], ang[1], LENGTHS)
    d = np.stack([wrap(q[:, 2:3] - geo.psi), wrap(q[:, 3:4] - geo.alpha),
                  wrap(q[:, 4:5] - geo.beta)])
    match = (np.abs(d).max(0) < 1e-7) & np.asarray(geo.valid)
    assert match.any(1)[ok].all()
    assert np.array_equal(q[:, :2], q0[:, :2])  # inactive joints untouched
    k = int(np.argmax(ok))
    dq = jax.jit(jax.jacfwd(lambda x: solve(jnp.asarray(q0[k]), x).q))(jnp.asarray(x_p[k]))
    J = frame_jacobian(model, jnp.asarray(q[k]), "foot", velocity="world_aligned")[3:, 2:]
    assert np.allclose(dq[2:], np.linalg.inv(J), atol=1e-8)
    assert np.allclose(dq[:2], 0)


def test_numerical_ik_full_pose_and_status():
    """A 6-joint spatial chain reaches random reachable SE3 targets; an unreachable target
    returns without raising, with a large residual; bad targets fail at trace time."""
    model = spatial_chain(6, lengths=0.3)
    q_true = jax.random.uniform(jax.random.PRNGKey(3), (6,), minval=-1.5, maxval=1.5)
    target = frame_pose(model, q_true, "tip")
    q0 = q_true + 0.2 * jnp.asarray(RNG.normal(size=6))
    solve = jax.jit(lambda q0, target: solve_ik(model, {"tip": target}, q0))
    res = solve(q0, target)
    assert bool(res.converged) and np.abs(res.residual).max() < 1e-10
    far = SE3.from_rotation_translation(SO3.identity(), jnp.asarray([5.0, 0.0, 0.0]))
    res = solve(q0, far)
    assert np.linalg.norm(res.residual) > 1.0
    with pytest.raises(ValueError, match="unknown frame"):
        solve_ik(model, {"nope": jnp.zeros(3)}, q0)
    with pytest.raises(ValueError, match="out of range"):
        solve_ik(model, {"tip": jnp.zeros(3)}, q0, active=(7,))
    with pytest.raises(ValueError, match="SE3 or a \\(3,\\) position"):
        solve_ik(model, {"tip": jnp.zeros(4)}, q0)
