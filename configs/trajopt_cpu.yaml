# experiments/trajopt.py: box-DDP vs Crocoddyl FDDP on Crocoddyl's arm_manipulation_fwddyn
# reach (CPU defaults). The GPU variant with a large batch: configs/trajopt_gpu.yaml.
out_dir: results/trajopt
horizon: 100          # steps (Crocoddyl's example: T = 100)
dt: 0.01              # s
weights: {placement: 1.0, state: 0.1, control: 0.1, terminal: 1000.0,
          tracking: 1000.0}  # compare_efforts' curve tracking (w_p = 1 leaves it the torque reach)
tol: 1.0e-9           # stop when the expected decrease d1 < tol (Crocoddyl's th_stop)
max_iter: 200
validate_dt: 0.001    # MuJoCo's step when the plans are replayed finer than planned (s)
repeats: 3            # median wall time of one solve over this many calls
random_targets: {count: 16, radius: 0.1, seed: 0}   # uniform in a ball (m) around the target
direct:               # optim.solve_direct on the nominal target, same start as the DDP
  max_iter: 3000
  tol: 1.0e-6         # projected gradient ‖·‖∞ (∂J/∂knots)
  variants:           # keyword arguments of optim.solve_direct
    - {optimizer: lbfgs}                             # a knot per step
    - {optimizer: lbfgs, knots: 20, spline: cubic}
    - {optimizer: adam, learning_rate: 1.0e-3}
robots:
  - {name: kinova, frame: j2s6s200_end_effector, srdf: kinova_description/srdf/kinova.srdf,
     reference: arm_up, target: [0.6, 0.2, 0.5]}
compare_efforts: true   # the nominal reach with ½‖τ‖², ½‖q̈‖², ½‖V̇‖² as its effort term, and
                        # tracking the stationary-acceleration curve to the target with ½‖τ‖²
constrained:            # optim.solve_constrained on the nominal reach: the URDF's joint velocity
  constraint_tol: 1.0e-8  # limits (every step and x_T), its efforts as the torque box. (Its
  max_outer: 30           # position limits exclude arm_up's joint 3, so they are left out.)
