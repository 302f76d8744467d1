# experiments/trajopt.py on a GPU: the same reach with 4096 random targets in one vmapped
# call (Crocoddyl, if installed, solves them one by one on the host).
out_dir: results/trajopt_gpu
horizon: 100
dt: 0.01
weights: {placement: 1.0, state: 0.1, control: 0.1, terminal: 1000.0}
tol: 1.0e-9
max_iter: 200
validate_dt: 0.001    # MuJoCo's step when the plans are replayed finer than planned (s)
repeats: 3
narrow: true          # optim.solve_batch's rounds, narrowed to the problems still running: the
                      # Panda's 4096 at 406–425 problems/s against 240–246 for one vmap (H200,
                      # 2026-12-24, rounds of 10 down to 256 lanes; 435 with the default
                      # rounds of 5 down to 128 on an H100), its first call compiling more
                      # programs (start and six widths: 284 s on the H100)
random_targets: {count: 4095, radius: 0.1, seed: 0}
robots:
  - {name: kinova, frame: j2s6s200_end_effector, srdf: kinova_description/srdf/kinova.srdf,
     reference: arm_up, target: [0.6, 0.2, 0.5]}
