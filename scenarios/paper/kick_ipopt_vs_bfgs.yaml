# The paper's method (BFGS with per-sample QPs) against IPOPT with the exact Hessian, on
# the paper's objective (J of eq. 9 only) and the same problem; BFGS capped at 10 minutes
# and 3000 iterations, not the default 500: each stops at its own test or on the same
# feasible plateau of the objective (ocp.convert.watch.PlateauRule), which BFGS reaches
# after about 600 iterations.
extends: _kick.yaml
description: the front kick solved by IPOPT and by the paper's BFGS on the paper's objective
options:
  objective: paper
  solver:
    time_cap_s: 600
    max_iterations: 3000
sweep:
  options.solver.method: [ipopt, bfgs]
