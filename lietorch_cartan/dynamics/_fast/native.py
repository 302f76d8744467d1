"""Build, cache and register the C++ kernels of the native CPU backend.

The translation unit of `codegen.kernel_source` is compiled once per (program, model,
gravity, dtype, compiler flags) into ``$LIETORCH_CARTAN_CACHE`` (default
``~/.cache/lietorch_cartan/native``) by ``$CXX`` (default ``g++``, ``-O2 -march=native``;
``$LIETORCH_CARTAN_NATIVE_OPT`` = ``-O1`` builds ~25 % faster, ``-O0`` faster still with
slow kernels, as the test suite does; the results differ from ``-O2``'s at the rounding
level, where g++ contracts other products into FMAs: 3e-11 at most on Talos'
forward-dynamics derivatives at -O1)
and registered with XLA as an FFI target. `available()` says whether a compiler works;
the ``"auto"`` backend falls back to XLA without one.
"""

from __future__ import annotations

import ctypes
import functools
import hashlib
import os
import pathlib
import shutil
import subprocess
import tempfile

import jax
import numpy as np

from lietorch_cartan.dynamics._fast.codegen import kernel_source

OPT_LEVELS = ("-O0", "-O1", "-O2", "-O3")
_registered: dict[str, ctypes.CDLL] = {}  # target name -> loaded library (kept alive)


def _compiler() -> str:
    return os.environ.get("CXX", "g++")


def _cache_dir() -> pathlib.Path:
    root = os.environ.get("LIETORCH_CARTAN_CACHE")
    base = pathlib.Path(root) if root else pathlib.Path.home() / ".cache" / "lietorch_cartan"
    path = base / "native"
    path.mkdir(parents=True, exist_ok=True)
    return path


def _flags() -> tuple[str, ...]:
    opt = os.environ.get("LIETORCH_CARTAN_NATIVE_OPT", "-O2")
    if opt not in OPT_LEVELS:
        raise ValueError(f"LIETORCH_CARTAN_NATIVE_OPT must be one of {OPT_LEVELS}, got {opt!r}")
    return (opt, "-march=native", "-std=c++17", "-shared", "-fPIC")


@functools.cache
def available() -> bool:
    """Whether a C++ compiler is on the PATH (the native backend needs one)."""
    return shutil.which(_compiler()) is not None


@functools.cache
def _compiler_id() -> str:
    """The compiler's version and the target ``-march=native`` resolves to on this CPU (the
    cc1 command line of ``-###``), so that a cache shared between machines keeps one kernel
    per instruction set."""
    version = subprocess.run([_compiler(), "--version"], capture_output=True, text=True, check=True)
    target = subprocess.run([_compiler(), "-O2", "-march=native", "-###", "-E", "-x", "c++",
                             os.devnull],
                            capture_output=True, text=True)
    cc1 = [line for line in target.stderr.splitlines() if "cc1" in line]
    return "\n".join([version.stdout.splitlines()[0] if version.stdout else _compiler(), *cc1])


def build(source: str) -> pathlib.Path:
    """Compile ``source`` into a cached shared library (keyed by source, flags, compiler and
    resolved target); concurrent builders each compile in a private directory and rename
    atomically."""
    flags = _flags()
    key = hashlib.sha256("\n".join((source, " ".join(flags), _compiler_id())).encode()).hexdigest()
    lib = _cache_dir() / f"k{key[:24]}.so"
    if lib.exists():
        return lib
    with tempfile.TemporaryDirectory(dir=lib.parent) as tmp:  # same file system: atomic rename
        src = pathlib.Path(tmp) / "kernel.cc"
        src.write_text(source)
        out = pathlib.Path(tmp) / "kernel.so"
        cmd = [_compiler(), *flags, f"-I{jax.ffi.include_dir()}", str(src), "-o", str(out)]
        proc = subprocess.run(cmd, capture_output=True, text=True)
        if proc.returncode != 0:
            raise RuntimeError(f"compiling a native dynamics kernel failed ({' '.join(cmd)}):\n"
                               f"{proc.stderr[-4000:]}")
        os.replace(out, lib)  # atomic: concurrent builders of one kernel agree
    return lib


def target(program, tree, dtype) -> str:
    """The registered FFI target name of ``program`` on ``tree`` for ``dtype``."""
    return _target(program, tree, np.dtype(dtype))


@functools.cache
def _target(program, tree, dtype: np.dtype) -> str:
    if dtype not in (np.float32, np.float64):
        raise TypeError(f"the native backend computes in float32 or float64, got {dtype}")
    symbol = "lietorch_cartan_kernel"
    source, _ = kernel_source(program, tree, dtype, symbol)
    return register(source, symbol, program.name)


def register(source: str, symbol: str, label: str) -> str:
    """Build ``source`` (cached) and register its XLA FFI handler ``symbol`` on the CPU;
    returns the target name, ``lietorch_cartan_<label>_<digest of source>`` (an equal
    source, e.g. an equal model loaded twice, gives the same target and library)."""
    name = f"lietorch_cartan_{label}_{hashlib.sha256(source.encode()).hexdigest()[:24]}"
    if name not in _registered:
        lib = ctypes.CDLL(str(build(source)))
        jax.ffi.register_ffi_target(name, jax.ffi.pycapsule(getattr(lib, symbol)), platform="cpu")
        _registered[name] = lib
    return name

