"""The batched fast path of `lietorch_cartan.dynamics` (private; public API: `batched`,
`derivatives`).

The algorithms (`algorithms`: RNEA, CRBA, ABA, LTDL) are written once, unrolled over the
model's static topology (`tree`), on *scalars* (`scalar`): a Python float for a model
constant (folded away at trace time), or a per-sample value. The same trace then becomes
jax.numpy code (XLA, any device), one Pallas GPU kernel (`pallas_gpu`), or C++ compiled
into an XLA FFI kernel (`codegen`, `native`); forward-mode `dual` scalars differentiate it
at trace time. `programs` binds an algorithm to a backend, `engine` holds one model's.

Why a C++ backend on CPU: XLA:CPU has no multi-output loop fusion, so every output of an
unrolled recursion is one loop recomputing its whole producer cone, and it calls libm for
sin/cos of float64; on the project's 2-core machine the XLA trace of the Panda RNEA costs
0.37 core-µs a sample (after the polynomial sin/cos of `trig`), the generated C++ 0.03.
"""
