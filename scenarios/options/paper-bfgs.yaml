# Komura & Shinagawa's own method, for comparison: BFGS over the B-spline
# coefficients and the duration, a QP per sample for τ_ext, gradients by the
# envelope theorem.  It is slow: stopped after 10 minutes at the latest.
objective: paper
solver:
  method: bfgs
  bfgs_gradient: envelope
  time_cap_s: 600
  max_iterations: 100000
