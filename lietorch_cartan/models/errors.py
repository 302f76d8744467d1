"""The one exception of the model loaders and of :class:`~lietorch_cartan.models.Model`."""

from __future__ import annotations

import contextlib
import os


class ModelError(ValueError):
    """A model file or :class:`Model` that is malformed or physically invalid.

    Raised by ``from_urdf``, ``from_mjcf``, ``from_mujoco``, ``Topology``, ``Model`` and
    ``Model.check``; the message names the file (when there is one), the element (link,
    joint, body or frame name) and the field. A missing or unreadable file is a ModelError
    naming the path too (not an OSError), so ``except ModelError`` catches every bad input.
    A subclass of ValueError.
    """


def source_name(source) -> str:
    """How messages name a model source: its path, or ``"<XML string>"``."""
    if isinstance(source, str) and source.lstrip().startswith("<"):
        return "<XML string>"
    return os.fspath(source) if isinstance(source, (str, os.PathLike)) else repr(source)


@contextlib.contextmanager
def in_file(name: str):
    """Prefix ``name`` to the message of every ModelError raised in the block."""
    try:
        yield
    except ModelError as err:
        raise ModelError(f"{name}: {err}") from None


def read_bytes(path) -> bytes:
    """The bytes of a model file; ModelError naming the path if it is missing, unreadable,
    empty or blank."""
    name = os.fspath(path)
    try:
        with open(name, "rb") as f:
            data = f.read()
    except OSError as err:
        raise ModelError(f"{name}: cannot read the model file ({err.strerror or err})") from None
    if not data.strip():
        raise ModelError(f"{name}: the model file is empty")
    return data
