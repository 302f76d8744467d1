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
    np.testing.assert_array_equal(parallel.gather(out), np.asarray(jax.vmap(f, in_axes=(0, None))(x, w)))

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

EXTRA_CHECKS = {"generic": ""}


def _run(extra: str) -> None:
    env = dict(os.environ, XLA_FLAGS="--xla_force_host_platform_device_count=8", JAX_PLATFORMS="cpu")
    code = CHECKS.replace("EXTRA", extra)
    proc = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0 and proc.stdout.strip().endswith("OK"), proc.stdout + proc.stderr


@pytest.mark.parametrize("name", sorted(EXTRA_CHECKS))
def test_sharded_equals_unsharded(name):
    _run(EXTRA_CHECKS[name])
