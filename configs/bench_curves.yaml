# Benchmark of the stationary-acceleration integrators (experiments/bench_curves.py).
# A batch of SE(3) curves, each integrated with fixed RKMK4 steps over [0, t_end].
# GPU target (issue 6): the whole float32 batch in under 20 ms.
batch: 10000
steps: 100
t_end: 1.0
dtypes: [float32, float64]
# integrate: the public integrate_stationary_acceleration (diffrax.diffeqsolve, first-integral
#            form V̈ = Ad(G)X, state (G, V, V̇)); third_order: the same with eq. 56 literally;
# scan: fixed_step_solve (lax.scan over the RKMK4 step) on the first-integral form.
variants: [integrate, third_order, scan]
repeats: 5
seed: 0
out: results/bench_curves
