"""Test set-up: compilers set for compile time, float64 on (float32 is tested explicitly),
example-robot-data paths."""

import os

# The suite's time is mostly compiling (2026-12-24, a CI worker: XLA:CPU 58 %, g++ for the
# native kernels 8–16 %, tracing 6 %), so it compiles for compile time: LLVM -O0 inside XLA,
# XLA:CPU's elemental emitters instead of its MLIR fusion emitters (30–45 % less time per
# compilation, measured on group operations, the Panda's RNEA and forward-dynamics Jacobian,
# and eager operations) and g++ -O0 (-12 % on test_floating.py against -O1). These round
# differently from the defaults (FMA contraction, other polynomial evaluations: ≤ 4e-13 on
# group operations, ≤ 3e-11 on Talos' forward-dynamics derivatives at -O1) and change nothing
# else; every tolerance of the suite holds either way. A caller's own XLA_FLAGS /
# LIETORCH_CARTAN_NATIVE_OPT are kept.
os.environ.setdefault("XLA_FLAGS",
                      "--xla_backend_optimization_level=0 --xla_cpu_use_fusion_emitters=false")
os.environ.setdefault("LIETORCH_CARTAN_NATIVE_OPT", "-O0")

import jax  # noqa: E402

jax.config.update("jax_enable_x64", True)
# One on-disk cache of compiled programs for the run, shared by the xdist workers, so that a
# program compiled by one worker, or again after ``jax.clear_caches`` below, is loaded rather
# than recompiled. Kept under .pytest_cache (git-ignored); LIETORCH_CARTAN_TEST_JAX_CACHE=""
# turns it off.
_jax_cache = os.environ.get("LIETORCH_CARTAN_TEST_JAX_CACHE",
                            os.path.join(os.path.dirname(__file__), "..", ".pytest_cache", "jax"))
if _jax_cache:
    jax.config.update("jax_compilation_cache_dir", os.path.abspath(_jax_cache))
    jax.config.update("jax_persistent_cache_min_compile_time_secs", 0.0)
    jax.config.update("jax_persistent_cache_min_entry_size_bytes", 0)


import functools  # noqa: E402
import gc  # noqa: E402
from typing import NamedTuple  # noqa: E402

import pytest  # noqa: E402


def _memory_maps() -> int:
    try:
        with open("/proc/self/maps") as maps:
            return sum(1 for _ in maps)
    except OSError:  # not Linux
        return 0


@pytest.fixture(autouse=True, scope="module")
def _release_compiled_programs():
    """Between test modules, past 15000 memory maps, drop JAX's compiled executables.

    Every large XLA:CPU executable keeps a few memory maps while JAX caches it; a CI worker
    running half the suite passed the kernel's vm.max_map_count (65530) and segfaulted inside
    the compiler (``backend_compile_and_load``, 2026-12-17; 44k maps after three test files
    in one process). ``jax.clear_caches`` returns them (6.6k → 1.1k measured)."""
    yield
    if _memory_maps() > 15000:
        jax.clear_caches()
        gc.collect()


class RobotCase(NamedTuple):
    """An example-robot-data robot as our Model and as the peers load it from the same URDF."""

    model: object  # lietorch_cartan.models.Model
    pin_model: object  # pinocchio.Model (fixed base)
    mj_model: object  # mujoco.MjModel, rigid-body dynamics only
    urdf: str


@pytest.fixture(scope="session")
def robot_zoo():
    """``robot_zoo(name)`` → RobotCase, each robot loaded once per session (names as in
    ``lietorch_cartan.models.robots.EXAMPLE_ROBOTS``)."""
    import pinocchio as pin

    from lietorch_cartan.models import robots

    @functools.cache
    def load(name: str) -> RobotCase:
        urdf = str(robots.example_robot_urdf(name))
        return RobotCase(robots.load_example_robot(name), pin.buildModelFromUrdf(urdf),
                         robots.mujoco_from_urdf(urdf), urdf)

    return load
