# experiments/trajopt.py: Crocoddyl's arm_manipulation_fwddyn reach on the Kinova and the same
# problem on the Panda, each with 256 random targets around the nominal one (one
# optim.solve_batch call for the toolkit, sequential SolverFDDP solves for Crocoddyl, same
# process).
out_dir: results/trajopt_targets
horizon: 100
dt: 0.01
weights: {placement: 1.0, state: 0.1, control: 0.1, terminal: 1000.0}
tol: 1.0e-9
max_iter: 200
validate_dt: 0.001    # MuJoCo's step when the plans are replayed finer than planned (s)
repeats: 5            # calls per timing (and per alternating block against Crocoddyl)
alternating_blocks: 20    # blocks of `repeats` solves, toolkit then Crocoddyl (this VM's speed drifts)
random_targets: {count: 255, radius: 0.1, seed: 0}   # + the nominal target: 256 problems
workers: 2            # optim.solve_batch's threads, each solving its part one problem at a
                      # time (2026-12-24 10:55 UTC, 2-core EPYC, Kinova 64 targets: 108.7
                      # problems/s against 57.3 for the vmapped chunks of 2 used before)
robots:
  - {name: kinova, frame: j2s6s200_end_effector, srdf: kinova_description/srdf/kinova.srdf,
     reference: arm_up, target: [0.6, 0.2, 0.5]}
  - {name: panda, frame: panda_hand, srdf: panda_description/srdf/panda.srdf,
     reference: default, target: [0.6, 0.2, 0.5],
     extra_joints: {panda_finger_joint2: 0.001}}   # the mimic finger, as finger_joint1
