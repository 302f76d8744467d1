# experiments/bench_dynamics.py on a CPU: the public dynamics functions on the native C++ and
# the XLA kernels (batched calls and jax.vmap of per-sample calls) against Pinocchio, MuJoCo C,
# MJX and JAX's autodiff, side by side in one process.
# Rerun on a quiet machine (nothing else running):
#   python experiments/bench_dynamics.py configs/bench_dynamics.yaml
robots: [panda, ur5, talos, solo12+floating, talos+floating]   # <name>+floating: free root joint
batch_sizes: [1, 64, 4096]
dtypes: [float64, float32]
functions: [rnea, mass_matrix, forward_dynamics, rnea_derivatives, forward_dynamics_derivatives]
impls: [native, xla]
vmap_rows: true          # ours-<impl>-vmap: jax.vmap of the per-sample call
peers: [pinocchio, mujoco, mjx, autodiff]   # autodiff: jit(vmap(jacfwd(reference)))
pinocchio_threads: null   # null: all cores (the native kernels use XLA's intra-op pool, all cores)
mjx_max_batch: 64         # MJX on CPU takes ~10 ms a sample
rounds: 3                 # alternating rounds; per-sample time = minimum over rounds
min_seconds: 0.1          # each implementation loops its call this long per round
seed: 0
dispatch_floor: true      # jax-dispatch-floor row: a trivial jitted call of the same arguments
skip:                     # fnmatch over impl/robot/function/dtype/batch
  - "ours-xla*/talos*/*"               # XLA:CPU needs minutes to compile 32-body recursions
  - "ours-xla*/*/*derivatives/*"       # ... and the derivative programs
  - "ours-xla-vmap/*"                  # one vmap check per function is enough: native
  - "mjx*/talos*/*"
  - "mjx*/*/*/float32/*"               # MJX compiles ~45 s per call on this CPU: float64 only
  - "mjx-chain-jacfwd/*"               # MJX's jacfwd compiles for minutes on CPU
  - "jax-jacfwd/talos*/*"               # AD of the 32-body reference recursions: minutes of compile
compile_robots: [talos]   # first call in a fresh process with an empty kernel cache
out_dir: results/bench_dynamics_cpu
