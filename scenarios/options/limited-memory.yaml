# IPOPT with a limited-memory (L-BFGS) Hessian approximation instead of the
# exact Hessian of the SX graph (`make bench` compares the two).
solver: {hessian: limited-memory, max_iterations: 1000}
