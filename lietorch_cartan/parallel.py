"""Data-parallel execution of batched entry points over a mesh of devices.

The toolkit's model-level functions take one sample; batching is ``jax.vmap``. To scale a
batch out over several devices (GPUs of one host, or hosts joined by ``jax.distributed``)
this module uses JAX's own machinery only: a 1-D :class:`jax.sharding.Mesh` over the
devices, inputs placed with a :class:`~jax.sharding.NamedSharding` that splits the leading
(batch) axis, and :func:`jax.shard_map` so that each device runs ``vmap(fn)`` on its own
shard with no communication. Results stay sharded until :func:`gather` is asked for.

    mesh = device_mesh()                                  # all visible devices
    f = data_parallel(lambda q, qd, qdd: rnea(model, q, qd, qdd), mesh)
    tau = f(*shard_batch((q, qd, qdd), mesh))             # (B, nv), sharded over the mesh

On several hosts, call ``jax.distributed.initialize()`` first: ``jax.devices()`` then lists
every host's devices and the same code runs unchanged.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import jax
import numpy as np
from jax.sharding import Mesh, NamedSharding, PartitionSpec

BATCH_AXIS = "batch"


def device_mesh(num_devices: int | None = None, devices: Sequence[jax.Device] | None = None) -> Mesh:
    """A 1-D mesh named ``"batch"`` over ``devices`` (default: the first ``num_devices`` of
    ``jax.devices()``, all of them when ``num_devices`` is None)."""
    available = list(devices) if devices is not None else jax.devices()
    if num_devices is not None:
        if not 1 <= num_devices <= len(available):
            raise ValueError(
                f"num_devices={num_devices} but {len(available)} device(s) are visible: {available}")
        available = available[:num_devices]
    return Mesh(np.asarray(available), (BATCH_AXIS,))


def batch_sharding(mesh: Mesh) -> NamedSharding:
    """The sharding that splits the leading axis of an array over the mesh."""
    return NamedSharding(mesh, PartitionSpec(BATCH_AXIS))


def _check_divisible(tree: Any, mesh: Mesh) -> None:
    n = mesh.size
    for path, leaf in jax.tree_util.tree_leaves_with_path(tree):
        shape = np.shape(leaf)
        if not shape:
            raise ValueError(f"input {jax.tree_util.keystr(path)} is a scalar; batched inputs need a leading batch axis")
        if shape[0] % n:
            raise ValueError(
                f"batch size {shape[0]} of input {jax.tree_util.keystr(path) or '<array>'} is not a multiple "
                f"of the {n} devices of the mesh; pad the batch or choose num_devices dividing it")


def shard_batch(tree: Any, mesh: Mesh) -> Any:
    """Place every leaf of ``tree`` (leading axis = batch) split over the mesh's devices."""
    _check_divisible(tree, mesh)
    return jax.device_put(tree, batch_sharding(mesh))


def data_parallel(fn: Callable[..., Any], mesh: Mesh, in_axes: Any = 0) -> Callable[..., Any]:
    """``jit(vmap(fn, in_axes))`` run shard by shard over ``mesh`` with no communication.

    Arguments with ``in_axes`` 0 are split over the mesh along their leading axis; those with
    ``None`` (e.g. a model or a time grid) are replicated. Outputs are batch-sharded.
    """
    if not isinstance(in_axes, (tuple, list)):
        in_axes_fn = lambda n: (in_axes,) * n  # noqa: E731
    else:
        in_axes_fn = lambda n: tuple(in_axes)  # noqa: E731

    def run(*args):
        axes = in_axes_fn(len(args))
        if len(axes) != len(args):
            raise ValueError(f"in_axes has {len(axes)} entries for {len(args)} arguments")
        _check_divisible([a for a, ax in zip(args, axes) if ax is not None], mesh)
        specs = tuple(
            jax.tree_util.tree_map(lambda _: PartitionSpec(BATCH_AXIS) if ax is not None else PartitionSpec(), a)
            for a, ax in zip(args, axes))
        # check_vma=False: per-shard code never communicates, and the varying-axis type
        # check rejects loops (lax.scan, while) whose carries start from constants.
        local = jax.shard_map(jax.vmap(fn, in_axes=axes), mesh=mesh, in_specs=specs,
                              out_specs=PartitionSpec(BATCH_AXIS), check_vma=False)
        return local(*args)

    return jax.jit(run)


def gather(tree: Any) -> Any:
    """Bring a (sharded) result to the host as NumPy arrays."""
    return jax.device_get(tree)
