# experiments/trajopt.py: Crocoddyl's arm_manipulation_fwddyn reach on the Kinova and the same
# problem on the Panda, each with 256 random targets around the nominal one (vmapped solves
# in chunks of batch_size for the toolkit, sequential SolverFDDP solves for Crocoddyl, same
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
batch_size: 2         # vmapped solves per chunk, each chunk stopping at its slowest problem
                      # (2026-12-24 08:22 UTC, 2-core EPYC, 64 targets, with the native
                      # forward and backward passes: Panda 19.5 / 21.2 / 17.2 / 12.8 / 10.6
                      # problems/s at 1 / 2 / 4 / 8 / 16, Kinova 73.5 / 90.0 / 92.4 / 93.8 /
                      # 84.6; the kernels run a problem at a time, a chunk of 2 splits the
                      # Riccati pass over the 2 cores)
robots:
  - {name: kinova, frame: j2s6s200_end_effector, srdf: kinova_description/srdf/kinova.srdf,
     reference: arm_up, target: [0.6, 0.2, 0.5]}
  - {name: panda, frame: panda_hand, srdf: panda_description/srdf/panda.srdf,
     reference: default, target: [0.6, 0.2, 0.5],
     extra_joints: {panda_finger_joint2: 0.001}}   # the mimic finger, as finger_joint1
