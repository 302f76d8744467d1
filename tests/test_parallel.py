"""Data-parallel execution over a faked 8-device CPU mesh equals the unsharded computation.

XLA fixes the number of host devices when the backend starts, so the checks run in a
subprocess with ``--xla_force_host_platform_device_count=8``.
"""

import os
import subprocess
import sys
import textwrap

import pytest

CHECKS = textwrap.dedent(
    r"""
    import jax, jax.numpy as jnp, numpy as np
    jax.config.update("jax_enable_x64", True)
    from lietorch_cartan import parallel
    assert len(jax.devices()) == 8, jax.devices()

    mesh = parallel.device_mesh()
    assert mesh.size == 8

    # a generic per-sample function with a replicated argument
    def f(x, w):
        return jnp.sin(x) @ w + jnp.sum(x ** 2)
    x = jax.random.normal(jax.random.key(0), (64, 5))
    w = jax.random.normal(jax.random.key(1), (5, 3))
    out = parallel.data_parallel(f, mesh, in_axes=(0, None))(parallel.shard_batch(x, mesh), w)
    assert len(out.sharding.device_set) == 8, out.sharding
    # XLA compiles the per-device shapes apart: vectorised sin differs by an ulp between widths
    np.testing.assert_allclose(parallel.gather(out), np.asarray(jax.vmap(f, in_axes=(0, None))(x, w)),
                               rtol=1e-14, atol=1e-14)

    # sub-meshes and the divisibility error
    mesh2 = parallel.device_mesh(2)
    assert mesh2.size == 2
    try:
        parallel.shard_batch(jnp.zeros((6, 2)), parallel.device_mesh(4))
    except ValueError as e:
        assert "not a multiple" in str(e)
    else:
        raise AssertionError("indivisible batch accepted")
    try:
        parallel.device_mesh(9)
    except ValueError as e:
        assert "9" in str(e)
    else:
        raise AssertionError("too many devices accepted")
    EXTRA
    print("OK")
    """
)

EXTRA_CHECKS = {
    "generic": "",
    # the recursive inverse dynamics of a 6-dof spatial chain, 64 states over 8 devices
    "rnea": textwrap.dedent(
        r"""
        from lietorch_cartan.dynamics import rnea
        from lietorch_cartan.models import spatial_chain
        model = spatial_chain(6)
        q, qd, qdd = jax.random.normal(jax.random.key(2), (3, 64, model.nv))
        f = lambda q, qd, qdd: rnea(model, q, qd, qdd)
        tau = parallel.data_parallel(f, mesh)(*parallel.shard_batch((q, qd, qdd), mesh))
        assert len(tau.sharding.device_set) == 8, tau.sharding
        ref = np.asarray(jax.vmap(f)(q, qd, qdd))
        np.testing.assert_allclose(parallel.gather(tau), ref, rtol=1e-13, atol=1e-13)
        assert np.abs(ref).max() > 1.0
        """),
    # 16 SE(3) curves of stationary acceleration (RKMK4 through diffrax) over 8 devices
    "curves": textwrap.dedent(
        r"""
        from lietorch_cartan.curves import integrate_stationary_acceleration
        from lietorch_cartan.groups import SE3
        G0 = SE3.sample_uniform(jax.random.key(3), (16,), jnp.float64)
        V0, dV0, ddV0 = 0.5 * jax.random.normal(jax.random.key(4), (3, 16, 6))
        ts = jnp.linspace(0.0, 1.0, 5)
        def curve(G0, V0, dV0, ddV0):
            return integrate_stationary_acceleration(G0, V0, dV0, ddV0, ts, dt=1.0 / 64).G.translation
        out = parallel.data_parallel(curve, mesh)(*parallel.shard_batch((G0, V0, dV0, ddV0), mesh))
        assert out.shape == (16, 5, 3) and len(out.sharding.device_set) == 8, out.sharding
        ref = np.asarray(jax.vmap(curve)(G0, V0, dV0, ddV0))
        np.testing.assert_allclose(parallel.gather(out), ref, rtol=1e-12, atol=1e-12)
        assert np.abs(ref[:, -1] - ref[:, 0]).max() > 0.1
        """),
}


def _run(extra: str) -> None:
    env = dict(os.environ, XLA_FLAGS="--xla_force_host_platform_device_count=8", JAX_PLATFORMS="cpu")
    code = CHECKS.replace("EXTRA", extra)
    proc = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0 and proc.stdout.strip().endswith("OK"), proc.stdout + proc.stderr


@pytest.mark.parametrize("name", sorted(EXTRA_CHECKS))
def test_sharded_equals_unsharded(name):
    _run(EXTRA_CHECKS[name])
