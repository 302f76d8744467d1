# experiments/bench_dynamics.py: per-sample (traced) inertial parameters on the kernels, against
# the folded kernel, the reference recursion on the same calls and Pinocchio (one fixed model).
#   python experiments/bench_dynamics.py configs/bench_dynamics_randomised.yaml
robots: [panda, solo12+floating]
batch_sizes: [4096]
dtypes: [float64]
functions: [rnea, mass_matrix, forward_dynamics, rnea_derivatives, forward_dynamics_derivatives]
impls: [native, reference]     # the reference: only its randomised rows (skip below)
vmap_rows: false
randomised_rows: true
peers: [pinocchio]
pinocchio_threads: null
rounds: 3
min_seconds: 0.1
seed: 0
dispatch_floor: false
skip:
  - "ours-reference/*"
out_dir: results/bench_dynamics_randomised
