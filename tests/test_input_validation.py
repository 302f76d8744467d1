"""Bad input to the groups, algebra and curve functions: every case gets a clear error naming
the argument (static problems at trace time, value problems on concrete input), the debug mode
catches value problems under jit and adds nothing to the program when off."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from lietorch_cartan import SE2, SE3, SO3, SU2, DualQuaternion, algebra, curves, groups

NAN = float("nan")
REFLECT = np.diag([1.0, 1.0, -1.0])


def se3_matrix(R=None, t=(0.0, 0.0, 0.0), bottom=(0.0, 0.0, 0.0, 1.0)):
    M = np.eye(4)
    M[:3, :3], M[:3, 3], M[3] = np.eye(3) if R is None else R, t, bottom
    return M


def se2_matrix(R=None, bottom=(0.0, 0.0, 1.0)):
    M = np.eye(3)
    M[:2, :2], M[2] = np.eye(2) if R is None else R, bottom
    return M


Q1 = np.array([1.0, 0.0, 0.0, 0.0])
G0 = SE3.identity()
V = np.full(6, 0.1)
TS = np.linspace(0.0, 1.0, 3)


def isa(**kw):
    args = {"G0": G0, "V0": V, "dV0": V, "ddV0": V, "ts": TS} | kw
    return curves.integrate_stationary_acceleration(**args)


# (id, thunk, exception, message pattern)
CASES = [
    # quaternion constructors
    *[(f"{G.__name__}.from_quaternion {label}", (lambda G=G, q=q, kw=kw: G.from_quaternion(q, **kw)),
       exc, f"{G.__name__}.from_quaternion: wxyz.*{msg}")
      for G in (SO3, SU2)
      for label, q, kw, exc, msg in [
          ("scaled", 2 * Q1, {}, ValueError, "not a unit quaternion"),
          ("slightly scaled", 1.001 * Q1, {}, ValueError, "not a unit quaternion"),
          ("zero", np.zeros(4), {}, ValueError, "not a unit quaternion"),
          ("zero normalize", np.zeros(4), {"normalize": True}, ValueError, "cannot be normalised"),
          ("nan", np.array([NAN, 0, 0, 0]), {}, ValueError, "non-finite"),
          ("inf normalize", np.array([np.inf, 0, 0, 0]), {"normalize": True}, ValueError,
           "non-finite"),
          ("batch one bad", np.stack([Q1, 3 * Q1]), {}, ValueError, r"index \(1,\)"),
          ("shape", np.ones(3), {}, ValueError, r"trailing shape \(4,\)"),
          ("float16", Q1.astype(np.float16), {}, TypeError, "float16"),
          ("complex", Q1.astype(complex), {}, TypeError, "real array"),
      ]],
    # rotation matrices
    ("SO3.from_matrix reflection", lambda: SO3.from_matrix(REFLECT), ValueError, "reflection"),
    ("SO3.from_matrix -I", lambda: SO3.from_matrix(-np.eye(3)), ValueError, "reflection"),
    ("SO3.from_matrix scaled", lambda: SO3.from_matrix(2 * np.eye(3)), ValueError, "orthogonal"),
    ("SO3.from_matrix zero", lambda: SO3.from_matrix(np.zeros((3, 3))), ValueError, "orthogonal"),
    ("SO3.from_matrix nan", lambda: SO3.from_matrix(np.full((3, 3), NAN)), ValueError,
     "non-finite"),
    ("SO3.from_matrix shape", lambda: SO3.from_matrix(np.eye(4)), ValueError,
     r"SO3.from_matrix: matrix.*trailing shape \(3, 3\)"),
    ("SO3.from_matrix float16", lambda: SO3.from_matrix(np.eye(3, dtype=np.float16)), TypeError,
     "float16"),
    ("SU2.from_matrix scaled", lambda: SU2.from_matrix(2 * np.eye(2)), ValueError, "special unitary"),
    ("SU2.from_matrix det -1", lambda: SU2.from_matrix(np.diag([1.0, -1.0])), ValueError,
     "special unitary"),
    ("SU2.from_matrix nan", lambda: SU2.from_matrix(np.full((2, 2), NAN)), ValueError, "non-finite"),
    ("SU2.from_matrix shape", lambda: SU2.from_matrix(np.eye(3)), ValueError, "trailing shape"),
    # homogeneous matrices
    *[(f"{name} bottom (1,1,1,5)", (lambda f=f: f(se3_matrix(bottom=(1, 1, 1, 5)))), ValueError,
       f"{name}: matrix: bottom row")
      for name, f in (("SE3.from_matrix", SE3.from_matrix),
                      ("DualQuaternion.from_matrix", DualQuaternion.from_matrix))],
    ("SE3.from_matrix reflection", lambda: SE3.from_matrix(se3_matrix(REFLECT)), ValueError,
     "reflection"),
    ("SE3.from_matrix scaled rotation", lambda: SE3.from_matrix(se3_matrix(1.1 * np.eye(3))),
     ValueError, "orthogonal"),
    ("SE3.from_matrix nan translation", lambda: SE3.from_matrix(se3_matrix(t=(0, NAN, 0))),
     ValueError, "non-finite"),
    ("SE3.from_matrix shape", lambda: SE3.from_matrix(np.eye(3)), ValueError, "trailing shape"),
    ("SE2.from_matrix bottom", lambda: SE2.from_matrix(se2_matrix(bottom=(1, 0, 1))), ValueError,
     "bottom row"),
    ("SE2.from_matrix reflection", lambda: SE2.from_matrix(se2_matrix(np.diag([1.0, -1.0]))),
     ValueError, "reflection"),
    ("SE2.from_matrix scaled", lambda: SE2.from_matrix(se2_matrix(3 * np.eye(2))), ValueError,
     "orthogonal"),
    ("SE2.from_matrix inf", lambda: SE2.from_matrix(np.full((3, 3), np.inf)), ValueError,
     "non-finite"),
    # other checked constructors
    ("SE2.from_unit_complex scaled", lambda: SE2.from_unit_complex([2.0, 0.0], [0.0, 0.0]),
     ValueError, "unit_complex: not of unit norm"),
    ("SE2.from_unit_complex zero normalize",
     lambda: SE2.from_unit_complex([0.0, 0.0], [0.0, 0.0], normalize=True), ValueError,
     "cannot be normalised"),
    ("SE2.from_unit_complex nan translation",
     lambda: SE2.from_unit_complex([1.0, 0.0], [NAN, 0.0]), ValueError, "translation: non-finite"),
    ("DualQuaternion.from_quaternions scaled real",
     lambda: DualQuaternion.from_quaternions(2 * Q1, np.zeros(4)), ValueError,
     "real part not a unit quaternion"),
    ("DualQuaternion.from_quaternions r.d != 0",
     lambda: DualQuaternion.from_quaternions(Q1, Q1), ValueError, "not orthogonal"),
    ("DualQuaternion.from_quaternions zero normalize",
     lambda: DualQuaternion.from_quaternions(np.zeros(4), Q1, normalize=True), ValueError,
     "cannot be normalised"),
    ("DualQuaternion.from_quaternions nan dual",
     lambda: DualQuaternion.from_quaternions(Q1, np.full(4, NAN)), ValueError, "non-finite"),
    ("DualQuaternion.from_quaternions shape",
     lambda: DualQuaternion.from_quaternions(Q1, np.zeros(3)), ValueError, "dual.*trailing shape"),
    # static problems of the operations
    *[(f"{G.__name__}.{op} float16", (lambda G=G, op=op: getattr(G, op)(
        np.zeros(G.tangent_dim, np.float16))), TypeError, f"{G.__name__}.{op}: xi: float16")
      for G in (SO3, SU2, SE3, SE2, DualQuaternion)
      for op in ("exp", "jacobian_left", "jacobian_right_inverse")],
    ("SE3 @ float16 points", lambda: SE3.identity() @ np.zeros(3, np.float16), TypeError, "float16"),
    ("SE3.retract shape", lambda: SE3.identity().retract(np.zeros(3)), ValueError,
     "SE3.exp: xi.*trailing shape"),
    ("SE3.local type", lambda: SE3.identity().local(SO3.identity()), TypeError,
     "SE3.local: other must be a SE3"),
    ("SO3.adjoint_action shape", lambda: SO3.identity().adjoint_action(np.zeros(6)), ValueError,
     "adjoint_action: xi"),
    ("SE3[...] too many indices", lambda: SE3.identity((2,))[0, 0], IndexError,
     "2 indices for batch shape"),
    # algebra
    ("algebra.bracket unknown", lambda: algebra.bracket(np.zeros(3), np.zeros(3), "so4"),
     ValueError, "unknown algebra 'so4'"),
    ("algebra.bracket not a name", lambda: algebra.bracket(np.zeros(3), np.zeros(3), 3),
     TypeError, "algebra must be a name"),
    ("algebra.dexp shape", lambda: algebra.dexp(np.zeros(4), SO3), ValueError,
     "SO3.jacobian_left: xi"),
    ("algebra.bch unknown", lambda: algebra.bch(np.zeros(3), np.zeros(3), "so4"), ValueError,
     "unknown algebra"),
    # curves
    ("integrate_stationary_acceleration dt=0", lambda: isa(dt=0.0), ValueError,
     "dt must be finite and > 0"),
    ("integrate_stationary_acceleration dt<0", lambda: isa(dt=-0.1), ValueError, "dt must be"),
    ("integrate_stationary_acceleration batch mismatch",
     lambda: isa(G0=SE3.exp(np.zeros((3, 6)))), ValueError, "one batch shape"),
    ("integrate_stationary_acceleration dt=nan", lambda: isa(dt=NAN), ValueError, "dt must be"),
    ("integrate_stationary_acceleration ts nan", lambda: isa(ts=np.array([0.0, NAN])),
     ValueError, "ts has a non-finite"),
    ("integrate_stationary_acceleration ts decreasing", lambda: isa(ts=np.array([0.0, 1.0, 0.5])),
     ValueError, "non-decreasing"),
    ("integrate_stationary_acceleration ts 2-D", lambda: isa(ts=np.zeros((2, 2))), ValueError,
     "ts must be a non-empty 1-D"),
    ("integrate_stationary_acceleration V0 shape", lambda: isa(V0=np.zeros(3)), ValueError,
     "V0 must have trailing size 6"),
    ("integrate_stationary_acceleration V0 float16", lambda: isa(V0=V.astype(np.float16)),
     TypeError, "V0: float16"),
    ("integrate_stationary_acceleration G0", lambda: isa(G0=np.eye(4)), TypeError,
     "G0 must be a LieGroup"),
    ("integrate_lie_quadratic dt=0",
     lambda: curves.integrate_lie_quadratic(G0, V, V, V, TS, dt=0.0), ValueError,
     "integrate_lie_quadratic: dt"),
    *[(f"solve_bvp T={T}", (lambda T=T: curves.solve_bvp(G0, G0, V, V, T)), ValueError,
       "solve_bvp: T: T must be finite and > 0") for T in (0.0, -1.0, NAN, np.inf)],
    ("solve_bvp T shape", lambda: curves.solve_bvp(G0, G0, V, V, np.ones(2)), ValueError,
     "T must be a scalar"),
    ("spline repeated time", lambda: curves.spline(SE3.identity((3,)), [0.0, 1.0, 1.0]),
     ValueError, "strictly increasing"),
]


@pytest.mark.parametrize("thunk, exc, match", [c[1:] for c in CASES], ids=[c[0] for c in CASES])
def test_bad_input_is_refused(thunk, exc, match):
    with pytest.raises(exc, match=match):
        thunk()


def test_good_input_is_accepted():
    """Within tolerance, promoted ints, normalize=True, float32: accepted, and exact."""
    q = np.array([1.0, 2.0, -2.0, 4.0])
    g = SO3.from_quaternion(q, normalize=True)
    np.testing.assert_allclose(g.wxyz, q / 5.0, rtol=1e-15)
    assert SO3.from_quaternion(np.array([1, 0, 0, 0])).dtype == jnp.float64  # ints promoted
    SO3.from_quaternion((1 + 5e-7) * Q1)  # within the float64 tolerance 1e-6
    with pytest.raises(ValueError):
        SO3.from_quaternion((1 + 5e-7) * Q1, atol=1e-9)
    R = SO3.exp(jnp.asarray([0.3, -1.0, 2.0], jnp.float32)).as_matrix()
    np.testing.assert_allclose(SO3.from_matrix(R).as_matrix(), R, atol=1e-6)  # float32 rounding
    M = SE3.exp(jnp.asarray([0.1, 0.2, 3.0, 1.0, -2.0, 0.5])).as_matrix()
    np.testing.assert_allclose(SE3.from_matrix(M).as_matrix(), M, atol=1e-14)
    np.testing.assert_allclose(DualQuaternion.from_matrix(M).as_matrix(), M, atol=1e-14)
    d = DualQuaternion.exp(jnp.asarray([0.1, 0.2, 3.0, 1.0, -2.0, 0.5]))
    e = DualQuaternion.from_quaternions(3 * d.real, 3 * d.dual, normalize=True)
    np.testing.assert_allclose(e.as_matrix(), M, atol=1e-14)
    U = SU2.exp(jnp.asarray([0.5, 4.0, -1.0])).as_matrix()
    np.testing.assert_allclose(SU2.from_matrix(U).as_matrix(), U, atol=1e-15)
    z = SE2.from_unit_complex([0.6, 0.8], [1, 2])
    assert z.translation.dtype == jnp.float64
    assert curves.integrate_stationary_acceleration(G0, V, V, V, np.array([0.0, 0.0])).converged


def test_checked_constructors_under_jit_need_the_debug_mode():
    """Traced values are not inspected unless groups.debug() is on; then the compiled program
    raises with the message, and toggling the flag re-traces the group operations."""
    bad = jnp.asarray(2 * Q1)
    f = lambda q: SO3.from_quaternion(q).wxyz  # noqa: E731
    np.testing.assert_array_equal(jax.jit(f)(bad), bad)  # off: unchecked, as documented
    with groups.debug():
        assert groups.debug_enabled()
        # jax caches the trace of f: a function jitted before keeps its behaviour (documented)
        np.testing.assert_array_equal(jax.jit(f)(bad), bad)
        f = lambda q: SO3.from_quaternion(q).wxyz  # noqa: E731
        with pytest.raises(Exception, match="not a unit quaternion"):
            jax.block_until_ready(jax.jit(f)(bad))
        with pytest.raises(Exception, match="SO3.exp: xi: non-finite"):
            jax.block_until_ready(SO3.exp(jnp.asarray([NAN, 0.0, 0.0])))
        with pytest.raises(Exception, match="dt must be finite"):
            jax.block_until_ready(jax.jit(lambda h: isa(dt=h).V)(0.0))
        np.testing.assert_allclose(jax.jit(f)(jnp.asarray(Q1)), Q1)  # good input passes
    assert not groups.debug_enabled()
    assert np.isnan(SO3.exp(jnp.asarray([NAN, 0.0, 0.0])).wxyz).all()  # re-traced without


def test_debug_mode_off_adds_nothing():
    """Off, the traced program has no callbacks and is the same size as ever; on, it has them."""
    def program():
        return str(jax.make_jaxpr(lambda x: SE3.exp(x).log() + SE3.exp(x).adjoint_action(x))(
            jnp.ones(6)))

    off = program()
    with groups.debug():
        on = program()
    assert "callback" not in off and "callback" in on
    assert off == program()
