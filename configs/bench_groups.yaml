# experiments/bench_groups.py: batched group-operation throughput vs jaxlie (CPU, float32).
batches: [1, 100, 10000, 1000000]
repeats: 15         # timed runs per (op, batch, library); the minimum is reported
min_seconds: 0.01   # each timed run loops the call until at least this long
dtype: float32
seed: 0
ops: [SO3.exp, SO3.log, SO3.compose, SO3.act, SE3.exp, SE3.log, SE3.compose, SE3.act]
out_dir: results/bench_groups
