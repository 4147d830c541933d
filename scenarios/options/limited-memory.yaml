# IPOPT with a limited-memory (L-BFGS) Hessian approximation instead of the
# second derivatives of the SX graph (the default "auto": Gauss–Newton, then
# the exact Hessian where that stalls; `make bench` compares exact and L-BFGS).
solver: {hessian: limited-memory, max_iterations: 1000}
